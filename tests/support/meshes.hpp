#pragma once
// Test support: triangle meshes of a flat square and of a V-groove (docs/substrates.md).
#include "electrodem/geometry/shapes.hpp"

#include <cmath>
#include <vector>

namespace electrodem::test_support {

/// 2 n^2 triangles with alternating diagonals and orientations (half the normals -z), so the
/// vertices are shared by 3 to 8 triangles and the edges by 2.
inline TriangleMesh flatSquareMesh(int n) {
  std::vector<TriangleMesh::Triangle> tris;
  const double h = 2.0 / n;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double x = -1 + i * h, y = -1 + j * h;
      const Vec3 p00{x, y, 0}, p10{x + h, y, 0}, p01{x, y + h, 0}, p11{x + h, y + h, 0};
      if ((i + j) % 2 == 0) {
        tris.push_back({p00, p10, p11});
        tris.push_back({p00, p01, p11}); // normal -z
      } else {
        tris.push_back({p10, p11, p01});
        tris.push_back({p10, p00, p01}); // normal -z
      }
    }
  return TriangleMesh(std::move(tris));
}

/// The V-groove z = |x| tan(a) over [-1, 1]^2: two facets of two triangles each, meeting in
/// the line x = z = 0.
inline TriangleMesh vGrooveMesh(double a) {
  const double t = std::tan(a);
  const Vec3 o0{0, -1, 0}, o1{0, 1, 0}, l0{-1, -1, t}, l1{-1, 1, t}, r0{1, -1, t}, r1{1, 1, t};
  return TriangleMesh({{o0, r0, r1}, {o0, r1, o1}, {o0, l1, l0}, {o0, o1, l1}});
}

} // namespace electrodem::test_support
