#pragma once
// Dielectrophoresis (docs/model.md §5, "Dielectrophoresis"): a neutral sphere of relative
// permittivity eps_p in a medium eps_m, polarized by a non-uniform field, is drawn along
// grad |E|^2 (Pohl 1951; Jones, Electromechanics of Particles, 1995, Eq. 2.14):
//   F = 2 pi eps0 eps_m a^3 K grad |E|^2,   K = (eps_p - eps_m) / (eps_p + 2 eps_m)
// towards strong field for K > 0, away from it for K < 0. A body force beside q E; only the
// field maps vary in space, so a uniform field gives none.
#include "electrodem/core/vec3.hpp"
#include "electrodem/force/models/coulomb.hpp" // kVacuumPermittivity

#include <numbers>

namespace electrodem {

struct DielectrophoresisLaw {
  bool enabled = false;
  double mediumPermittivity = 1.0; ///< eps_m of the gas (air: 1.0006)

  /// The Clausius-Mossotti factor K of a particle of relative permittivity eps_p.
  double clausiusMossotti(double particlePermittivity) const {
    return (particlePermittivity - mediumPermittivity) /
           (particlePermittivity + 2.0 * mediumPermittivity);
  }
  /// The force on a sphere of radius a and permittivity eps_p at a point where the field is
  /// E with partial derivatives dE/dx, dE/dy, dE/dz: grad |E|^2 = 2 (E.dE/dx, E.dE/dy, E.dE/dz).
  Vec3 force(double radius, double particlePermittivity, const Vec3& e, const Vec3& ddx,
             const Vec3& ddy, const Vec3& ddz) const {
    const double c = 2.0 * std::numbers::pi * kVacuumPermittivity * mediumPermittivity * radius *
                     radius * radius * clausiusMossotti(particlePermittivity);
    return (2.0 * c) * Vec3{dot(e, ddx), dot(e, ddy), dot(e, ddz)};
  }
};

} // namespace electrodem
