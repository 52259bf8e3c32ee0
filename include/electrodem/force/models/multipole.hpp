#pragma once
// The far-field force of a group of sources on one particle from the group's moments: the
// Taylor expansion to second order of a central pair force (MultipoleTree's groups). Shared
// by the near-field law (2.15) and the Coulomb law.
#include "electrodem/core/vec3.hpp"

#include <array>

namespace electrodem {

/// Force on a particle of signed measure si from sources s_j at c + y_j, with moments
/// S = sum s_j, D = sum s_j y_j and Q = sum s_j y_j y_j^T (xx, yy, zz, xy, xz, yz) about the
/// centre c at x = c - r_i, for a pair force si s_j h(|x + y|) (x + y): the expansion
///   si [S h x + h D + A (x.D) x + A Q x + (A tr Q / 2) x + (B x.Q.x / 2) x],
/// A = h'/d, B = (h'' - h'/d) / d^2, given h, h' and h'' at d = |x|.
inline Vec3 multipoleForce(const Vec3& x, double si, double S, const Vec3& D,
                           const std::array<double, 6>& Q, double d, double h, double h1,
                           double h2) {
  const double inv = 1.0 / d;
  const double A = h1 * inv, B = (h2 - h1 * inv) * inv * inv;
  const Vec3 Qx{Q[0] * x.x + Q[3] * x.y + Q[4] * x.z, Q[3] * x.x + Q[1] * x.y + Q[5] * x.z,
                Q[4] * x.x + Q[5] * x.y + Q[2] * x.z};
  const double trQ = Q[0] + Q[1] + Q[2], xQx = dot(x, Qx);
  const double along = S * h + A * dot(x, D) + 0.5 * A * trQ + 0.5 * B * xQx;
  return si * (along * x + h * D + A * Qx);
}

} // namespace electrodem
