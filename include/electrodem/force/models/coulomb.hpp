#pragma once
// Coulomb forces between all particle charges in a medium of relative permittivity eps_r,
// and the images of a grounded conducting plane (docs/model.md §5, "Coulomb forces and a
// grounded substrate"): point charges at the centres (a uniformly charged sphere acts as its
// centre's charge outside it). Beside the paper's near-field law; both may act. Summed
// directly (exact, O(N^2)) or by a Barnes-Hut tree over the charges and their images.
#include "electrodem/core/vec3.hpp"
#include "electrodem/force/models/multipole.hpp"

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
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

/// How the sum over all charges is evaluated: every pair, a Barnes-Hut tree (MultipoleTree
/// with the Reach opening rule) of opening angle theta, or the Ewald sum of a slab periodic
/// along two axes (EwaldSlab: a periodic [domain] with the grounded substrate's images).
enum class CoulombSum { Direct, Tree, EwaldSlab };

struct CoulombLaw {
  bool enabled = false;
  double relativePermittivity = 1.0; ///< eps_r of the medium between the particles
  CoulombSum sum = CoulombSum::Direct;
  /// The tree's opening angle: a group is taken by its moments when its reach / distance is
  /// below theta, in [0, 1) (0: every pair). 0.35 gives about 1e-3 RMS relative force error
  /// on a column like the examples' (BENCHMARKS.md).
  double theta = 0.35;
  /// The Ewald slab sum's relative accuracy (each truncation about this) and its cell's
  /// stretch along the slab axis (LAMMPS' `kspace_modify slab`, 3 by its advice).
  double ewaldAccuracy = 1e-5;
  double slabFactor = 3.0;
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

  /// The force on a charge qi from a group of charges with moments (S, D, Q) about a centre at
  /// x from qi (multipoleForce with h(d) = -k / d^3: F = qi q_j h(d) (r_j - r_i)).
  Vec3 groupForce(const Vec3& x, double qi, double S, const Vec3& D,
                  const std::array<double, 6>& Q) const {
    const double d = std::sqrt(norm2(x)), inv = 1.0 / d, kk = k();
    const double inv3 = inv * inv * inv;
    return multipoleForce(x, qi, S, D, Q, d, -kk * inv3, 3.0 * kk * inv3 * inv,
                          -12.0 * kk * inv3 * inv * inv);
  }

  /// A bound on the error of groupForce for a group of total |charge| A and reach b at
  /// distance d > b: the Legendre series of 1/|x - y| beyond the quadrupole, whose n-th
  /// term's gradient is at most (n + 1) b^n / d^(n+2) (|grad(P_n / r^(n+1))| <= (n + 1) /
  /// r^(n+2)), sums to k |qi| A / d^2 t^3 (4 - 3t) / (1 - t)^2 with t = b / d.
  double groupErrorBound(double d, double qi, double A, double b) const {
    const double t = b / d;
    if (!(t < 1.0)) return std::numeric_limits<double>::infinity();
    return k() * std::abs(qi) * A / (d * d) * t * t * t * (4.0 - 3.0 * t) / ((1.0 - t) * (1.0 - t));
  }
};

} // namespace electrodem
