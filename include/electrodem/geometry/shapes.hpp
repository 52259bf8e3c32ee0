#pragma once
// Closest points and contact geometry of a sphere against a solid box and against triangles,
// and TriangleMesh: a set of triangles with a uniform grid, whose query yields one contact
// per feature the sphere touches (docs/substrates.md; docs/model.md §7 for the plane's laws).
#include "electrodem/geometry/contact_geometry.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace electrodem {

/// An axis-aligned solid box [lo, hi] (lo < hi on every axis).
struct Box {
  Vec3 lo, hi;
};

/// Geometry of a sphere against the contact plane through the surface point q, normal from
/// the centre towards q: the plane's formulas of planeGeometry with d = |r - q|
/// (docs/substrates.md: A = pi (R^2 - d^2), li = d). q must differ from r.
inline ContactGeometry pointGeometry(const Vec3& r, double R, const Vec3& q) {
  const Vec3 out = r - q;
  return planeGeometry(r, R, Plane{.point = q, .normal = out / norm(out)});
}

/// Where on a triangle its closest point lies (Ericson, Real-Time Collision Detection §5.1.5).
enum class TriangleRegion : std::uint8_t {
  Face,
  EdgeAB,
  EdgeBC,
  EdgeCA,
  VertexA,
  VertexB,
  VertexC
};

struct TriangleClosest {
  Vec3 point;
  TriangleRegion region = TriangleRegion::Face;
};

/// The point of triangle (a, b, c) closest to p and its Voronoi region: the vertex regions
/// first, then the edge regions, from the signs of the barycentric coordinates of p's
/// projection (Ericson §5.1.5), else the face.
TriangleClosest closestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

enum class BoxRegion : std::uint8_t { Inside, Face, Edge, Vertex };

struct BoxClosest {
  Vec3 point;
  BoxRegion region = BoxRegion::Inside;
  int axis = 0;      ///< Face / Inside: the axis of the face's normal
  double side = 1.0; ///< Face / Inside: +1 for the hi face, -1 for the lo face
};

/// The surface point of the solid box closest to p: p clamped to the box when outside (the
/// number of clamped axes gives face, edge or vertex); when p is inside, its projection onto
/// the nearest face (lowest axis, lo face first, on ties): the sphere is pushed out there.
BoxClosest closestPointOnBox(const Vec3& p, const Box& b);

/// Sphere (r, R) against the solid box: on a face (or inside) the face's plane through
/// planeGeometry, so a box top gives the plane's contact bitwise; at an edge or a vertex the
/// contact of pointGeometry at the closest point.
ContactGeometry boxGeometry(const Vec3& r, double R, const Box& b);

/// One contact of a sphere with a wall shape; `feature` tells simultaneous contacts of one
/// wall apart (the contact history's sub-key, PairHistory::wallKey): 0 for a plane or a box,
/// for a mesh its facet (face contacts) or facetCount() + triangle (edge, vertex contacts).
struct WallContact {
  ContactGeometry g;
  std::uint32_t feature = 0;
};

/// At most this many contacts of one sphere with one mesh (a V-groove has 2, a corner 3);
/// beyond it the shallowest are dropped.
inline constexpr std::size_t kMaxWallContacts = 8;

struct WallContacts {
  std::array<WallContact, kMaxWallContacts> c;
  std::size_t n = 0;
  std::span<const WallContact> view() const { return {c.data(), n}; }
};

/// A two-sided triangle surface with a uniform grid over its bounds (each cell lists the
/// triangles whose bounding boxes overlap it), so a query visits the cells of the sphere's
/// bounding box only. Triangles must have non-zero area (InvalidArgument otherwise).
class TriangleMesh {
public:
  using Triangle = std::array<Vec3, 3>;
  explicit TriangleMesh(std::vector<Triangle> triangles);

  std::size_t size() const { return tris_.size(); }
  const Triangle& triangle(std::size_t t) const { return tris_[t]; }
  const Vec3& normal(std::size_t t) const { return normals_[t]; }
  /// Coplanar triangles joined by shared edges form one facet (the face contacts' feature).
  std::uint32_t facet(std::size_t t) const { return facet_[t]; }
  std::uint32_t facetCount() const { return facetCount_; }
  const Vec3& lo() const { return lo_; }
  const Vec3& hi() const { return hi_; }

  /// The contacts of sphere (r, R), one per touched feature (docs/substrates.md): a triangle
  /// whose closest point lies in its face region (or within a tolerance of it) gives the
  /// plane contact of its face; closest points that coincide (a shared edge or vertex) give
  /// one contact, a face one first; an edge or vertex contact is dropped when another
  /// triangle through that point has a closer point of its own (the sphere is over that
  /// triangle's face, not over the edge).
  void contacts(const Vec3& r, double R, WallContacts& out) const;

private:
  std::vector<Triangle> tris_;
  std::vector<Vec3> normals_;
  std::vector<std::uint32_t> facet_;
  std::uint32_t facetCount_ = 0;
  Vec3 lo_, hi_;
  double cell_ = 1.0;
  std::array<std::int64_t, 3> dims_{1, 1, 1};
  std::vector<std::uint32_t> cellStart_, cellTris_; // CSR: cell -> triangles
};

} // namespace electrodem
