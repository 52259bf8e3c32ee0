// Unit tests: the STL reader (io/stl.hpp): ASCII and binary of one mesh
// read equal, binary is told by its size (not by "solid"), and broken files give the
// documented errors (docs/substrates.md).
#include "electrodem/io/stl.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

using namespace electrodem;
using namespace electrodem::io;

namespace {

using Tri = TriangleMesh::Triangle;

// Coordinates exact in float, so binary (float32) and ASCII (decimal) read the same doubles.
const std::vector<Tri> kTris{{Vec3{0, 0, 0}, Vec3{1, 0, 0}, Vec3{1, 1, 0.5}},
                             {Vec3{0, 0, 0}, Vec3{1, 1, 0.5}, Vec3{0, 1, 0.25}},
                             {Vec3{-2, 0.125, 3}, Vec3{4, 0, -1.5}, Vec3{0, 8, 0}}};

std::string ascii(const std::vector<Tri>& tris) {
  std::string s = "solid test mesh\n";
  for (const Tri& t : tris) {
    s += "  facet normal 0 0 1\n    outer loop\n";
    for (const Vec3& v : t)
      s += "      vertex " + std::to_string(v.x) + " " + std::to_string(v.y) + " " +
           std::to_string(v.z) + "\n";
    s += "    endloop\n  endfacet\n";
  }
  return s + "endsolid test mesh\n";
}

void putFloat(std::string& s, float f) {
  std::uint32_t bits;
  std::memcpy(&bits, &f, sizeof bits);
  for (int k = 0; k < 4; ++k) s += static_cast<char>((bits >> (8 * k)) & 0xff);
}

std::string binary(const std::vector<Tri>& tris, std::string header = "binary") {
  header.resize(80, ' ');
  std::string s = header;
  const auto n = static_cast<std::uint32_t>(tris.size());
  for (int k = 0; k < 4; ++k) s += static_cast<char>((n >> (8 * k)) & 0xff);
  for (const Tri& t : tris) {
    for (int k = 0; k < 3; ++k) putFloat(s, 0.0f); // stored normal (ignored)
    for (const Vec3& v : t) {
      putFloat(s, static_cast<float>(v.x));
      putFloat(s, static_cast<float>(v.y));
      putFloat(s, static_cast<float>(v.z));
    }
    s += std::string(2, '\0'); // attribute byte count
  }
  return s;
}

std::string errorOf(const std::string& bytes) {
  try {
    parseStl(bytes, "m.stl");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "no error";
}

} // namespace

TEST(Stl, AsciiAndBinaryReadEqual) {
  const StlMesh a = parseStl(ascii(kTris), "a.stl");
  const StlMesh b = parseStl(binary(kTris), "b.stl");
  // A binary file whose header begins with "solid" (as many exporters write) is binary.
  const StlMesh c = parseStl(binary(kTris, "solid but binary"), "c.stl");
  EXPECT_FALSE(a.binary);
  EXPECT_TRUE(b.binary);
  EXPECT_TRUE(c.binary);
  ASSERT_EQ(a.triangles.size(), kTris.size());
  EXPECT_EQ(a.triangles, kTris);
  EXPECT_EQ(b.triangles, kTris);
  EXPECT_EQ(c.triangles, kTris);
}

TEST(Stl, ScaleAndTranslate) {
  const StlMesh m = parseStl(binary(kTris), "b.stl", 1e-3, {0, 0, -1});
  EXPECT_EQ(m.triangles[2][0], (Vec3{-2e-3, 0.125e-3, 3e-3 - 1}));
}

TEST(Stl, BrokenFilesGiveTheirErrors) {
  std::string cut = binary(kTris);
  cut.resize(cut.size() - 7);
  EXPECT_NE(errorOf(cut).find("truncated binary STL: the header counts 3 triangles, which need "
                              "84 + 50 x 3 = 234 bytes; the file has 227"),
            std::string::npos)
      << errorOf(cut);
  EXPECT_NE(errorOf("abc").find("m.stl: STL: truncated: 3 bytes"), std::string::npos);

  std::vector<Tri> nan = kTris;
  nan[1][2].y = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(errorOf(binary(nan)).find("triangle 1: vertex"), std::string::npos);
  EXPECT_NE(errorOf(binary(nan)).find("is not finite"), std::string::npos);

  std::vector<Tri> flat = kTris;
  flat[0][2] = Vec3{2, 0, 0}; // collinear
  flat[2][1] = flat[2][0];    // repeated vertex
  EXPECT_NE(errorOf(ascii(flat)).find("2 of 3 triangles have zero area (the first: triangle 0)"),
            std::string::npos)
      << errorOf(ascii(flat));

  std::string syntax = ascii(kTris);
  syntax.replace(syntax.find("endloop"), 7, "endlop");
  EXPECT_NE(errorOf(syntax).find("line 7: expected \"endloop\", got \"endlop\""), std::string::npos)
      << errorOf(syntax);
  std::string number = ascii(kTris);
  number.replace(number.find("vertex 1.000000"), 15, "vertex 1.0x");
  EXPECT_NE(errorOf(number).find("expected a number, got \"1.0x\""), std::string::npos)
      << errorOf(number);
  EXPECT_NE(errorOf("solid x\n  facet normal 0 0 1\n").find("expected \"outer\", got the end"),
            std::string::npos);
  EXPECT_NE(errorOf("solid empty\nendsolid empty\n").find("no triangles"), std::string::npos);
}
