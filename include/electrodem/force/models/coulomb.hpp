#pragma once
// Coulomb forces between all particle charges in a medium of relative permittivity eps_r,
// and the images of a grounded conducting plane (docs/model.md §5, "Coulomb forces and a
// grounded substrate"): point charges at the centres (a uniformly charged sphere acts as its
// centre's charge outside it). Beside the paper's near-field law; both may act.
#include "electrodem/core/vec3.hpp"

#include <cmath>
#include <cstddef>
#include <numbers>
#include <optional>
#include <span>

namespace electrodem {

/// The vacuum permittivity eps0 [F/m] (CODATA 2018).
inline constexpr double kVacuumPermittivity = 8.8541878128e-12;

/// A grounded conducting plane: a point of it and its unit normal.
struct GroundedPlane {
  Vec3 point;
  Vec3 normal{1.0, 0.0, 0.0};
};

struct CoulombLaw {
  bool enabled = false;
  double relativePermittivity = 1.0; ///< eps_r of the medium between the particles
  /// A grounded conducting plane (unit normal): each charge q at r has an image -q at r's
  /// mirror point, and every charge feels every image, its own included. None: open space.
  std::optional<GroundedPlane> groundedPlane;

  /// 1 / (4 pi eps_r eps0) [N m^2 / C^2].
  double k() const {
    return 1.0 / (4.0 * std::numbers::pi * relativePermittivity * kVacuumPermittivity);
  }
  /// r's mirror point in the grounded plane.
  Vec3 image(const Vec3& r) const {
    const GroundedPlane& p = *groundedPlane;
    return r - (2.0 * dot(r - p.point, p.normal)) * p.normal;
  }

  /// The force on charge q[i] at pos[i] from every other charge and, with a grounded plane,
  /// from every image: k q_i sum_j q_j (r_i - r_j) / |r_i - r_j|^3 over j != i, plus the same
  /// with -q_j at the mirror points, j = i included (F = q^2 / (16 pi eps h^2) towards the
  /// plane for a charge alone at height h). Summed in index order: the same bits for any
  /// thread count. O(N) per particle; a source at the same point adds nothing.
  Vec3 force(std::size_t i, std::span<const Vec3> pos, std::span<const double> q) const {
    if (q[i] == 0.0) return {};
    const Vec3 ri = pos[i];
    Vec3 sum;
    const auto add = [&](const Vec3& source, double charge) {
      const Vec3 d = ri - source;
      const double d2 = dot(d, d);
      if (d2 > 0.0) sum += (charge / (d2 * std::sqrt(d2))) * d;
    };
    for (std::size_t j = 0; j < pos.size(); ++j) {
      if (q[j] == 0.0) continue;
      if (j != i) add(pos[j], q[j]);
      if (groundedPlane) add(image(pos[j]), -q[j]);
    }
    return (k() * q[i]) * sum;
  }
};

} // namespace electrodem
