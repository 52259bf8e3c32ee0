#pragma once
// Test support: a portable random generator (the standard distributions are implementation
// defined, so configurations built with them would differ between standard libraries).
#include "electrodem/core/vec3.hpp"

#include <cmath>
#include <cstdint>
#include <vector>

namespace electrodem::test_support {

/// splitmix64: fully specified, so a seed gives the same configuration everywhere.
struct Rng {
  std::uint64_t s;
  double uniform() { // [0, 1)
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-53;
  }
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  Vec3 inBox(double h) { return {uniform(-h, h), uniform(-h, h), uniform(-h, h)}; }
  /// A point of the examples' column: radius 1 about the x axis, x in [x0, x0 + 8).
  Vec3 inColumn(double x0) {
    double y, z;
    do {
      y = uniform(-1, 1);
      z = uniform(-1, 1);
    } while (y * y + z * z > 1.0);
    return {uniform(x0, x0 + 8.0), y, z};
  }
};

/// sqrt(sum |approx_i - exact_i|^2 / sum |exact_i|^2): a sum's relative RMS error.
inline double relativeRms(const std::vector<Vec3>& approx, const std::vector<Vec3>& exact) {
  double num = 0.0, den = 0.0;
  for (std::size_t i = 0; i < exact.size(); ++i) {
    num += norm2(approx[i] - exact[i]);
    den += norm2(exact[i]);
  }
  return std::sqrt(num / den);
}

} // namespace electrodem::test_support
