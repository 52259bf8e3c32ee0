#pragma once
// A wall or substrate shape (plane, box or triangle mesh): what the contact laws and the
// renderer need of it, and the one function that yields its contacts with a sphere.
#include "electrodem/geometry/contact_geometry.hpp"
#include "electrodem/geometry/shapes.hpp"

#include <cstdint>
#include <memory>

namespace electrodem {

enum class WallShape : std::uint8_t { Plane, Box, Mesh };

/// A wall or substrate (MODEL.md §7, §12.14; docs/substrates.md): contact, dissipation,
/// friction and bonding only, with its own species (stiffness etc.) and temperature. Its
/// shape is the plane, the solid box or the mesh, as `shape` says (the others are unused).
struct Wall {
  Plane plane;
  std::uint32_t species = 0;
  double temperature = 300.0;
  WallShape shape = WallShape::Plane;
  Box box{};
  std::shared_ptr<const TriangleMesh> mesh{}; ///< shared: copies of a model share the mesh
};

/// Calls f(const WallContact&) for each contact of sphere (r, R) with the wall: one for a
/// plane or a box, for a mesh one per touched feature (TriangleMesh::contacts). A switch on
/// the shape, no virtual call; a plane builds no contact buffer.
template <class F>
void forEachWallContact(const Vec3& r, double R, const Wall& w, F&& f) {
  switch (w.shape) {
  case WallShape::Plane:
  case WallShape::Box: {
    const WallContact c{
        w.shape == WallShape::Plane ? planeGeometry(r, R, w.plane) : boxGeometry(r, R, w.box), 0};
    if (c.g.touching) f(c);
    return;
  }
  case WallShape::Mesh: {
    WallContacts cs;
    w.mesh->contacts(r, R, cs);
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
