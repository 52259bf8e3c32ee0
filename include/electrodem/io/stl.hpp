#pragma once
// STL triangle meshes (ASCII and binary) for mesh walls (docs/substrates.md). A small reader
// of our own: Debian's libadmesh reads from a path itself, so the bytes could not be the ones
// whose digest the checkpoint records (input_file.hpp), and its errors name no problem.
#include "electrodem/geometry/shapes.hpp"
#include "electrodem/io/input_file.hpp" // ScenarioError

#include <string>
#include <string_view>
#include <vector>

namespace electrodem::io {

/// The largest STL file read: 16 M binary triangles (docs/substrates.md).
inline constexpr std::uint64_t kMaxStlBytes = 800ull << 20;

struct StlMesh {
  std::vector<TriangleMesh::Triangle> triangles;
  bool binary = false;
};

/// Parses an STL file's bytes; each vertex becomes scale * v + translate. Binary when the
/// size is 84 + 50 n with n the count at byte 80 (whatever the header says: binary files
/// often begin with "solid" too), else ASCII (`solid`, then `facet normal` / `outer loop` /
/// 3 `vertex x y z` / `endloop` / `endfacet` blocks, `endsolid`; the stored normals are
/// ignored, the vertex order gives the normal). Throws ScenarioError "<file>: STL: <problem>"
/// for a truncated binary file (the sizes), an ASCII syntax error (line and what was
/// expected), a non-finite vertex (triangle and value), zero-area triangles (their count and
/// the first) and a file without triangles.
StlMesh parseStl(std::string_view bytes, const std::string& file, double scale = 1.0,
                 const Vec3& translate = {});

} // namespace electrodem::io
