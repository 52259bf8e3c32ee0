#pragma once
// Thermal softening of the contact stiffness (docs/model.md §8, paper (4.1)-(4.2); §12.8).
#include <algorithm>
#include <cmath>

namespace electrodem {

struct ThermalSoftening {
  bool enabled = true;
  double a = 1.0;           ///< softening rate
  double thetaStar = 500.0; ///< reference temperature Theta* [K]
  double kLim = 1.0e6;      ///< floor K_lim (printed "10%", docs/model.md §8 default)

  /// (4.1): K_p,i = max(K_p0 exp(-a (Theta_i/Theta* - 1)), K_lim). Taken literally (§12.8):
  /// below Theta* the exponent is positive and the contact stiffens.
  double stiffness(double kp0, double theta) const {
    if (!enabled) return kp0;
    return std::max(kp0 * std::exp(-a * (theta / thetaStar - 1.0)), kLim);
  }
};

} // namespace electrodem
