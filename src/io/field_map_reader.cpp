#include "electrodem/io/field_map.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace electrodem::io {

namespace {

[[noreturn]] void fail(const std::string& where, const std::string& problem,
                       const std::string& accepted = {}) {
  throw ScenarioError(where + ": " + problem + (accepted.empty() ? "" : "; accepted: " + accepted));
}

std::string_view trim(std::string_view s) {
  while (!s.empty() &&
         (s.front() == ' ' || s.front() == '\t' || s.front() == '\r' || s.front() == '\n'))
    s.remove_prefix(1);
  while (!s.empty() &&
         (s.back() == ' ' || s.back() == '\t' || s.back() == '\r' || s.back() == '\n'))
    s.remove_suffix(1);
  return s;
}

std::string shortest(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

std::optional<double> toNumber(std::string_view s) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1); // from_chars refuses a leading '+'
  double v = 0.0;
  const auto res = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || res.ec != std::errc() || res.ptr != s.data() + s.size()) return std::nullopt;
  return v;
}

// ------------------------------------------------------------------ .vti

/// One XML start tag: its name and attributes (no entities: a .vti's are numbers and names).
struct Tag {
  std::string name;
  std::map<std::string, std::string> attr;
  std::size_t end = 0; ///< just past '>'
  bool selfClosing = false;
};

/// The next start tag named `name` at or after `from` (nullopt: none).
std::optional<Tag> findTag(std::string_view text, std::string_view name, std::size_t from,
                           const std::string& where) {
  for (std::size_t p = text.find('<', from); p != std::string_view::npos;
       p = text.find('<', p + 1)) {
    std::size_t q = p + 1;
    if (text.compare(q, name.size(), name) != 0) continue;
    q += name.size();
    if (q >= text.size() || !(text[q] == ' ' || text[q] == '>' || text[q] == '/' ||
                              text[q] == '\n' || text[q] == '\t' || text[q] == '\r'))
      continue;
    const std::size_t close = text.find('>', q);
    if (close == std::string_view::npos)
      fail(where, "unterminated <" + std::string(name) + "> tag");
    Tag t;
    t.name = std::string(name);
    t.end = close + 1;
    std::string_view body = text.substr(q, close - q);
    if (!body.empty() && body.back() == '/') {
      t.selfClosing = true;
      body.remove_suffix(1);
    }
    while (true) {
      body = trim(body);
      if (body.empty()) break;
      const std::size_t eq = body.find('=');
      if (eq == std::string_view::npos || eq + 1 >= body.size()) break;
      const std::string key(trim(body.substr(0, eq)));
      std::string_view rest = trim(body.substr(eq + 1));
      if (rest.empty() || (rest.front() != '"' && rest.front() != '\''))
        fail(where, "attribute " + key + " of <" + t.name + "> is not quoted");
      const char quote = rest.front();
      const std::size_t endq = rest.find(quote, 1);
      if (endq == std::string_view::npos)
        fail(where, "attribute " + key + " of <" + t.name + "> is not terminated");
      t.attr[key] = std::string(rest.substr(1, endq - 1));
      body = rest.substr(endq + 1);
    }
    return t;
  }
  return std::nullopt;
}

std::vector<double> numbers(std::string_view s, const std::string& where, const std::string& what) {
  std::vector<double> out;
  std::size_t p = 0;
  while (p < s.size()) {
    while (p < s.size() && std::strchr(" \t\r\n", s[p])) ++p;
    if (p >= s.size()) break;
    std::size_t q = p;
    while (q < s.size() && !std::strchr(" \t\r\n", s[q])) ++q;
    const auto v = toNumber(s.substr(p, q - p));
    if (!v)
      fail(where, what + ": not a number: \"" + echoed(s.substr(p, q - p)) + "\"",
           "numbers separated by white space");
    out.push_back(*v);
    p = q;
  }
  return out;
}

std::string attrOr(const Tag& t, const std::string& k, const std::string& def = {}) {
  const auto it = t.attr.find(k);
  return it == t.attr.end() ? def : it->second;
}

std::string attrOf(const Tag& t, const std::string& k, const std::string& where) {
  const auto it = t.attr.find(k);
  if (it == t.attr.end()) fail(where, "<" + t.name + "> has no " + k + " attribute");
  return it->second;
}

int base64Value(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}

std::string base64Decode(std::string_view s, const std::string& where) {
  std::string out;
  unsigned buf = 0;
  int bits = 0;
  for (char c : s) {
    if (c == ' ' || c == '\n' || c == '\r' || c == '\t') continue;
    if (c == '=') {
      bits = 0; // padding ends a block (VTK may concatenate blocks, each padded)
      buf = 0;
      continue;
    }
    const int v = base64Value(c);
    if (v < 0)
      fail(where,
           std::string("binary DataArray: not a base64 character: \"") + echoed({&c, 1}) + "\"",
           "A-Z a-z 0-9 + / =");
    buf = (buf << 6) | static_cast<unsigned>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<char>((buf >> bits) & 0xffu));
    }
  }
  return out;
}

template <class T>
T readLittle(const std::string& bytes, std::size_t at) {
  T v;
  std::memcpy(&v, bytes.data() + at, sizeof v); // the machines we build on are little endian
  return v;
}

} // namespace

FieldMap parseVti(std::string_view text, const std::string& file, const std::string& array) {
  const std::string where = file + ": .vti";
  text = withoutBom(text);
  const auto vtk = findTag(text, "VTKFile", 0, where);
  if (!vtk) fail(where, "no <VTKFile> element", "a VTK XML ImageData file");
  if (attrOr(*vtk, "type") != "ImageData")
    fail(where, "VTKFile type is \"" + attrOr(*vtk, "type") + "\"", "type=\"ImageData\"");
  if (vtk->attr.count("compressor"))
    fail(where, "compressed data (" + vtk->attr.at("compressor") + ")",
         "uncompressed ascii or inline base64 binary DataArrays");
  if (attrOr(*vtk, "byte_order", "LittleEndian") != "LittleEndian")
    fail(where, "byte_order " + attrOr(*vtk, "byte_order"), "LittleEndian");
  const std::string headerType = attrOr(*vtk, "header_type", "UInt32");
  if (headerType != "UInt32" && headerType != "UInt64")
    fail(where, "header_type " + headerType, "UInt32 or UInt64");
  const auto image = findTag(text, "ImageData", vtk->end, where);
  if (!image) fail(where, "no <ImageData> element");
  const auto extent = numbers(attrOf(*image, "WholeExtent", where), where, "WholeExtent");
  const auto origin = numbers(attrOf(*image, "Origin", where), where, "Origin");
  const auto spacing = numbers(attrOf(*image, "Spacing", where), where, "Spacing");
  if (extent.size() != 6)
    fail(where, "WholeExtent has " + std::to_string(extent.size()) + " numbers",
         "6 integers x0 x1 y0 y1 z0 z1");
  if (origin.size() != 3 || spacing.size() != 3)
    fail(where, "Origin or Spacing does not have 3 numbers", "3 numbers each");
  if (image->attr.count("Direction")) {
    const auto dir = numbers(image->attr.at("Direction"), where, "Direction");
    const std::vector<double> id{1, 0, 0, 0, 1, 0, 0, 0, 1};
    if (dir != id)
      fail(where, "a rotated grid (Direction is not the identity)",
           "Direction=\"1 0 0 0 1 0 0 0 1\"");
  }
  FieldMap m;
  double points = 1.0;
  for (int d = 0; d < 3; ++d) {
    const double lo = extent[2 * d], hi = extent[2 * d + 1];
    if (lo != std::floor(lo) || hi != std::floor(hi) || hi - lo < 1.0)
      fail(where,
           "WholeExtent \"" + attrOf(*image, "WholeExtent", where) +
               "\" is not 2 or more points (integers, x1 > x0) along each axis",
           "integers with x1 > x0, y1 > y0, z1 > z0 (trilinear interpolation needs 2 points per "
           "axis)");
    points *= hi - lo + 1.0;
  }
  // Each point takes at least 3 bytes of the file: a larger extent is a wrong header (and
  // would allocate without bound).
  if (points > static_cast<double>(text.size()))
    fail(where,
         "WholeExtent \"" + attrOf(*image, "WholeExtent", where) + "\" is larger than the file",
         "an extent whose points the file holds");
  for (int d = 0; d < 3; ++d)
    m.dims[d] = static_cast<std::size_t>(extent[2 * d + 1] - extent[2 * d]) + 1;
  m.spacing = {spacing[0], spacing[1], spacing[2]};
  m.origin = {origin[0] + extent[0] * spacing[0], origin[1] + extent[2] * spacing[1],
              origin[2] + extent[4] * spacing[2]};
  const auto pointData = findTag(text, "PointData", image->end, where);
  if (!pointData) fail(where, "no <PointData> element", "a PointData DataArray with 3 components");
  const std::size_t pdEnd = text.find("</PointData>", pointData->end);
  // The arrays of PointData with 3 components; the one named `array`, or the only one.
  std::optional<Tag> chosen;
  std::vector<std::string> names;
  for (auto t = findTag(text, "DataArray", pointData->end, where); t && t->end <= pdEnd;
       t = findTag(text, "DataArray", t->end, where)) {
    const std::string name = attrOr(*t, "Name");
    const std::string nc = attrOr(*t, "NumberOfComponents", "1");
    if (nc != "3") continue;
    names.push_back(name);
    if (array.empty() ? !chosen : name == array) chosen = t;
  }
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "\"" : ", \"") + n + "\"";
  if (names.empty()) fail(where, "no PointData DataArray with NumberOfComponents=\"3\"");
  if (!array.empty() && !chosen)
    fail(where, "no 3-component PointData array named \"" + array + "\"", list);
  if (array.empty() && names.size() > 1)
    fail(where, "several 3-component PointData arrays; name one with E_map_array / B_map_array",
         list);
  const Tag& da = *chosen;
  const std::string type = attrOr(da, "type");
  if (type != "Float32" && type != "Float64")
    fail(where, "DataArray type \"" + type + "\"", "Float32 or Float64");
  const std::string format = attrOr(da, "format");
  const std::size_t n = m.dims[0] * m.dims[1] * m.dims[2];
  std::vector<double> flat;
  const std::size_t dataEnd = da.selfClosing ? da.end : text.find("</DataArray>", da.end);
  if (dataEnd == std::string_view::npos) fail(where, "unterminated <DataArray>");
  const std::string_view body =
      da.selfClosing ? std::string_view{} : text.substr(da.end, dataEnd - da.end);
  if (format == "ascii") {
    flat = numbers(body, where, "DataArray");
  } else if (format == "binary") {
    const std::string bytes = base64Decode(body, where);
    const std::size_t head = headerType == "UInt64" ? 8 : 4;
    const std::size_t width = type == "Float64" ? 8 : 4;
    if (bytes.size() < head) fail(where, "binary DataArray shorter than its header");
    const std::uint64_t count =
        head == 8 ? readLittle<std::uint64_t>(bytes, 0) : readLittle<std::uint32_t>(bytes, 0);
    if (count != 3 * n * width || bytes.size() < head + count)
      fail(where,
           "binary DataArray holds " + std::to_string(count) + " bytes (" +
               std::to_string(bytes.size() - head) + " decoded)",
           std::to_string(3 * n * width) + " bytes: 3 x " + std::to_string(n) + " points x " +
               std::to_string(width));
    flat.resize(3 * n);
    for (std::size_t k = 0; k < 3 * n; ++k)
      flat[k] = width == 8 ? readLittle<double>(bytes, head + 8 * k)
                           : static_cast<double>(readLittle<float>(bytes, head + 4 * k));
  } else {
    fail(where, "DataArray format \"" + format + "\"",
         "\"ascii\" or \"binary\" (inline base64; appended data is not read)");
  }
  if (flat.size() != 3 * n)
    fail(where,
         "DataArray \"" + attrOr(da, "Name") + "\" has " + std::to_string(flat.size()) + " numbers",
         std::to_string(3 * n) + " (3 per point of the " + std::to_string(m.dims[0]) + " x " +
             std::to_string(m.dims[1]) + " x " + std::to_string(m.dims[2]) + " grid)");
  m.values.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    m.values[k] = {flat[3 * k], flat[3 * k + 1], flat[3 * k + 2]};
    if (!isFinite(m.values[k]))
      fail(where, "point " + std::to_string(k) + " has a non-finite value", "finite numbers");
  }
  return m;
}

FieldMap parseFieldCsv(std::string_view text, const std::string& file) {
  text = withoutBom(text);
  struct Row {
    double x[3];
    Vec3 v;
    int line;
  };
  std::vector<Row> rows;
  int line = 0;
  bool header = false;
  const std::string headerAccepted =
      "the header x,y,z,Ex,Ey,Ez (six columns, the first three x, y, z)";
  std::size_t p = 0;
  while (p <= text.size()) {
    std::size_t q = text.find('\n', p);
    if (q == std::string_view::npos) q = text.size();
    const std::string_view ln = trim(text.substr(p, q - p));
    ++line;
    p = q + 1;
    const std::string where = file + ":" + std::to_string(line) + ": CSV";
    if (ln.empty() || ln.front() == '#') {
      if (q == text.size()) break;
      continue;
    }
    std::vector<std::string_view> cells;
    for (std::size_t a = 0;;) {
      const std::size_t b = ln.find(',', a);
      cells.push_back(trim(ln.substr(a, b == std::string_view::npos ? b : b - a)));
      if (b == std::string_view::npos) break;
      a = b + 1;
    }
    if (!header) {
      if (cells.size() != 6 || cells[0] != "x" || cells[1] != "y" || cells[2] != "z")
        fail(where, "wrong header \"" + echoed(ln) + "\"", headerAccepted);
      header = true;
    } else {
      if (cells.size() != 6)
        fail(where, std::to_string(cells.size()) + " columns", "6: x, y, z, Ex, Ey, Ez");
      double c[6];
      for (int k = 0; k < 6; ++k) {
        const auto v = toNumber(cells[k]);
        if (!v || !std::isfinite(*v))
          fail(where,
               "column " + std::to_string(k + 1) + ": not a finite number: \"" + echoed(cells[k]) +
                   "\"",
               "finite numbers");
        c[k] = *v;
      }
      rows.push_back({{c[0], c[1], c[2]}, {c[3], c[4], c[5]}, line});
    }
    if (q == text.size()) break;
  }
  const std::string where = file + ": CSV";
  if (!header) fail(where, "empty file", headerAccepted);
  // Each axis: the sorted distinct coordinates, equally spaced (to rounding: a grid written
  // in decimal text is regular only to its printed digits).
  FieldMap m;
  std::vector<double> axis[3];
  constexpr const char* names[3] = {"x", "y", "z"};
  for (int d = 0; d < 3; ++d) {
    for (const Row& r : rows) axis[d].push_back(r.x[d]);
    std::sort(axis[d].begin(), axis[d].end());
    axis[d].erase(std::unique(axis[d].begin(), axis[d].end()), axis[d].end());
    if (axis[d].size() < 2)
      fail(where, std::to_string(axis[d].size()) + " distinct " + names[d] + " value(s)",
           "at least 2 per axis (trilinear interpolation needs a cell)");
    const double h = (axis[d].back() - axis[d].front()) / static_cast<double>(axis[d].size() - 1);
    for (std::size_t k = 0; k < axis[d].size(); ++k) {
      const double want = axis[d].front() + h * static_cast<double>(k);
      if (std::abs(axis[d][k] - want) > 1e-6 * h)
        fail(where,
             std::string("not a regular grid: the ") + names[d] +
                 " values are not equally spaced (" + shortest(axis[d][k]) + " where " +
                 shortest(want) + " was expected)",
             "points on a regular grid");
    }
    m.dims[d] = axis[d].size();
    (d == 0 ? m.origin.x : d == 1 ? m.origin.y : m.origin.z) = axis[d].front();
    (d == 0 ? m.spacing.x : d == 1 ? m.spacing.y : m.spacing.z) = h;
  }
  // Far fewer rows than grid points (scattered points): say so without allocating the grid.
  const double points = static_cast<double>(m.dims[0]) * static_cast<double>(m.dims[1]) *
                        static_cast<double>(m.dims[2]);
  if (points > 16.0 * static_cast<double>(rows.size()))
    fail(where,
         "not a regular grid: " + std::to_string(rows.size()) +
             " rows, but their coordinates span a " + std::to_string(m.dims[0]) + " x " +
             std::to_string(m.dims[1]) + " x " + std::to_string(m.dims[2]) + " grid",
         "a complete regular grid: every combination of the x, y, z values once");
  const std::size_t n = m.dims[0] * m.dims[1] * m.dims[2];
  m.values.assign(n, Vec3{});
  std::vector<int> lineOf(n, 0);
  for (const Row& r : rows) {
    std::size_t idx[3];
    for (int d = 0; d < 3; ++d)
      idx[d] = static_cast<std::size_t>(std::lower_bound(axis[d].begin(), axis[d].end(), r.x[d]) -
                                        axis[d].begin());
    const std::size_t k = idx[0] + m.dims[0] * (idx[1] + m.dims[1] * idx[2]);
    if (lineOf[k] != 0)
      fail(file + ":" + std::to_string(r.line) + ": CSV",
           "the point of line " + std::to_string(lineOf[k]) + " again", "each grid point once");
    lineOf[k] = r.line;
    m.values[k] = r.v;
  }
  for (std::size_t k = 0; k < n; ++k)
    if (lineOf[k] == 0) {
      const std::size_t i = k % m.dims[0], j = (k / m.dims[0]) % m.dims[1],
                        l = k / (m.dims[0] * m.dims[1]);
      fail(where,
           "the grid point (" + shortest(axis[0][i]) + ", " + shortest(axis[1][j]) + ", " +
               shortest(axis[2][l]) + ") is missing (" + std::to_string(rows.size()) +
               " rows for a " + std::to_string(m.dims[0]) + " x " + std::to_string(m.dims[1]) +
               " x " + std::to_string(m.dims[2]) + " grid)",
           "a complete regular grid: every combination of the x, y, z values once");
    }
  return m;
}

FieldMap parseFieldMap(std::string_view text, const std::string& file, const std::string& array) {
  std::string ext = file.size() >= 4 ? file.substr(file.size() - 4) : file;
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".vti") return parseVti(text, file, array);
  if (ext == ".csv") {
    if (!array.empty())
      fail(file, "an array name was given, but a CSV file has one field",
           "no array name with a .csv file");
    return parseFieldCsv(text, file);
  }
  fail(file, "unknown field map format (by the file name)",
       "a .vti (VTK ImageData XML) or .csv file");
}

} // namespace electrodem::io
