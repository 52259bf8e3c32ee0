#pragma once
// Aerodynamic drag (docs/model.md §6, paper (2.16) and Appendix B).
#include "electrodem/core/vec3.hpp"

#include <cmath>
#include <numbers>

namespace electrodem {

/// Chow's piecewise drag coefficient C_D(Re) (Appendix B). Defined for Re > 0.
inline double chowDragCoefficient(double re) {
  if (re <= 1.0) return 24.0 / re;
  if (re <= 400.0) return 24.0 / std::pow(re, 0.646);
  if (re <= 3.0e5) return 0.5;
  if (re <= 2.0e6) return 0.000366 * std::pow(re, 0.4275);
  return 0.18;
}

enum class DragModel { Chow, Stokes, None };

struct DragLaw {
  DragModel model = DragModel::Chow;
  double rhoGas = 1.225; ///< rho_g [kg/m^3]
  double muGas = 1.8e-5; ///< mu_g [Pa s]
  Vec3 gasVelocity;      ///< v_g [m/s]

  /// Drag on a sphere of radius R moving at v.
  Vec3 force(double radius, const Vec3& v) const {
    const Vec3 u = gasVelocity - v;
    switch (model) {
    case DragModel::None:
      return {};
    case DragModel::Stokes:
      return (6.0 * std::numbers::pi * muGas * radius) * u; // (B.2)
    case DragModel::Chow: {
      const double speed = norm(u);
      const double re = 2.0 * radius * rhoGas * speed / muGas;
      // For Re <= 1, C_D |u| = 24 mu / (2 R rho) is finite at Re = 0: (2.16) is Stokes there.
      if (re <= 1.0) return (6.0 * std::numbers::pi * muGas * radius) * u;
      const double cd = chowDragCoefficient(re);
      return (0.5 * rhoGas * cd * speed * std::numbers::pi * radius * radius) * u; // (2.16)
    }
    }
    return {};
  }
};

} // namespace electrodem
