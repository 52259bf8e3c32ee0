#pragma once
// A wall or substrate shape (plane, box or triangle mesh): what the contact laws and the
// renderer need of it, and the one function that yields its contacts with a sphere.
#include "electrodem/geometry/contact_geometry.hpp"
#include "electrodem/geometry/shapes.hpp"

#include <cmath>
#include <cstdint>
#include <memory>

namespace electrodem {

enum class WallShape : std::uint8_t { Plane, Box, Mesh };

/// A wall or substrate (docs/model.md §7, §12.14; docs/substrates.md): contact, dissipation,
/// friction and bonding only, with its own species (stiffness etc.) and temperature. Its
/// shape is the plane, the solid box or the mesh, as `shape` says (the others are unused).
struct Wall {
  Plane plane;
  std::uint32_t species = 0;
  double temperature = 300.0;
  /// A grounded conductor: a touching particle's charge decays (sim/charging.hpp).
  bool grounded = false;
  WallShape shape = WallShape::Plane;
  Box box{};
  std::shared_ptr<const TriangleMesh> mesh{}; ///< shared: copies of a model share the mesh
  /// A box or a mesh in a periodic domain (docs/substrates.md): the period along
  /// each periodic axis (0: none). A sphere meets the shape by the image of its centre
  /// nearest the shape's bounding-box centre `imageCentre` along those axes, so a pad or a
  /// trench that crosses a periodic face acts on both sides of it (with the same wall history
  /// key: a sliding contact keeps its spring across the face). Planes need none (they may
  /// not cut a periodic axis).
  Vec3 period{};
  Vec3 imageCentre{};
};

/// The image of r along the wall's periodic axes nearest its shape's centre (r itself for a
/// plane or a non-periodic domain: the same bits as without periodic walls).
inline Vec3 wallImage(const Vec3& r, const Wall& w) {
  if (w.shape == WallShape::Plane || (w.period.x == 0.0 && w.period.y == 0.0 && w.period.z == 0.0))
    return r;
  Vec3 s = r;
  if (w.period.x > 0.0) s.x -= w.period.x * std::round((r.x - w.imageCentre.x) / w.period.x);
  if (w.period.y > 0.0) s.y -= w.period.y * std::round((r.y - w.imageCentre.y) / w.period.y);
  if (w.period.z > 0.0) s.z -= w.period.z * std::round((r.z - w.imageCentre.z) / w.period.z);
  return s;
}

/// Calls f(const WallContact&) for each contact of sphere (r, R) with the wall: one for a
/// plane or a box, for a mesh one per touched feature (TriangleMesh::contacts). A switch on
/// the shape, no virtual call; a plane builds no contact buffer.
template <class F>
void forEachWallContact(const Vec3& r, double R, const Wall& w, F&& f) {
  switch (w.shape) {
  case WallShape::Plane: {
    const WallContact c{planeGeometry(r, R, w.plane), 0};
    if (c.g.touching) f(c);
    return;
  }
  case WallShape::Box: {
    const WallContact c{boxGeometry(wallImage(r, w), R, w.box), 0};
    if (c.g.touching) f(c);
    return;
  }
  case WallShape::Mesh: {
    WallContacts cs;
    w.mesh->contacts(wallImage(r, w), R, cs);
    for (const WallContact& c : cs.view()) f(c);
    return;
  }
  }
}

/// Whether sphere (r, R) touches the wall anywhere.
inline bool touchesWall(const Vec3& r, double R, const Wall& w) {
  bool any = false;
  forEachWallContact(r, R, w, [&](const WallContact&) { any = true; });
  return any;
}

} // namespace electrodem
