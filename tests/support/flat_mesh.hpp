#pragma once
// Test support: the square [-1, 1]^2 in z = 0 as a triangle mesh (docs/substrates.md).
#include "electrodem/geometry/shapes.hpp"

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

} // namespace electrodem::test_support
