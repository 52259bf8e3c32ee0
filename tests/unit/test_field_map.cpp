// Unit tests of "fields and charges as a printer has them"
// (docs/fields.md): field maps (trilinear interpolation, the outside rule, the .vti and CSV
// readers and their messages), E and B in separate regions, per-species charge rules with a
// seeded spread.
#include "electrodem/force/models/field_map.hpp"
#include "electrodem/force/models/lorentz.hpp"
#include "electrodem/io/field_map.hpp"
#include "electrodem/io/scenario.hpp"
#include "electrodem/state/particles.hpp"
#include "electrodem/state/species.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numeric>
#include <random>
#include <string>
#include <vector>

using namespace electrodem;
using namespace electrodem::io;

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

void expectHas(const std::string& what, std::initializer_list<const char*> parts) {
  for (const char* p : parts)
    EXPECT_NE(what.find(p), std::string::npos) << what << "\n  lacks: " << p;
}

FieldMap grid(std::array<std::size_t, 3> dims, Vec3 origin, Vec3 spacing) {
  FieldMap m;
  m.dims = dims;
  m.origin = origin;
  m.spacing = spacing;
  m.values.assign(dims[0] * dims[1] * dims[2], Vec3{});
  return m;
}

Vec3 pointOf(const FieldMap& m, std::size_t i, std::size_t j, std::size_t k) {
  return {m.origin.x + static_cast<double>(i) * m.spacing.x,
          m.origin.y + static_cast<double>(j) * m.spacing.y,
          m.origin.z + static_cast<double>(k) * m.spacing.z};
}

/// Fills every grid point with f(point).
template <class F>
void fill(FieldMap& m, F f) {
  for (std::size_t k = 0; k < m.dims[2]; ++k)
    for (std::size_t j = 0; j < m.dims[1]; ++j)
      for (std::size_t i = 0; i < m.dims[0]; ++i)
        m.values[i + m.dims[0] * (j + m.dims[1] * k)] = f(pointOf(m, i, j, k));
}

/// A point uniformly inside the grid's box.
Vec3 inside(const FieldMap& m, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  return {m.origin.x + u(rng) * m.spacing.x * static_cast<double>(m.dims[0] - 1),
          m.origin.y + u(rng) * m.spacing.y * static_cast<double>(m.dims[1] - 1),
          m.origin.z + u(rng) * m.spacing.z * static_cast<double>(m.dims[2] - 1)};
}

// A linear field E = A r + b (A a general 3x3 matrix).
Vec3 linear(const Vec3& r) {
  return {2.0 * r.x - 1.5 * r.y + 0.25 * r.z + 3.0, -0.5 * r.x + 4.0 * r.y - 2.0 * r.z - 1.0,
          1.25 * r.x + 0.75 * r.y + 5.0 * r.z + 0.5};
}

} // namespace

// ------------------------------------------------------------------ interpolation

TEST(FieldMap, UniformMapEqualsTheUniformField) {
  // Every lerp step is a + t (b - a) with b == a: exactly a; and 0 + a == a. So a map holding
  // E0 at every point gives E0 bit for bit, and the force q (0 + E0) the uniform law's q E0.
  const Vec3 e0{-123.456, 7.0e3, 1.0 / 3.0}, b0{0.0, 0.2, -0.7};
  FieldMap me = grid({3, 4, 5}, {-1.0, -2.0, 0.5}, {0.5, 0.25, 0.3});
  FieldMap mb = me;
  fill(me, [&](const Vec3&) { return e0; });
  fill(mb, [&](const Vec3&) { return b0; });
  LorentzLaw uniform;
  uniform.electric = e0;
  uniform.magnetic = b0;
  LorentzLaw mapped;
  mapped.electricMap = std::make_shared<const FieldMap>(me);
  mapped.magneticMap = std::make_shared<const FieldMap>(mb);
  EXPECT_TRUE(mapped.active());
  std::mt19937_64 rng(7);
  for (int n = 0; n < 1000; ++n) {
    const Vec3 r = inside(me, rng);
    const Vec3 v{1.5, -2.0, 0.25};
    ASSERT_EQ(mapped.force(1.0e-9, r, v), uniform.force(1.0e-9, r, v)) << n;
  }
}

TEST(FieldMap, LinearFieldIsInterpolatedExactly) {
  // Trilinear interpolation reproduces any function linear in each coordinate, so E = A r + b
  // exactly, up to rounding: the grid values, u = (r - o) / h and the seven lerps each round
  // to ~1 ulp of quantities of size |E|max, so 64 eps |E|max is a wide bound; a quadratic
  // field (below) misses by far more, so this test can tell.
  // Dyadic origin and spacing: the grid points below are exact, none rounds off the grid.
  FieldMap m = grid({4, 3, 6}, {-0.25, 1.0, -2.0}, {0.25, 0.5, 0.125});
  fill(m, linear);
  double emax = 0.0;
  for (const Vec3& v : m.values)
    emax = std::max({emax, std::abs(v.x), std::abs(v.y), std::abs(v.z)});
  const double tol = 64 * kEps * emax;
  std::mt19937_64 rng(11);
  for (int n = 0; n < 2000; ++n) {
    const Vec3 r = inside(m, rng);
    const Vec3 got = m.at(r), want = linear(r);
    ASSERT_NEAR(got.x, want.x, tol) << n;
    ASSERT_NEAR(got.y, want.y, tol) << n;
    ASSERT_NEAR(got.z, want.z, tol) << n;
  }
  // The grid points themselves, the last face included (u == n - 1: the last cell, t = 1).
  for (std::size_t k = 0; k < m.dims[2]; ++k)
    for (std::size_t j = 0; j < m.dims[1]; ++j)
      for (std::size_t i = 0; i < m.dims[0]; ++i) {
        const Vec3 r = pointOf(m, i, j, k);
        EXPECT_NEAR(norm(m.at(r) - linear(r)), 0.0, tol);
      }
  // Not multilinear: x^2 is interpolated with an error of h^2 / 4 = 1/64 mid-cell.
  FieldMap q = m;
  fill(q, [](const Vec3& r) { return Vec3{r.x * r.x, 0.0, 0.0}; });
  const Vec3 mid{-0.25 + 0.125, 1.2, -1.9};
  EXPECT_NEAR(q.at(mid).x - mid.x * mid.x, 1.0 / 64.0, 1e-12);
}

TEST(FieldMap, OutsideRule) {
  FieldMap m = grid({2, 3, 2}, {0.0, 0.0, 0.0}, {1.0, 1.0, 1.0});
  fill(m, linear);
  // Zero (the default): no field anywhere off the grid, even just past a face.
  EXPECT_EQ(m.at({-1e-12, 0.5, 0.5}), Vec3{});
  EXPECT_EQ(m.at({0.5, 2.0 + 1e-12, 0.5}), Vec3{});
  EXPECT_EQ(m.at({0.5, 0.5, 7.0}), Vec3{});
  EXPECT_EQ(m.at({std::nan(""), 0.5, 0.5}), Vec3{});
  EXPECT_NE(m.at({0.5, 2.0, 0.5}), Vec3{}); // on the face: inside
  // Clamp: the value at the coordinates clamped into the grid.
  m.outside = FieldMap::Outside::Clamp;
  EXPECT_EQ(m.at({-5.0, 0.5, 0.25}), m.at({0.0, 0.5, 0.25}));
  EXPECT_EQ(m.at({0.5, 9.0, -3.0}), m.at({0.5, 2.0, 0.0}));
  EXPECT_EQ(m.at({10.0, 10.0, 10.0}), m.values.back());
}

TEST(FieldMap, ValidateNamesTheProblem) {
  FieldMap m = grid({2, 2, 2}, {}, {1, 1, 1});
  EXPECT_NO_THROW(m.validate());
  FieldMap bad = m;
  bad.dims = {1, 2, 2};
  bad.values.resize(4);
  try {
    bad.validate();
    ADD_FAILURE();
  } catch (const InvalidArgument& e) {
    expectHas(e.what(), {"points along x", ">= 2", "got 1"});
  }
  bad = m;
  bad.spacing.z = 0.0;
  EXPECT_THROW(bad.validate(), InvalidArgument);
  bad = m;
  bad.values.pop_back();
  EXPECT_THROW(bad.validate(), InvalidArgument);
}

// ------------------------------------------------------------------ regions

TEST(FieldRegions, EAndBEachInTheirOwnRegion) {
  LorentzLaw law;
  law.electric = {100.0, -50.0, 25.0};
  law.magnetic = {0.0, 0.0, 2.0};
  // E where x < 0, B where z < 1.
  law.setRegions(FieldRegion::belowX(0.0), FieldRegion::halfSpace({0.0, 0.0, 1.0}, 1.0));
  EXPECT_TRUE(law.separateRegions);
  const double q = 3.0e-9;
  const Vec3 v{1.0, 2.0, -0.5};
  // Where only B acts the force is q v x B, bit for bit; where only E, q E.
  EXPECT_EQ(law.force(q, {1.0, 0.0, 0.0}, v), q * cross(v, law.magnetic));
  EXPECT_EQ(law.force(q, {-1.0, 0.0, 5.0}, v), q * law.electric);
  EXPECT_EQ(law.force(q, {-1.0, 0.0, 0.0}, v), q * (law.electric + cross(v, law.magnetic)));
  EXPECT_EQ(law.force(q, {1.0, 0.0, 5.0}, v), Vec3{});
  // A shared region: the expression of before separate regions.
  law.setRegion(law.electricRegion);
  EXPECT_EQ(law.force(q, {-1.0, 0.0, 5.0}, v), q * (law.electric + cross(v, law.magnetic)));
}

namespace {

const std::string kBase = R"(
[scenario]
name = "t"
duration = 0.01

[[species]]
name = "a"

[[particles.inline]]
position = [0.0, 0.0, 0.0]
radius = 0.1
species = "a"
)";

std::string errorOf(const std::string& text) {
  try {
    parseScenario(text, "in.toml");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  ADD_FAILURE() << "parsed:\n" << text;
  return {};
}

} // namespace

TEST(FieldRegions, ScenarioKeysAndEcho) {
  const Scenario s = parseScenario(kBase + R"(
[electric]
E = [1.0, 0.0, 0.0]
B = [0.0, 0.0, 1.0]
E_region = { kind = "half_space", normal = [0.0, 0.0, 2.0], offset = 0.5 }
B_region = { kind = "box", lo = [-1.0, -1.0, -1.0], hi = [1.0, 1.0, 1.0] }
)",
                                   "in.toml");
  const LorentzLaw& l = s.model.lorentz;
  EXPECT_EQ(l.electricRegion.kind, FieldRegion::Kind::HalfSpace);
  EXPECT_EQ(l.electricRegion.normal, (Vec3{0.0, 0.0, 1.0})); // normalised
  EXPECT_EQ(l.electricRegion.offset, 0.5);
  EXPECT_EQ(l.magneticRegion.kind, FieldRegion::Kind::Box);
  // The echo reads back to the same regions.
  const Scenario back = parseScenario(resolvedToml(s), "resolved.toml");
  EXPECT_EQ(back.model.lorentz.electricRegion, l.electricRegion);
  EXPECT_EQ(back.model.lorentz.magneticRegion, l.magneticRegion);
  EXPECT_EQ(resolvedToml(back), resolvedToml(s));
  // Only E_region: B everywhere (region's default).
  const Scenario e =
      parseScenario(kBase + "[electric]\nE_region = { kind = \"below_x\", x0 = 2.0 }\n", "in.toml");
  EXPECT_EQ(e.model.lorentz.electricRegion, FieldRegion::belowX(2.0));
  EXPECT_EQ(e.model.lorentz.magneticRegion, FieldRegion::everywhere());
  // `region` alone sets both, and is echoed as before (no E_region / B_region).
  const Scenario both =
      parseScenario(kBase + "[electric]\nregion = \"below_x\"\nx0 = 2.0\n", "in.toml");
  EXPECT_EQ(both.model.lorentz.magneticRegion, FieldRegion::belowX(2.0));
  EXPECT_EQ(resolvedToml(both).find("E_region"), std::string::npos);
}

TEST(FieldRegions, BadRegionKeys) {
  expectHas(errorOf(kBase + "[electric]\nregion = \"below_x\"\nx0 = 1.0\nB_region = { kind = "
                            "\"everywhere\" }\n"),
            {"in.toml:", "electric.B_region", "given together with region",
             "either region, or E_region and/or B_region"});
  expectHas(errorOf(kBase + "[electric]\nE_region = { kind = \"half_space\", normal = [0.0, 0.0, "
                            "0.0] }\n"),
            {"electric.E_region.normal", "not all zero"});
  expectHas(errorOf(kBase + "[electric]\nE_region = { kind = \"disk\" }\n"),
            {"electric.E_region.kind", "unknown value", "half_space"});
  expectHas(errorOf(kBase + "[electric]\nE_region = { kind = \"box\", lo = [0.0, 0.0, 0.0], hi = "
                            "[1.0, 1.0, 1.0], x0 = 3.0 }\n"),
            {"electric.E_region.x0", "unknown key"});
  expectHas(errorOf(kBase + "[electric]\nE_map_scale = 2.0\n"),
            {"electric.E_map_scale", "given without E_map"});
}

// ------------------------------------------------------------------ readers

namespace {

std::string vtiAscii(const FieldMap& m, const std::string& extra = {}) {
  std::string s = "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" "
                  "byte_order=\"LittleEndian\">\n";
  auto num = [](double v) {
    char b[64];
    std::snprintf(b, sizeof b, "%.17g", v);
    return std::string(b);
  };
  s += "<ImageData WholeExtent=\"0 " + std::to_string(m.dims[0] - 1) + " 0 " +
       std::to_string(m.dims[1] - 1) + " 0 " + std::to_string(m.dims[2] - 1) + "\" Origin=\"" +
       num(m.origin.x) + " " + num(m.origin.y) + " " + num(m.origin.z) + "\" Spacing=\"" +
       num(m.spacing.x) + " " + num(m.spacing.y) + " " + num(m.spacing.z) + "\">\n";
  s += "<Piece Extent=\"0 0 0 0 0 0\">\n<PointData Vectors=\"E\">\n" + extra;
  s += "<DataArray type=\"Float64\" Name=\"E\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (const Vec3& v : m.values) s += num(v.x) + " " + num(v.y) + " " + num(v.z) + "\n";
  s += "</DataArray>\n</PointData>\n</Piece>\n</ImageData>\n</VTKFile>\n";
  return s;
}

std::string base64(const std::string& bytes) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    std::uint32_t n = static_cast<unsigned char>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) n |= static_cast<unsigned char>(bytes[i + 1]) << 8;
    if (i + 2 < bytes.size()) n |= static_cast<unsigned char>(bytes[i + 2]);
    out += t[(n >> 18) & 63];
    out += t[(n >> 12) & 63];
    out += i + 1 < bytes.size() ? t[(n >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? t[n & 63] : '=';
  }
  return out;
}

/// The same map as a binary (base64) .vti, Float32 values with a UInt32 header.
std::string vtiBinary32(const FieldMap& m) {
  std::string ascii = vtiAscii(m);
  std::string data;
  const std::uint32_t bytes = static_cast<std::uint32_t>(m.values.size() * 3 * 4);
  data.append(reinterpret_cast<const char*>(&bytes), 4);
  for (const Vec3& v : m.values)
    for (double c : {v.x, v.y, v.z}) {
      const float f = static_cast<float>(c);
      data.append(reinterpret_cast<const char*>(&f), 4);
    }
  const std::size_t a = ascii.find("<DataArray"), b = ascii.find("</DataArray>");
  return ascii.substr(0, a) +
         "<DataArray type=\"Float32\" Name=\"E\" NumberOfComponents=\"3\" format=\"binary\">\n" +
         base64(data) + "\n" + ascii.substr(b);
}

FieldMap smallMap() {
  FieldMap m = grid({3, 2, 4}, {-1.0, 0.5, 2.0}, {0.5, 0.25, 0.125});
  // Values exact in float, so the Float32 file reads back the same doubles.
  for (std::size_t k = 0; k < m.values.size(); ++k)
    m.values[k] = {static_cast<double>(k), -0.5 * static_cast<double>(k), 0.25};
  return m;
}

std::string csvOf(const FieldMap& m, bool shuffled) {
  std::vector<std::string> rows;
  for (std::size_t k = 0; k < m.dims[2]; ++k)
    for (std::size_t j = 0; j < m.dims[1]; ++j)
      for (std::size_t i = 0; i < m.dims[0]; ++i) {
        const Vec3 r = pointOf(m, i, j, k);
        const Vec3& v = m.values[i + m.dims[0] * (j + m.dims[1] * k)];
        char b[256];
        std::snprintf(b, sizeof b, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", r.x, r.y, r.z, v.x, v.y,
                      v.z);
        rows.emplace_back(b);
      }
  if (shuffled) std::shuffle(rows.begin(), rows.end(), std::mt19937_64(3));
  return "x,y,z,Ex,Ey,Ez\n" + std::accumulate(rows.begin(), rows.end(), std::string());
}

void expectSameMap(const FieldMap& a, const FieldMap& b) {
  EXPECT_EQ(a.dims, b.dims);
  EXPECT_EQ(a.origin, b.origin);
  EXPECT_EQ(a.spacing, b.spacing);
  EXPECT_EQ(a.values, b.values);
}

std::string vtiError(const std::string& text, const std::string& array = {}) {
  try {
    parseVti(text, "f.vti", array);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  ADD_FAILURE() << "read:\n" << text;
  return {};
}

std::string csvError(const std::string& text) {
  try {
    parseFieldCsv(text, "f.csv");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  ADD_FAILURE() << "read:\n" << text;
  return {};
}

} // namespace

TEST(FieldMapFiles, VtiAsciiAndBinaryAndCsvReadTheSameMap) {
  const FieldMap m = smallMap();
  expectSameMap(parseVti(vtiAscii(m), "f.vti"), m);
  expectSameMap(parseVti(vtiBinary32(m), "f.vti"), m);
  expectSameMap(parseFieldCsv(csvOf(m, false), "f.csv"), m);
  expectSameMap(parseFieldCsv(csvOf(m, true), "f.csv"), m); // rows in any order
  expectSameMap(parseFieldMap(csvOf(m, true), "dir/F.CSV"), m);
  // An extent that does not start at 0 moves the origin by extent * spacing.
  std::string shifted = vtiAscii(m);
  shifted.replace(shifted.find("WholeExtent=\"0 2"), 16, "WholeExtent=\"2 4");
  EXPECT_EQ(parseVti(shifted, "f.vti").origin, (Vec3{0.0, 0.5, 2.0}));
}

TEST(FieldMapFiles, VtiErrors) {
  const FieldMap m = smallMap();
  const std::string good = vtiAscii(m);
  expectHas(vtiError("<VTKFile type=\"PolyData\">"), {"f.vti: .vti", "PolyData", "ImageData"});
  std::string t = good;
  t.replace(t.find("WholeExtent=\"0 2"), 16, "WholeExtent=\"0 0");
  expectHas(vtiError(t), {"is not 2 or more points", "2 points per axis"});
  t = good;
  t.replace(t.find("WholeExtent=\"0 2"), 16, "WholeExtent=\"0 9999999999");
  expectHas(vtiError(t), {"is larger than the file"});
  t = good;
  t.replace(t.find("format=\"ascii\""), 14, "format=\"appended\"");
  expectHas(vtiError(t), {"format \"appended\"", "\"ascii\" or \"binary\""});
  t = good;
  t.replace(t.find("byte_order"), 0, "compressor=\"vtkZLibDataCompressor\" ");
  expectHas(vtiError(t), {"compressed", "uncompressed"});
  t = good;
  t.replace(t.find("0.25\n</DataArray>"), 5, "");
  expectHas(vtiError(t), {"has 71 numbers", "72 (3 per point of the 3 x 2 x 4 grid)"});
  // Two 3-component arrays: the name chooses; without one, the message lists them.
  const std::string two = vtiAscii(
      m, "<DataArray type=\"Float64\" Name=\"J\" NumberOfComponents=\"3\" "
         "format=\"ascii\">" +
             [] {
               std::string z;
               for (int k = 0; k < 72; ++k) z += "0 ";
               return z;
             }() +
             "</DataArray>\n");
  expectHas(vtiError(two), {"several 3-component", "\"J\", \"E\""});
  expectSameMap(parseVti(two, "f.vti", "E"), m);
  expectHas(vtiError(two, "B"), {"no 3-component PointData array named \"B\"", "\"J\", \"E\""});
}

TEST(FieldMapFiles, CsvErrors) {
  const FieldMap m = smallMap();
  const std::string good = csvOf(m, false);
  expectHas(csvError("x,y,z,E\n0,0,0,1\n"), {"f.csv:1: CSV", "wrong header", "x,y,z,Ex,Ey,Ez"});
  // A missing point: the message names it and the grid.
  std::string t = good;
  const std::size_t line3 = t.find('\n', t.find('\n', t.find('\n') + 1) + 1) + 1;
  t.erase(line3, t.find('\n', line3) + 1 - line3); // the 3rd data row: (0, 0.5, 2)
  expectHas(csvError(t), {"f.csv: CSV", "(0, 0.5, 2) is missing", "23 rows for a 3 x 2 x 4 grid"});
  // A point twice: both lines named.
  t = good +
      good.substr(good.find('\n') + 1, good.find('\n', good.find('\n') + 1) - good.find('\n'));
  expectHas(csvError(t), {"f.csv:26: CSV", "the point of line 2 again"});
  // Not regular: one x value moved.
  t = "x,y,z,Ex,Ey,Ez\n";
  for (double x : {0.0, 1.0, 3.0})
    for (double y : {0.0, 1.0})
      for (double z : {0.0, 1.0})
        t += std::to_string(x) + "," + std::to_string(y) + "," + std::to_string(z) + ",0,0,0\n";
  expectHas(csvError(t), {"not a regular grid", "x values are not equally spaced"});
  // Points on a diagonal: equally spaced coordinates, but 10 rows for a 10^3 grid.
  t = "x,y,z,Ex,Ey,Ez\n";
  for (int k = 0; k < 10; ++k)
    t += std::to_string(k) + "," + std::to_string(k) + "," + std::to_string(k) + ",0,0,0\n";
  expectHas(csvError(t), {"not a regular grid: 10 rows", "10 x 10 x 10 grid"});
  // Bad dims: one y value only.
  expectHas(csvError("x,y,z,a,b,c\n0,0,0,1,1,1\n1,0,0,1,1,1\n0,0,1,1,1,1\n1,0,1,1,1,1\n"),
            {"1 distinct y value", "at least 2 per axis"});
  expectHas(csvError("x,y,z,a,b,c\n0,0,0,1,nan,1\n"), {"f.csv:2: CSV", "column 5", "finite"});
  expectHas(csvError("x,y,z,a,b,c\n0,0,0,1,1\n"), {"f.csv:2: CSV", "5 columns"});
  try {
    parseFieldMap("", "f.txt");
    ADD_FAILURE();
  } catch (const ScenarioError& e) {
    expectHas(e.what(), {"f.txt", "unknown field map format", ".vti", ".csv"});
  }
}

TEST(FieldMapFiles, ScenarioReadsTheMapNextToItAndRecordsItsDigest) {
  const auto dir = std::filesystem::path(testing::TempDir()) / "field_map_scenario";
  std::filesystem::create_directories(dir);
  FieldMap m = grid({2, 2, 2}, {-1.0, -1.0, -1.0}, {2.0, 2.0, 2.0});
  fill(m, linear);
  std::ofstream(dir / "e.vti") << vtiAscii(m);
  const std::string text = kBase + R"(
[electric]
E = [10.0, 0.0, 0.0]
E_map = "e.vti"
E_map_scale = 2.0
E_map_outside = "clamp"
)";
  std::ofstream(dir / "s.toml") << text;
  const Scenario s = loadScenario((dir / "s.toml").string());
  EXPECT_EQ(s.electricMap.path, (dir / "e.vti").string()); // absolute
  const BuiltScenario b = build(s);
  ASSERT_TRUE(b.model.lorentz.electricMap);
  EXPECT_FALSE(b.model.lorentz.magneticMap);
  const FieldMap& got = *b.model.lorentz.electricMap;
  EXPECT_EQ(got.outside, FieldMap::Outside::Clamp);
  EXPECT_EQ(got.values[3], 2.0 * m.values[3]); // scaled
  // The uniform part and the map add.
  const Vec3 r{0.25, -0.5, 0.5};
  EXPECT_EQ(b.model.lorentz.electricAt(r), (Vec3{10.0, 0.0, 0.0} + got.at(r)));
  const auto rec =
      std::find_if(b.inputFiles.begin(), b.inputFiles.end(),
                   [](const InputFileDigest& d) { return d.role == "electric.E_map"; });
  ASSERT_NE(rec, b.inputFiles.end());
  EXPECT_EQ(rec->path, (dir / "e.vti").string());
  // A missing file: the scenario, the key and the path named.
  std::filesystem::remove(dir / "e.vti");
  try {
    build(s);
    ADD_FAILURE();
  } catch (const ScenarioError& e) {
    expectHas(e.what(), {"s.toml", "electric.E_map", "e.vti"});
  }
}

// ------------------------------------------------------------------ charges

namespace {

SpeciesTable twoSpecies() {
  SpeciesTable t;
  Species a;
  a.name = "binder";
  a.density = 1200.0;
  t.add(a);
  Species b;
  b.name = "functional";
  b.density = 4000.0;
  t.add(b);
  return t;
}

ParticleStore manyParticles(const SpeciesTable& sp, std::size_t n) {
  ParticleStore s;
  for (std::size_t k = 0; k < n; ++k) {
    ParticleSpec p;
    p.position = {static_cast<double>(k), 0.0, 0.0};
    p.radius = 1e-6 * (1.0 + 0.001 * static_cast<double>(k % 7));
    p.species = static_cast<std::uint32_t>(k % 2);
    s.add(p, sp);
  }
  return s;
}

struct Moments {
  double mean = 0.0, sd = 0.0;
};

/// The mean and standard deviation of q_i / q0_i over the particles of species `sp`.
Moments relative(const ParticleStore& s, const ChargeLaw& law, std::uint32_t sp) {
  std::vector<double> x;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.species(i) == sp)
      x.push_back(s.charge(i) / chargeFor(law.rule, law.qbar, s.radius(i), s.mass(i)));
  Moments m;
  for (double v : x) m.mean += v;
  m.mean /= static_cast<double>(x.size());
  for (double v : x) m.sd += (v - m.mean) * (v - m.mean);
  m.sd = std::sqrt(m.sd / static_cast<double>(x.size() - 1));
  return m;
}

} // namespace

TEST(Charges, PerSpeciesRulesWithoutSpreadAreExact) {
  const SpeciesTable sp = twoSpecies();
  ParticleStore s = manyParticles(sp, 10);
  const std::vector<ChargeLaw> laws{{ChargeRule::PerParticle, -2.0e-15},
                                    {ChargeRule::PerUnitMass, 3.0e-3}};
  assignCharges(s, laws, 1);
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.species(i) == 0)
      EXPECT_EQ(s.charge(i), -2.0e-15);
    else
      EXPECT_EQ(s.charge(i), 3.0e-3 * s.mass(i));
}

TEST(Charges, SpreadHasItsMomentsAndIsSeeded) {
  // N draws of q / q0 = 1 + s xi: the sample mean has standard error sigma / sqrt(N), the
  // sample standard deviation ~ sigma / sqrt(2N) (normal) or a sqrt(12/45) / (2 sqrt N)
  // (uniform of half-width a, from Var(xi^2) = 4 a^4 / 45); bounds at 5 of those errors fail
  // a correct generator with probability ~1e-6.
  const SpeciesTable sp = twoSpecies();
  constexpr std::size_t kN = 40000; // 20000 per species
  ParticleStore s = manyParticles(sp, kN);
  const ChargeLaw normal{ChargeRule::PerUnitArea, 5.0, 0.2, ChargeSpread::Normal};
  const ChargeLaw uniform{ChargeRule::PerUnitMass, 1.0e-3, 0.3, ChargeSpread::Uniform};
  assignCharges(s, {normal, uniform}, 42);
  const double n = kN / 2;
  const Moments mn = relative(s, normal, 0);
  EXPECT_NEAR(mn.mean, 1.0, 5 * 0.2 / std::sqrt(n));
  EXPECT_NEAR(mn.sd, 0.2, 5 * 0.2 / std::sqrt(2 * n));
  const Moments mu = relative(s, uniform, 1);
  EXPECT_NEAR(mu.mean, 1.0, 5 * (0.3 / std::sqrt(3.0)) / std::sqrt(n));
  EXPECT_NEAR(mu.sd, 0.3 / std::sqrt(3.0), 5 * 0.3 * std::sqrt(12.0 / 45.0) / (2 * std::sqrt(n)));
  // The uniform bounds: q0 (1 - a) <= q < q0 (1 + a), to rounding.
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.species(i) == 1) {
      const double x = s.charge(i) / (1.0e-3 * s.mass(i));
      ASSERT_GE(x, 0.7 - 1e-15);
      ASSERT_LT(x, 1.3 + 1e-15);
    }
  // Each particle's charge is a function of (seed, id): the same seed gives the same bits, a
  // store holding only the odd ids gives those particles the same charges, another seed
  // other charges.
  ParticleStore again = manyParticles(sp, kN);
  assignCharges(again, {normal, uniform}, 42);
  for (std::size_t i = 0; i < s.size(); ++i) ASSERT_EQ(again.charge(i), s.charge(i));
  ParticleStore odd = manyParticles(sp, 200);
  std::vector<std::size_t> evens;
  for (std::size_t i = 0; i < 200; i += 2) evens.push_back(i);
  odd.remove(evens); // ids go with their particles
  assignCharges(odd, {normal, uniform}, 42);
  for (std::size_t k = 0; k < odd.size(); ++k) ASSERT_EQ(odd.charge(k), s.charge(2 * k + 1));
  assignCharges(again, {normal, uniform}, 43);
  std::size_t same = 0;
  for (std::size_t i = 0; i < s.size(); ++i) same += again.charge(i) == s.charge(i);
  EXPECT_EQ(same, 0u);
}

TEST(Charges, ScenarioSpeciesKeysOverrideCharge) {
  const std::string text = R"(
[scenario]
name = "t"
duration = 0.01
seed = 5

[[species]]
name = "binder"
density = 1000.0
charge_rule = "per_particle"
qbar = -1e-15

[[species]]
name = "functional"
density = 3000.0
charge_spread = 0.1
charge_spread_kind = "uniform"

[charge]
rule = "per_unit_mass"
qbar = 2e-3

[[particles.inline]]
position = [0.0, 0.0, 0.0]
radius = 1e-5
species = "binder"

[[particles.inline]]
position = [1.0, 0.0, 0.0]
radius = 2e-5
species = "functional"
)";
  const Scenario s = parseScenario(text, "in.toml");
  const ChargeLaw f = chargeLawOf(s, 1);
  EXPECT_EQ(f.rule, ChargeRule::PerUnitMass);
  EXPECT_EQ(f.qbar, 2e-3);
  EXPECT_EQ(f.spread, 0.1);
  EXPECT_EQ(f.kind, ChargeSpread::Uniform);
  const BuiltScenario b = build(s);
  EXPECT_EQ(b.particles.charge(0), -1e-15);
  const double q0 = 2e-3 * b.particles.mass(1);
  EXPECT_EQ(b.particles.charge(1),
            chargeFor(f, 2e-5, b.particles.mass(1), counterUniform(5, b.particles.id(1), 0),
                      counterUniform(5, b.particles.id(1), 1)));
  EXPECT_NE(b.particles.charge(1), q0);
  EXPECT_LE(std::abs(b.particles.charge(1) / q0 - 1.0), 0.1 + 1e-15);
  // The echo keeps the species' keys and reads back to the same scenario.
  const std::string echo = resolvedToml(s);
  expectHas(echo, {"charge_rule = \"per_particle\"", "charge_spread = 0.1"});
  EXPECT_EQ(resolvedToml(parseScenario(echo, "r.toml")), echo);
  // Without a spread or species keys nothing new is echoed.
  EXPECT_EQ(resolvedToml(parseScenario(kBase, "in.toml")).find("spread"), std::string::npos);
  expectHas(errorOf(kBase + "[charge]\nspread = -0.1\n"), {"charge.spread", "value out of range"});
  expectHas(errorOf(kBase + "[charge]\nspread_kind = \"gauss\"\n"),
            {"charge.spread_kind", "\"normal\", \"uniform\""});
}
