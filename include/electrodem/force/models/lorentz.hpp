#pragma once
// Lorentz force from uniform external fields, q (E + v x B), optionally restricted to a
// region tested at the particle centre (MODEL.md §5, paper (2.14); §12.9).
#include "electrodem/core/vec3.hpp"

namespace electrodem {

/// Where the external fields act.
struct FieldRegion {
  enum class Kind { Everywhere, HalfSpace, Box };
  Kind kind = Kind::Everywhere;
  Vec3 normal{1.0, 0.0, 0.0}; ///< HalfSpace: active where dot(normal, r) < offset
  double offset = 0.0;
  Vec3 lo, hi; ///< Box: active where lo <= r < hi componentwise

  static FieldRegion everywhere() { return {}; }
  /// The paper's "E acts only where x < x0".
  static FieldRegion belowX(double x0) {
    FieldRegion r;
    r.kind = Kind::HalfSpace;
    r.offset = x0;
    return r;
  }
  static FieldRegion box(const Vec3& lo, const Vec3& hi) {
    FieldRegion r;
    r.kind = Kind::Box;
    r.lo = lo;
    r.hi = hi;
    return r;
  }

  bool contains(const Vec3& r) const {
    switch (kind) {
    case Kind::Everywhere:
      return true;
    case Kind::HalfSpace:
      return dot(normal, r) < offset;
    case Kind::Box:
      return r.x >= lo.x && r.x < hi.x && r.y >= lo.y && r.y < hi.y && r.z >= lo.z && r.z < hi.z;
    }
    return false;
  }
};

struct LorentzLaw {
  Vec3 electric; ///< E_ext [N/C]
  Vec3 magnetic; ///< B_ext [T]
  FieldRegion region;

  bool active() const { return !(electric == Vec3{} && magnetic == Vec3{}); }
  Vec3 force(double q, const Vec3& r, const Vec3& v) const {
    if (q == 0.0 || !region.contains(r)) return {};
    return q * (electric + cross(v, magnetic));
  }
};

} // namespace electrodem
