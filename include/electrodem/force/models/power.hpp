#pragma once
#include <cmath>

namespace electrodem {
/// x^p with the paper's common exponents (2, 1, 3) taken without calling std::pow.
inline double powExponent(double x, double p) {
  if (p == 2.0) return x * x;
  if (p == 1.0) return x;
  if (p == 3.0) return x * x * x;
  return std::pow(x, p);
}
} // namespace electrodem
