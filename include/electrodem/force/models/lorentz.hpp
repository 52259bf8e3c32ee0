#pragma once
// Lorentz force from external fields, q (E + v x B): uniform fields plus optional field maps
// (field_map.hpp), E and B each restricted to its own region tested at the particle centre
// (docs/model.md §5, paper (2.14); §12.9, docs/fields.md).
#include "electrodem/core/vec3.hpp"
#include "electrodem/force/models/field_map.hpp"

#include <memory>

namespace electrodem {

/// Where the external fields act.
struct FieldRegion {
  enum class Kind { Everywhere, HalfSpace, Box };
  Kind kind = Kind::Everywhere;
  Vec3 normal{1.0, 0.0, 0.0}; ///< HalfSpace: active where dot(normal, r) < offset
  double offset = 0.0;
  Vec3 lo, hi; ///< Box: active where lo <= r < hi componentwise
  bool operator==(const FieldRegion&) const = default;

  static FieldRegion everywhere() { return {}; }
  /// The paper's "E acts only where x < x0".
  static FieldRegion belowX(double x0) {
    FieldRegion r;
    r.kind = Kind::HalfSpace;
    r.offset = x0;
    return r;
  }
  /// Active where dot(n, r) < offset, n = normal / |normal| (normal != 0).
  static FieldRegion halfSpace(const Vec3& normal, double offset) {
    FieldRegion r;
    r.kind = Kind::HalfSpace;
    r.normal = normal;
    r.offset = offset;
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
  Vec3 electric;              ///< uniform E_ext [N/C]
  Vec3 magnetic;              ///< uniform B_ext [T]
  FieldRegion electricRegion; ///< where E acts
  FieldRegion magneticRegion; ///< where B acts
  /// Whether the two regions differ (setRegions()); false: one region test for both, the
  /// per-particle cost of before separate regions (validate() checks that they then agree).
  bool separateRegions = false;
  /// Optional maps (already scaled), added to the uniform field inside that field's region.
  std::shared_ptr<const FieldMap> electricMap, magneticMap;

  void setRegion(const FieldRegion& both) {
    electricRegion = magneticRegion = both;
    separateRegions = false;
  }
  void setRegions(const FieldRegion& e, const FieldRegion& b) {
    electricRegion = e;
    magneticRegion = b;
    separateRegions = !(e == b);
  }

  bool active() const {
    return !(electric == Vec3{} && magnetic == Vec3{}) || electricMap || magneticMap;
  }
  /// E at r (inside or outside its region): the uniform part, plus the map when there is one
  /// (no map: the uniform vector itself, the path and the bits of before the maps).
  Vec3 electricAt(const Vec3& r) const {
    return electricMap ? electric + electricMap->at(r) : electric;
  }
  Vec3 magneticAt(const Vec3& r) const {
    return magneticMap ? magnetic + magneticMap->at(r) : magnetic;
  }
  /// Whether a magnetic field is set (uniform or a map).
  bool magneticActive() const { return !(magnetic == Vec3{}) || magneticMap != nullptr; }
  /// B where it acts on a particle centred at r (force()'s region test), else 0.
  Vec3 magneticActing(const Vec3& r) const {
    const FieldRegion& region = separateRegions ? magneticRegion : electricRegion;
    return region.contains(r) ? magneticAt(r) : Vec3{};
  }
  Vec3 force(double q, const Vec3& r, const Vec3& v) const {
    if (q == 0.0) return {};
    if (!separateRegions) { // the one test and the one expression of before: the same bits
      if (!electricRegion.contains(r)) return {};
      return q * (electricAt(r) + cross(v, magneticAt(r)));
    }
    const bool inE = electricRegion.contains(r);
    const bool inB = magneticRegion.contains(r);
    if (inE && inB) return q * (electricAt(r) + cross(v, magneticAt(r)));
    if (inE) return q * electricAt(r);
    if (inB) return q * cross(v, magneticAt(r));
    return {};
  }
};

/// The Boris rotation (Boris 1970; Birdsall & Langdon, Plasma Physics via Computer
/// Simulation, Sec. 4-3): v after a step dt of dv/dt = v x omega alone, omega = (q / m) B,
/// by the implicit midpoint rule (v+ - v-) / dt = (v+ + v-) / 2 x omega solved exactly. |v|
/// is kept to round-off at any dt; the angle turned is 2 atan(|omega| dt / 2), |omega| dt to
/// third order (docs/model.md §5, "Velocity Verlet and B").
inline Vec3 borisRotation(const Vec3& v, const Vec3& omega, double dt) {
  const Vec3 t = (0.5 * dt) * omega;
  const Vec3 s = (2.0 / (1.0 + dot(t, t))) * t;
  const Vec3 w = v + cross(v, t);
  return v + cross(w, s);
}

} // namespace electrodem
