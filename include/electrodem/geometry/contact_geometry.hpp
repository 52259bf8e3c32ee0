#pragma once
// Pair and particle-plane contact geometry with the contact area (docs/model.md §2, §7, §12.11;
// paper Eq. (2.4) and Appendix A, Eq. (A.1)).
#include "electrodem/core/vec3.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace electrodem {

/// Geometry of one contact as seen from particle i.
struct ContactGeometry {
  Vec3 n;           ///< unit normal from i towards the partner (zero when coincident)
  double d = 0;     ///< centre distance (distance to the plane for walls)
  double delta = 0; ///< overlap R_i + R_j - d (R_i - d for a plane); contact when > 0
  double eps = 0;   ///< strain-like overlap delta / (R_i + R_j) (delta / R_i for a plane) (2.4)
  double area = 0;  ///< contact area A_ij (A.1), 0 when not touching
  double li = 0;    ///< lever arm: signed distance from centre i to the contact plane along n
  double lj = 0;    ///< lever arm of the partner (0 for a plane)
  bool touching = false; ///< delta > 0 and the normal is defined
};

/// Centre distances below this fraction of R_i + R_j count as coincident: no force, no NaN.
inline constexpr double kCoincidentFraction = 1e-12;

/// Pair geometry for spheres i (ri, Ri) and j (rj, Rj). Robust for d -> 0 and for one sphere
/// inside the other: the area is clamped to [0, pi R_small^2] and held at pi R_small^2 once
/// the contact plane reaches the smaller sphere's centre (§12.11). Area and Levers say which
/// parts of the A.1 construction to compute: one left out stays 0 (a caller whose laws read
/// neither skips its division and clamps); the others are the same bits either way.
template <bool Area, bool Levers>
inline ContactGeometry pairGeometryOf(const Vec3& ri, double Ri, const Vec3& rj, double Rj) {
  ContactGeometry g;
  const Vec3 dr = rj - ri;
  g.d = norm(dr);
  const double sumR = Ri + Rj;
  g.delta = sumR - g.d;
  g.eps = g.delta / sumR;
  if (g.d <= kCoincidentFraction * sumR) {
    // Coincident centres: the normal is undefined, so no contact force acts (§12.11).
    g.n = Vec3{};
    g.d = 0.0;
    return g;
  }
  g.n = dr / g.d;
  if (g.delta <= 0.0) return g;
  g.touching = true;
  if constexpr (Area || Levers) {
    // (A.1): L_i = (d + (R_i^2 - R_j^2)/d)/2, L_j = d - L_i, a^2 = R_i^2 - L_i^2.
    double li = 0.5 * (g.d + (Ri * Ri - Rj * Rj) / g.d);
    double lj = g.d - li;
    const double rSmall = std::min(Ri, Rj);
    const double aMax2 = rSmall * rSmall;
    double a2;
    if (li <= 0.0) { // the plane has passed i's centre: i is the smaller one
      a2 = aMax2;
      li = 0.0;
      lj = g.d;
    } else if (lj <= 0.0) { // the plane has passed j's centre
      a2 = aMax2;
      lj = 0.0;
      li = g.d;
    } else {
      a2 = Area ? std::clamp(Ri * Ri - li * li, 0.0, aMax2) : 0.0;
    }
    if constexpr (Area) g.area = std::numbers::pi * a2;
    if constexpr (Levers) {
      g.li = li;
      g.lj = lj;
    }
  }
  return g;
}

/// The whole pair geometry: area and lever arms.
inline ContactGeometry pairGeometry(const Vec3& ri, double Ri, const Vec3& rj, double Rj) {
  return pairGeometryOf<true, true>(ri, Ri, rj, Rj);
}

/// An infinite plane: a point on it and the unit normal pointing into the domain
/// (docs/model.md §7).
struct Plane {
  Vec3 point;
  Vec3 normal{1.0, 0.0, 0.0};
};

/// Geometry of sphere (r, R) against a plane treated as a partner of infinite radius (§7):
/// eps = delta / R, A = pi (R^2 - (R - delta)^2), held at pi R^2 once the centre passes the
/// plane (§12.11); the contact point lies on the plane at lever arm L = R - delta (negative
/// once the centre has passed the plane: the point is still on the plane).
inline ContactGeometry planeGeometry(const Vec3& r, double R, const Plane& p) {
  ContactGeometry g;
  g.d = dot(r - p.point, p.normal);
  g.delta = R - g.d;
  g.eps = g.delta / R;
  g.n = -p.normal;
  if (g.delta <= 0.0) return g;
  g.touching = true;
  // The area is held at pi R^2 once the centre passes the plane (§12.11): clamp for it only.
  // The contact point stays on the plane, so the lever arm is the signed distance d: centre +
  // d n' (n' = -normal) is the centre's projection onto the plane, on either side of it
  // (the clamped value gave a sphere behind the wall no friction moment).
  const double l = std::max(g.d, 0.0);
  g.area = std::numbers::pi * (R * R - l * l);
  g.li = g.d;
  g.lj = 0.0;
  return g;
}

} // namespace electrodem
