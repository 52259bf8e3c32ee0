#include "electrodem/io/stl.hpp"

#include "electrodem/io/input_file.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace electrodem::io {

namespace {

[[noreturn]] void fail(const std::string& file, const std::string& problem) {
  throw ScenarioError(file + ": STL: " + problem);
}

std::uint32_t le32(const char* p) {
  std::uint32_t v = 0;
  for (int k = 3; k >= 0; --k) v = (v << 8) | static_cast<unsigned char>(p[k]);
  return v;
}

float leFloat(const char* p) {
  const std::uint32_t bits = le32(p);
  float f;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}

/// A token as a message shows it (appended, not "\"" + ...: GCC 12's -Wrestrict misfires).
std::string got(std::string_view token) {
  if (token.empty()) return "the end of the file";
  std::string s(1, '"');
  s += echoed(token);
  s += '"';
  return s;
}

/// Whitespace-separated tokens with their line numbers.
struct Tokens {
  std::string_view text;
  std::size_t pos = 0;
  int line = 1;
  std::string_view next() {
    while (pos < text.size() && std::isspace(static_cast<unsigned char>(text[pos])))
      if (text[pos++] == '\n') ++line;
    const std::size_t start = pos;
    while (pos < text.size() && !std::isspace(static_cast<unsigned char>(text[pos]))) ++pos;
    return text.substr(start, pos - start);
  }
};

void expect(Tokens& t, std::string_view word, const std::string& file) {
  const std::string_view token = t.next();
  if (token != word)
    fail(file, "line " + std::to_string(t.line) + ": expected \"" + std::string(word) + "\", got " +
                   got(token));
}

double number(Tokens& t, const std::string& file) {
  const std::string_view s = t.next();
  double v = 0;
  const char* b = s.data();
  if (!s.empty() && *b == '+') ++b; // from_chars refuses a leading '+'
  const auto [end, ec] = std::from_chars(b, s.data() + s.size(), v);
  if (s.empty() || ec != std::errc{} || end != s.data() + s.size())
    fail(file, "line " + std::to_string(t.line) + ": expected a number, got " + got(s));
  return v;
}

void readAscii(std::string_view text, const std::string& file, StlMesh& m) {
  Tokens t{withoutBom(text)};
  expect(t, "solid", file);
  // The solid's name: the rest of the first line.
  while (t.pos < t.text.size() && t.text[t.pos] != '\n') ++t.pos;
  for (;;) {
    const std::string_view w = t.next();
    if (w == "endsolid") break;
    if (w != "facet")
      fail(file, "line " + std::to_string(t.line) + ": expected \"facet\" or \"endsolid\", got " +
                     got(w));
    expect(t, "normal", file);
    for (int k = 0; k < 3; ++k) (void)number(t, file);
    expect(t, "outer", file);
    expect(t, "loop", file);
    TriangleMesh::Triangle tr;
    for (Vec3& v : tr) {
      expect(t, "vertex", file);
      v.x = number(t, file), v.y = number(t, file), v.z = number(t, file);
    }
    expect(t, "endloop", file);
    expect(t, "endfacet", file);
    m.triangles.push_back(tr);
  }
}

} // namespace

StlMesh parseStl(std::string_view bytes, const std::string& file, double scale,
                 const Vec3& translate) {
  StlMesh m;
  const std::uint64_t size = bytes.size();
  const std::uint64_t count = size >= 84 ? le32(bytes.data() + 80) : 0;
  const bool sizeMatches = size >= 84 && 84 + 50 * count == size;
  const std::string_view head = withoutBom(bytes).substr(0, 5);
  if (sizeMatches) {
    m.binary = true;
    m.triangles.resize(count);
    for (std::uint64_t t = 0; t < count; ++t) {
      const char* rec = bytes.data() + 84 + 50 * t + 12; // after the stored normal
      for (int k = 0; k < 3; ++k)
        m.triangles[t][static_cast<std::size_t>(k)] = {
            leFloat(rec + 12 * k), leFloat(rec + 12 * k + 4), leFloat(rec + 12 * k + 8)};
    }
  } else if (head == "solid") {
    readAscii(bytes, file, m);
  } else if (size < 84) {
    fail(file, "truncated: " + std::to_string(size) +
                   " bytes, neither ASCII (it does not begin with \"solid\") nor binary (at "
                   "least 84 bytes: an 80-byte header and the triangle count)");
  } else {
    fail(file, "truncated binary STL: the header counts " + std::to_string(count) +
                   " triangles, which need 84 + 50 x " + std::to_string(count) + " = " +
                   std::to_string(84 + 50 * count) + " bytes; the file has " +
                   std::to_string(size));
  }
  if (m.triangles.empty()) fail(file, "no triangles; accepted: at least one facet");
  std::size_t degenerate = 0, firstDegenerate = 0;
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    TriangleMesh::Triangle& tr = m.triangles[t];
    for (Vec3& v : tr) {
      if (!isFinite(v))
        fail(file, "triangle " + std::to_string(t) + ": vertex (" + std::to_string(v.x) + ", " +
                       std::to_string(v.y) + ", " + std::to_string(v.z) +
                       ") is not finite; accepted: finite coordinates");
      v = scale * v + translate;
    }
    if (!(norm(cross(tr[1] - tr[0], tr[2] - tr[0])) > 0.0) && degenerate++ == 0)
      firstDegenerate = t;
  }
  if (degenerate > 0)
    fail(file, std::to_string(degenerate) + " of " + std::to_string(m.triangles.size()) +
                   " triangles have zero area (the first: triangle " +
                   std::to_string(firstDegenerate) +
                   "); accepted: triangles with three distinct, non-collinear vertices");
  return m;
}

} // namespace electrodem::io
