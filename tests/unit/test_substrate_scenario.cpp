// Scenario keys of patterned substrates (docs/substrates.md): [[walls]]
// shape = "plane" | "box" | "mesh", the mesh's STL file relative to the scenario with its
// digest recorded, and the errors (box corners, missing file, a substrate that is no plane).
#include "electrodem/io/scenario.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

using namespace electrodem;
using namespace electrodem::io;

namespace {

const std::string kHead = R"(
[scenario]
name = "t"
duration = 0.01

[[species]]
name = "a"

[[particles.inline]]
position = [0.0, 0.0, 0.0]
radius = 0.1
species = "a"

[[walls]]
point = [-2.0, 0.0, 0.0]
species = "a"
)";

std::filesystem::path tempDir() {
  const auto d = std::filesystem::temp_directory_path() /
                 ("electrodem_substrate_" +
                  std::to_string(::testing::UnitTest::GetInstance()->current_test_info()->line()));
  std::filesystem::create_directories(d);
  return d;
}

void writeText(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

const std::string kStl = "solid t\n facet normal 0 0 1\n  outer loop\n   vertex -1 -1 -1\n"
                         "   vertex -1 1 -1\n   vertex -1 0 1\n  endloop\n endfacet\nendsolid t\n";

std::string errorOf(const std::string& text, const std::filesystem::path& file) {
  try {
    build(parseScenario(text, file.string()));
  } catch (const ScenarioError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no ScenarioError for:\n" << text;
  return {};
}

} // namespace

TEST(SubstrateScenario, BoxAndMeshWallsAreReadBuiltAndEchoed) {
  const auto dir = tempDir();
  writeText(dir / "m.stl", kStl);
  const std::string text = kHead + R"(
[[walls]]
shape = "box"
lo = [-2.0, -0.5, -0.5]
hi = [-1.8, 0.5, 0.5]
species = "a"

[[walls]]
shape = "mesh"
file = "m.stl"
scale = 0.5
translate = [0.0, 0.0, 1.0]
species = "a"
)";
  const Scenario s = parseScenario(text, (dir / "in.toml").string());
  ASSERT_EQ(s.walls.size(), 3u);
  EXPECT_EQ(s.walls[0].shape, WallShape::Plane); // the default: existing files read unchanged
  EXPECT_EQ(s.walls[1].shape, WallShape::Box);
  EXPECT_EQ(s.walls[2].meshPath, (dir / "m.stl").string());
  const BuiltScenario b = buildModel(s);
  ASSERT_EQ(b.model.walls.size(), 3u);
  EXPECT_EQ(b.model.walls[1].box.hi, (Vec3{-1.8, 0.5, 0.5}));
  ASSERT_NE(b.model.walls[2].mesh, nullptr);
  EXPECT_EQ(b.model.walls[2].mesh->triangle(0)[2], (Vec3{-0.5, 0.0, 1.5})); // scaled, moved
  bool recorded = false;
  for (const InputFileDigest& d : b.inputFiles)
    recorded = recorded || (d.role == "walls[2].file" && d.bytes == kStl.size());
  EXPECT_TRUE(recorded);
  // The echo names the box and mesh shapes and reads back to itself.
  const std::string once = resolvedToml(s);
  EXPECT_EQ(once.find("shape = \"plane\""), std::string::npos); // planes echo as before
  EXPECT_NE(once.find("shape = \"mesh\""), std::string::npos);
  EXPECT_EQ(resolvedToml(parseScenario(once, (dir / "r.toml").string())), once);
  // No periodic domain: no period, every wall meets a sphere where it is.
  for (const Wall& w : b.model.walls) EXPECT_EQ(w.period, Vec3{});
  // Periodic along y and z: the box and the mesh get the periods and their bounding-box
  // centres (geometry/wall.hpp wallImage), the plane none.
  const BuiltScenario p = buildModel(parseScenario(
      text +
          "\n[domain]\nlo = [-3.0, -1.0, -2.0]\nhi = [1.0, 1.0, 2.0]\nperiodic = [\"y\", \"z\"]\n",
      (dir / "in.toml").string()));
  EXPECT_EQ(p.model.walls[0].period, Vec3{});
  EXPECT_EQ(p.model.walls[1].period, (Vec3{0.0, 2.0, 4.0}));
  EXPECT_EQ(p.model.walls[1].imageCentre, (Vec3{-1.9, 0.0, 0.0}));
  EXPECT_EQ(p.model.walls[2].period, (Vec3{0.0, 2.0, 4.0}));
  EXPECT_EQ(p.model.walls[2].imageCentre,
            0.5 * (p.model.walls[2].mesh->lo() + p.model.walls[2].mesh->hi()));
}

TEST(SubstrateScenario, BadWallsGiveClearErrors) {
  const auto dir = tempDir();
  const auto file = dir / "in.toml";
  std::string e = errorOf(kHead + "[[walls]]\nshape = \"box\"\nlo = [0, 0, 0]\nhi = [1, -1, 1]\n"
                                  "species = \"a\"\n",
                          file);
  EXPECT_NE(e.find("walls[1].hi"), std::string::npos) << e;
  EXPECT_NE(e.find("hi's components > lo's"), std::string::npos) << e;
  e = errorOf(kHead + "[[walls]]\nshape = \"mesh\"\nspecies = \"a\"\n", file);
  EXPECT_NE(e.find("walls[1].file"), std::string::npos) << e;
  EXPECT_NE(e.find("missing required key"), std::string::npos) << e;
  e = errorOf(kHead + "[[walls]]\nshape = \"mesh\"\nfile = \"none.stl\"\nspecies = \"a\"\n", file);
  EXPECT_NE(e.find("walls[1].file"), std::string::npos) << e;
  EXPECT_NE(e.find("none.stl"), std::string::npos) << e;
  e = errorOf(kHead + "[[walls]]\nshape = \"box\"\nnormal = [1, 0, 0]\nspecies = \"a\"\n", file);
  EXPECT_NE(e.find("applies only when walls[1].shape = \"plane\""), std::string::npos) << e;
  writeText(dir / "bad.stl", "solid x\nendsolid x\n");
  e = errorOf(kHead + "[[walls]]\nshape = \"mesh\"\nfile = \"bad.stl\"\nspecies = \"a\"\n", file);
  EXPECT_NE(e.find("STL: no triangles"), std::string::npos) << e;
  e = errorOf(kHead + "[[walls]]\nshape = \"box\"\nlo = [-3, -1, -1]\nhi = [-2.5, 1, 1]\nspecies = "
                      "\"a\"\n[analysis]\nsubstrate_wall = 1\n",
              file);
  EXPECT_NE(e.find("analysis.substrate_wall: walls[1] is a box"), std::string::npos) << e;
  e = errorOf(kHead + "[[walls]]\nshape = \"box\"\nlo = [-0.15, -1, -1]\nhi = [0.05, 1, 1]\n"
                      "species = \"a\"\n",
              file);
  EXPECT_NE(e.find("overlaps the wall"), std::string::npos) << e;
}
