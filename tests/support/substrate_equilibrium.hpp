#pragma once
// Test support: the analytic resting overlap of a sphere on the substrate (docs/model.md §3, §7).
#include <numbers>

namespace electrodem::test_support {

/// Substrate contact area (§7): A = pi (R^2 - (R - delta)^2).
inline double substrateArea(double radius, double delta) {
  return std::numbers::pi * (radius * radius - (radius - delta) * (radius - delta));
}

/// The overlap delta solving K eps^2 A(delta) = m g with eps = delta / R (the paper's law with
/// p = 2), by bisection on (0, R): the left side rises monotonically from 0.
inline double zohdiEquilibrium(double radius, double kp, double mg) {
  double lo = 0.0, hi = radius;
  for (int it = 0; it < 200 && hi - lo > 1e-17; ++it) {
    const double mid = 0.5 * (lo + hi);
    const double eps = mid / radius;
    (kp * eps * eps * substrateArea(radius, mid) > mg ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}

} // namespace electrodem::test_support
