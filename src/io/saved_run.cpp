// A run's saved outputs read back, as `electrodem run` writes them (saved_run.hpp).
#include "electrodem/io/saved_run.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/io/input_file.hpp"
#include "electrodem/io/output.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstring>

namespace electrodem::io {

namespace fs = std::filesystem;

namespace {

constexpr std::string_view kBlanks = " \t\r\n";
constexpr std::string_view kFinalHeader = "id,species,radius,x,y,z,vx,vy,vz,wx,wy,wz";
constexpr std::string_view kImageColumns = ",ix,iy,iz";
constexpr std::string_view kChargeColumn = ",charge";
// The size bounds of a frame of n points (vtpDeclaredPoints): at least 17 numbers of one
// character and a separator each per point; at most 21 numbers (id and image included) of
// at most 24 characters ("-2.2250738585072014e-308") and a separator, beyond the tags.
constexpr std::uint64_t kVtpMinBytesPerPoint = 32;
constexpr std::uint64_t kVtpMaxBytesPerPoint = 640;
constexpr std::uint64_t kVtpTagBytes = 8192;
// A final.csv row: at most 16 cells of at most 24 characters and a comma.
constexpr std::uint64_t kFinalRowBytes = 16 * 25 + 1;
constexpr std::uint64_t kMaxRunJsonBytes = 1ull << 26;

[[noreturn]] void fail(std::string_view file, const std::string& problem) {
  throw InvalidArgument(std::string(file) + ": " + problem);
}

std::string_view trimmedRight(std::string_view s) {
  const auto e = s.find_last_not_of(kBlanks);
  return e == std::string_view::npos ? std::string_view{} : s.substr(0, e + 1);
}

template <class T>
std::optional<T> exactNumber(std::string_view c) {
  T v{};
  const auto [end, ec] = std::from_chars(c.data(), c.data() + c.size(), v);
  if (c.empty() || ec != std::errc{} || end != c.data() + c.size()) return std::nullopt;
  if constexpr (std::is_floating_point_v<T>)
    if (!std::isfinite(v)) return std::nullopt;
  return v;
}

/// The value of name="..." in an XML tag (the text from '<' to before '>'), if it has one.
std::optional<std::string_view> attribute(std::string_view tag, std::string_view name) {
  for (std::size_t at = tag.find(name); at != std::string_view::npos; at = tag.find(name, at + 1)) {
    const std::size_t v = at + name.size();
    if (at == 0 || tag[at - 1] != ' ' || tag.substr(v, 2) != "=\"") continue;
    const std::size_t close = tag.find('"', v + 2);
    if (close == std::string_view::npos) return std::nullopt;
    return tag.substr(v + 2, close - v - 2);
  }
  return std::nullopt;
}

/// A count attribute: digits only, within uint64.
std::uint64_t countAttribute(std::string_view tag, std::string_view name, std::string_view file,
                             std::string_view where) {
  const auto v = attribute(tag, name);
  if (!v)
    fail(file, std::string(where) + " has no " + std::string(name) +
                   "; accepted: a frame as `electrodem run` writes it");
  const bool digits = !v->empty() && v->find_first_not_of("0123456789") == std::string_view::npos;
  const auto n = digits ? exactNumber<std::uint64_t>(*v) : std::nullopt;
  if (!n)
    fail(file, std::string(where) + " " + std::string(name) + " \"" + echoed(*v) +
                   "\" is not a count; accepted: an integer from 0 to 18446744073709551615");
  return *n;
}

/// The number of the line that starts at offset `at` of text (1 for the first).
std::size_t lineAt(std::string_view text, std::size_t at) {
  return 1 + static_cast<std::size_t>(std::count(text.begin(), text.begin() + at, '\n'));
}

/// The text after `"key": ` up to the next ',', newline or '}' (the JSON runJson writes).
std::optional<std::string_view> jsonValue(std::string_view text, std::string_view key) {
  std::string k = "\""; // appended piece by piece: GCC 12's -Wrestrict misfires on "x" + string
  k += key;
  k += "\": ";
  const auto at = text.find(k);
  if (at == std::string_view::npos) return std::nullopt;
  const std::string_view rest = text.substr(at + k.size());
  return rest.substr(0, rest.find_first_of(",\n}"));
}

} // namespace

// ---------------------------------------------------------------- run.json

RunRecord parseRunRecord(std::string_view text, std::string_view fileName) {
  const std::string accepted = "; accepted: run.json as `electrodem run` writes it at its end";
  const auto b = text.find_first_not_of(kBlanks);
  const std::string_view body = trimmedRight(text);
  if (b == std::string_view::npos || text[b] != '{' || body.back() != '}')
    fail(fileName, "not a whole JSON object (it does not run from '{' to '}': cut?)" + accepted);
  RunRecord r;
  const auto t = jsonValue(body, "simulated_time_s");
  const auto time = t ? exactNumber<double>(*t) : std::nullopt;
  if (!time || *time < 0.0)
    fail(fileName, "simulated_time_s " + (t ? "\"" + echoed(*t) + "\"" : std::string("missing")) +
                       "; accepted: a finite time >= 0 [s]" + accepted.substr(1));
  r.simulatedTime = *time;
  const auto deposit = body.find("\"deposit\": {");
  if (deposit == std::string_view::npos) return r;
  // The first counts after "deposit" are its own; the per-species ones follow them.
  const std::string_view d = body.substr(deposit);
  std::uint64_t n = 0;
  // Every particle present is attached or in flight; a run.json from before "attached" was
  // there has its "deposited" in that place (the same set then).
  const char* held = jsonValue(d, "attached") ? "attached" : "deposited";
  for (const char* key : {held, "in_flight"}) {
    const auto v = jsonValue(d, key);
    const auto c = v ? exactNumber<std::uint64_t>(*v) : std::nullopt;
    if (!c)
      fail(fileName, std::string("deposit.") + key + " " +
                         (v ? "\"" + echoed(*v) + "\"" : std::string("missing")) +
                         "; accepted: a particle count" + accepted.substr(1));
    n += *c;
  }
  r.particles = n;
  return r;
}

RunRecord readRunRecord(const fs::path& path) {
  return parseRunRecord(readInputFile(path, "run.json", kMaxRunJsonBytes), path.string());
}

// ---------------------------------------------------------------- final.csv

std::uint64_t maxFinalCsvBytes(std::uint64_t n) {
  return kFinalHeader.size() + kImageColumns.size() + kChargeColumn.size() + 1 + n * kFinalRowBytes;
}

ParticleStore parseFinalCsv(std::string_view text, std::string_view fileName,
                            const SpeciesTable& species, double temperature,
                            std::optional<std::uint64_t> expectedRows) {
  const std::string file(fileName);
  const std::string accepted = "; accepted: final.csv as `electrodem run` writes it";
  text = withoutBom(text);
  if (text.empty()) fail(file, "empty (not even the header)" + accepted);
  if (text.back() != '\n')
    fail(file + ":" + std::to_string(lineAt(text, text.size())),
         "the file ends inside a row (no newline after its last line: it was cut)" + accepted);
  ParticleStore out;
  std::size_t lineNo = 0, columns = 0, images = 0;
  bool charges = false;
  std::uint64_t rows = 0, lastId = 0;
  std::array<std::string_view, 16> cells{};
  while (!text.empty()) {
    const auto nl = text.find('\n');
    std::string_view line = text.substr(0, nl);
    text.remove_prefix(nl + 1);
    ++lineNo;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1); // CRLF
    const std::string at = file + ":" + std::to_string(lineNo);
    if (lineNo == 1) {
      std::string_view rest = line.substr(0, kFinalHeader.size()) == kFinalHeader
                                  ? line.substr(kFinalHeader.size())
                                  : std::string_view("?");
      if (rest.substr(0, kImageColumns.size()) == kImageColumns) {
        images = 3;
        rest.remove_prefix(kImageColumns.size());
      }
      charges = rest == kChargeColumn;
      if (!rest.empty() && !charges)
        fail(at, "header \"" + echoed(line) + "\"; accepted: " + std::string(kFinalHeader) +
                     ", optionally followed by " + std::string(kImageColumns) + " and by " +
                     std::string(kChargeColumn) + " (final.csv's)");
      columns = 12 + images + (charges ? 1 : 0);
      continue;
    }
    if (expectedRows && rows == *expectedRows)
      fail(at, "more particle rows than the " + std::to_string(*expectedRows) +
                   " the run's record (run.json) counts" + accepted);
    std::size_t k = 0;
    for (;;) {
      const auto comma = line.find(',');
      if (k < cells.size()) cells[k] = line.substr(0, comma);
      ++k;
      if (comma == std::string_view::npos) break;
      line.remove_prefix(comma + 1);
    }
    if (k != columns)
      fail(at, std::to_string(k) + " cells; accepted: " + std::to_string(columns) +
                   " (one per header column)");
    const auto id = exactNumber<std::uint64_t>(cells[0]);
    if (!id || (rows > 0 && *id <= lastId))
      fail(at, "id \"" + echoed(cells[0]) + "\"; accepted: an integer above the previous row's " +
                   "id (final.csv lists the particles by increasing id)");
    lastId = *id;
    const auto sp = exactNumber<std::uint32_t>(cells[1]);
    if (!sp || *sp >= species.size())
      fail(at, "species \"" + echoed(cells[1]) + "\"; accepted: an index below " +
                   std::to_string(species.size()) + " (the scenario's species)");
    static constexpr std::array<const char*, 10> kNames{"radius", "x",  "y",  "z",  "vx",
                                                        "vy",     "vz", "wx", "wy", "wz"};
    std::array<double, 10> v{};
    for (std::size_t c = 0; c < v.size(); ++c) {
      const auto x = exactNumber<double>(cells[2 + c]);
      if (!x)
        fail(at, std::string("column ") + kNames[c] + ": not a finite number; got \"" +
                     echoed(cells[2 + c]) + "\"");
      v[c] = *x;
    }
    for (std::size_t c = 12; c < 12 + images; ++c)
      if (!exactNumber<std::int32_t>(cells[c]))
        fail(at, "column " +
                     std::string(c == 12   ? "ix"
                                 : c == 13 ? "iy"
                                           : "iz") +
                     ": not an image count; got \"" + echoed(cells[c]) + "\"");
    double charge = 0.0;
    if (charges) {
      const auto q = exactNumber<double>(cells[columns - 1]);
      if (!q)
        fail(at, "column charge: not a finite number; got \"" + echoed(cells[columns - 1]) + "\"");
      charge = *q;
    }
    try {
      out.add({.position = {v[1], v[2], v[3]},
               .velocity = {v[4], v[5], v[6]},
               .angularVelocity = {v[7], v[8], v[9]},
               .radius = v[0],
               .species = *sp,
               .charge = charge,
               .temperature = temperature},
              species);
    } catch (const InvalidArgument& e) {
      fail(at, e.what());
    }
    ++rows;
  }
  if (expectedRows && rows != *expectedRows)
    fail(file, std::to_string(rows) + " particle rows, but the run's record (run.json) counts " +
                   std::to_string(*expectedRows) + " particles" + accepted +
                   " (complete, beside the run.json of the same run)");
  return out;
}

ParticleStore readFinalCsv(const fs::path& path, const SpeciesTable& species, double temperature,
                           std::optional<std::uint64_t> expectedRows) {
  const std::string file = path.string();
  if (expectedRows) {
    // Before reading: a file larger than final.csv of the run's count is not it.
    std::error_code ec;
    const std::uint64_t bytes = fs::file_size(path, ec);
    const std::uint64_t most = maxFinalCsvBytes(*expectedRows);
    if (!ec && bytes > most)
      fail(file, std::to_string(bytes) + " bytes, more than the " + std::to_string(most) +
                     " that final.csv of the " + std::to_string(*expectedRows) +
                     " particles the run's record (run.json) counts can take; accepted: "
                     "final.csv as `electrodem run` writes it");
  }
  const std::string text = readInputFile(
      path, "final.csv", expectedRows ? maxFinalCsvBytes(*expectedRows) : kMaxCsvBytes);
  return parseFinalCsv(text, file, species, temperature, expectedRows);
}

// ---------------------------------------------------------------- VTP frames

namespace {

constexpr std::string_view kFrameAccepted =
    "; accepted: a frame as `electrodem run` writes it (frames/*.vtp)";

/// A frame's appended data: the bytes after its '_' up to </AppendedData>.
struct Appended {
  std::string_view data;
  bool present = false, base64 = false;
};

/// The <AppendedData> element at `at` (npos: the frame has none): encoding raw or base64,
/// its data after the '_' mark, closed by </AppendedData>.
Appended appendedData(std::string_view text, std::size_t at, const std::string& file) {
  Appended a;
  if (at == std::string_view::npos) return a;
  const std::string where = file + ":" + std::to_string(lineAt(text, at));
  const auto tagEnd = text.find('>', at);
  if (tagEnd == std::string_view::npos) fail(where, "cut inside the AppendedData tag");
  const auto enc = attribute(text.substr(at, tagEnd - at), "encoding");
  if (enc != std::string_view("raw") && enc != std::string_view("base64"))
    fail(where, "AppendedData encoding \"" + echoed(enc.value_or("")) +
                    "\"; accepted: raw or base64 (as `electrodem run` writes it)");
  const auto mark = text.find_first_not_of(kBlanks, tagEnd + 1);
  const auto close = text.rfind("</AppendedData>");
  if (mark == std::string_view::npos || text[mark] != '_' || close == std::string_view::npos ||
      close < mark)
    fail(where, "AppendedData is not '_', its data and </AppendedData> (cut?)" +
                    std::string(kFrameAccepted));
  a.data = text.substr(mark + 1, close - mark - 1);
  a.present = true;
  a.base64 = *enc == "base64";
  return a;
}

/// Standard base64 with padding into out; false when in is not that.
bool decodeBase64(std::string_view in, std::string& out) {
  const auto digit = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    return c == '+' ? 62 : c == '/' ? 63 : -1;
  };
  if (in.size() % 4) return false;
  out.clear();
  out.reserve(in.size() / 4 * 3);
  for (std::size_t i = 0; i < in.size(); i += 4) {
    std::uint32_t v = 0;
    int pad = 0;
    for (std::size_t k = 0; k < 4; ++k) {
      const char c = in[i + k];
      const int d = c == '=' ? 0 : digit(c);
      if (c == '=' ? i + 4 != in.size() || k < 2 : d < 0 || pad) return false;
      pad += c == '=';
      v = v << 6 | static_cast<std::uint32_t>(d);
    }
    out += static_cast<char>(v >> 16);
    if (pad < 2) out += static_cast<char>((v >> 8) & 255);
    if (pad < 1) out += static_cast<char>(v & 255);
  }
  return true;
}

/// The `bytes` bytes of values in the appended block at `offset`, whose UInt64 header must
/// declare exactly that many; checked against the appended data's size before anything is
/// decoded (base64 into buf).
std::string_view appendedBlock(const Appended& a, std::uint64_t offset, std::uint64_t bytes,
                               std::string& buf, const std::string& where,
                               const std::string& array) {
  const std::string size = std::to_string(a.data.size());
  const std::uint64_t headChars = a.base64 ? 12 : 8;
  if (offset > a.data.size() || a.data.size() - offset < headChars)
    fail(where, array + ": offset " + std::to_string(offset) + " leaves no block header in the " +
                    size + " bytes of appended data (cut, or a wrong offset)" +
                    std::string(kFrameAccepted));
  std::uint64_t declared = 0;
  if (a.base64) {
    if (!decodeBase64(a.data.substr(offset, headChars), buf))
      fail(where, array + ": the block at offset " + std::to_string(offset) + " is not base64");
    std::memcpy(&declared, buf.data(), sizeof declared);
  } else {
    std::memcpy(&declared, a.data.data() + offset, sizeof declared);
  }
  if (declared != bytes)
    fail(where, array + ": its block declares " + std::to_string(declared) +
                    " bytes; accepted: " + std::to_string(bytes) +
                    " (Piece NumberOfPoints x NumberOfComponents x the type's size)");
  const std::uint64_t length = a.base64 ? (8 + bytes + 2) / 3 * 4 : 8 + bytes;
  if (a.data.size() - offset < length)
    fail(where, array + ": its block of " + std::to_string(bytes) + " bytes at offset " +
                    std::to_string(offset) + " runs past the " + size +
                    " bytes of appended data (cut?)" + std::string(kFrameAccepted));
  if (!a.base64) return a.data.substr(offset + 8, bytes);
  if (!decodeBase64(a.data.substr(offset, length), buf))
    fail(where, array + ": the block at offset " + std::to_string(offset) + " is not base64");
  return std::string_view(buf).substr(8, bytes);
}

struct VtkType {
  std::string_view name;
  std::size_t size;
  char kind; ///< 'f' floating point, 'i' signed, 'u' unsigned
};
constexpr std::array<VtkType, 10> kVtkTypes{{{"Float64", 8, 'f'},
                                             {"Float32", 4, 'f'},
                                             {"Int8", 1, 'i'},
                                             {"UInt8", 1, 'u'},
                                             {"Int16", 2, 'i'},
                                             {"UInt16", 2, 'u'},
                                             {"Int32", 4, 'i'},
                                             {"UInt32", 4, 'u'},
                                             {"Int64", 8, 'i'},
                                             {"UInt64", 8, 'u'}}};

template <class T>
double loaded(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return static_cast<double>(v);
}

/// The value at p of a type of kVtkTypes.
double binaryValue(const char* p, const VtkType& t) {
  switch (t.size * 4 + (t.kind == 'f' ? 0 : t.kind == 'i' ? 1 : 2)) {
  case 32:
    return loaded<double>(p);
  case 16:
    return loaded<float>(p);
  case 5:
    return loaded<std::int8_t>(p);
  case 6:
    return loaded<std::uint8_t>(p);
  case 9:
    return loaded<std::int16_t>(p);
  case 10:
    return loaded<std::uint16_t>(p);
  case 17:
    return loaded<std::int32_t>(p);
  case 18:
    return loaded<std::uint32_t>(p);
  case 33:
    return loaded<std::int64_t>(p);
  default:
    return loaded<std::uint64_t>(p);
  }
}

/// One array a frame must have, and the values read into it.
struct Needed {
  std::string_view name;
  std::uint64_t components;
  std::vector<double> values;
  bool seen = false;
};

/// The ASCII values of an array's text: `expected` finite numbers, kept when keep.
void asciiValues(std::string_view data, std::uint64_t expected, std::vector<double>* keep,
                 const std::string& where, const std::string& array, const std::string& note) {
  std::uint64_t count = 0;
  for (std::size_t p = 0; p < data.size();) {
    p = data.find_first_not_of(kBlanks, p);
    if (p == std::string_view::npos) break;
    const std::size_t q = std::min(data.find_first_of(kBlanks, p), data.size());
    const auto x = exactNumber<double>(data.substr(p, q - p));
    if (!x)
      fail(where, array + ": value " + std::to_string(count) + " is not a finite number; got \"" +
                      echoed(data.substr(p, q - p)) + "\"" + std::string(kFrameAccepted));
    if (++count > expected) break;
    if (keep) keep->push_back(*x);
    p = q;
  }
  if (count != expected)
    fail(where, array + ": " + (count > expected ? "more than " : "") +
                    std::to_string(count > expected ? expected : count) +
                    " values; accepted: " + std::to_string(expected) + note);
}

/// An appended array's values: `expected` of its type, floating point ones finite.
void binaryValues(const Appended& app, std::string_view tag, std::uint64_t expected,
                  std::vector<double>* keep, const std::string& file, const std::string& where,
                  const std::string& array) {
  if (!app.present)
    fail(where, array + ": format \"appended\" but the frame has no AppendedData" +
                    std::string(kFrameAccepted));
  const auto type = attribute(tag, "type");
  const auto t = std::find_if(kVtkTypes.begin(), kVtkTypes.end(),
                              [&](const VtkType& k) { return type == k.name; });
  if (t == kVtkTypes.end())
    fail(where, array + ": type \"" + echoed(type.value_or("")) +
                    "\"; accepted: Float64, Float32, Int8 to Int64 or UInt8 to UInt64");
  const std::uint64_t offset = countAttribute(tag, "offset", file, array);
  std::string buf;
  const std::string_view bytes = appendedBlock(app, offset, expected * t->size, buf, where, array);
  if (keep) keep->reserve(expected);
  for (std::uint64_t i = 0; i < expected; ++i) {
    const double x = binaryValue(bytes.data() + i * t->size, *t);
    if (!std::isfinite(x))
      fail(where, array + ": value " + std::to_string(i) + " is not a finite number" +
                      std::string(kFrameAccepted));
    if (keep) keep->push_back(x);
  }
}

/// species_names (a String array of field data, ASCII: each name's bytes, each name ended by
/// a 0): the scenario's species names, in order.
void checkSpeciesNames(std::string_view tag, std::string_view data, const SpeciesTable& species,
                       const std::string& file, const std::string& where) {
  const std::string array = "Array \"species_names\"";
  if (attribute(tag, "type") != std::string_view("String") ||
      attribute(tag, "format") != std::string_view("ascii"))
    fail(where, array + ": type \"" + echoed(attribute(tag, "type").value_or("")) +
                    "\", format \"" + echoed(attribute(tag, "format").value_or("")) +
                    "\"; accepted: type String, format ascii (as `electrodem run` writes it)");
  const std::uint64_t tuples = countAttribute(tag, "NumberOfTuples", file, array);
  std::vector<std::string> names(1);
  for (std::size_t p = 0; p < data.size();) {
    p = data.find_first_not_of(kBlanks, p);
    if (p == std::string_view::npos) break;
    const std::size_t q = std::min(data.find_first_of(kBlanks, p), data.size());
    const auto c = exactNumber<std::uint8_t>(data.substr(p, q - p));
    if (!c)
      fail(where,
           array + ": \"" + echoed(data.substr(p, q - p)) +
               "\" is not a byte; accepted: the names' bytes 0 to 255, each name ended by 0");
    if (*c == 0) {
      if (names.size() > tuples) break;
      names.emplace_back();
    } else {
      names.back() += static_cast<char>(*c);
    }
    p = q;
  }
  names.pop_back(); // after the last 0
  std::vector<std::string> scenario;
  for (std::size_t k = 0; k < species.size(); ++k) scenario.push_back(species[k].name);
  if (names.size() == tuples && names == scenario) return;
  const auto list = [](const std::vector<std::string>& v) {
    std::string out;
    for (const std::string& x : v) {
      out += out.empty() ? "\"" : ", \"";
      out += echoed(x);
      out += '"';
    }
    return out;
  };
  fail(where, array + ": NumberOfTuples " + std::to_string(tuples) + ", names (" + list(names) +
                  "); accepted: the scenario's species in order (" + list(scenario) +
                  "): the frame of a run of another scenario?");
}

/// The particles of a frame's arrays (needed: TimeValue, radius, species, velocity,
/// angular_velocity, Points), each species an index of the scenario's.
SavedState savedState(const std::array<Needed, 6>& needed, std::uint64_t n, const std::string& file,
                      const SpeciesTable& species) {
  SavedState f;
  if (needed[0].seen) f.time = needed[0].values[0];
  const auto& radius = needed[1].values;
  const auto& sp = needed[2].values;
  const auto& v = needed[3].values;
  const auto& w = needed[4].values;
  const auto& x = needed[5].values;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(sp[i] >= 0.0 && sp[i] < static_cast<double>(species.size()) &&
          sp[i] == std::floor(sp[i])))
      fail(file, "point " + std::to_string(i) + ": species " + formatNumber(sp[i]) +
                     "; accepted: an index below " + std::to_string(species.size()) +
                     " (the scenario's species)");
    try {
      f.particles.add({.position = {x[3 * i], x[3 * i + 1], x[3 * i + 2]},
                       .velocity = {v[3 * i], v[3 * i + 1], v[3 * i + 2]},
                       .angularVelocity = {w[3 * i], w[3 * i + 1], w[3 * i + 2]},
                       .radius = radius[i],
                       .species = static_cast<std::uint32_t>(sp[i])},
                      species);
    } catch (const InvalidArgument& e) {
      fail(file, "point " + std::to_string(i) + ": " + e.what());
    }
  }
  return f;
}

} // namespace

std::uint64_t vtpDeclaredPoints(std::string_view head, std::uint64_t fileBytes,
                                std::string_view fileName) {
  const std::string accepted(kFrameAccepted);
  head = head.substr(0, kVtpHeadBytes);
  const auto piece = head.find("<Piece ");
  const auto end = piece == std::string_view::npos ? piece : head.find('>', piece);
  if (head.find("<VTKFile type=\"PolyData\"") == std::string_view::npos ||
      end == std::string_view::npos)
    fail(fileName, "no <VTKFile type=\"PolyData\"> and <Piece ...> tags in its first " +
                       std::to_string(kVtpHeadBytes) + " bytes" + accepted);
  const std::string_view tag = head.substr(piece, end - piece);
  const std::uint64_t n = countAttribute(tag, "NumberOfPoints", fileName, "Piece");
  const std::uint64_t verts = countAttribute(tag, "NumberOfVerts", fileName, "Piece");
  if (verts != n)
    fail(fileName, "Piece NumberOfPoints " + std::to_string(n) + " but NumberOfVerts " +
                       std::to_string(verts) + "; accepted: one vertex per point");
  if (n > fileBytes / kVtpMinBytesPerPoint)
    fail(fileName,
         "Piece NumberOfPoints " + std::to_string(n) + " needs at least " +
             (n > UINT64_MAX / kVtpMinBytesPerPoint ? std::string("2^64")
                                                    : std::to_string(n * kVtpMinBytesPerPoint)) +
             " bytes, and the file has " + std::to_string(fileBytes) + " (cut, or a wrong count)" +
             accepted);
  // The tags: those of the arrays, and everything before the Piece (the field data holds the
  // species' names). In this order no product overflows: n is at most fileBytes / 32 here.
  const std::uint64_t tags = kVtpTagBytes + piece;
  if (fileBytes > tags && (fileBytes - tags - 1) / kVtpMaxBytesPerPoint >= n)
    fail(fileName,
         std::to_string(fileBytes) + " bytes, more than the " +
             std::to_string(tags + n * kVtpMaxBytesPerPoint) + " a frame of " + std::to_string(n) +
             " points (Piece NumberOfPoints) can take (padded, or a wrong count)" + accepted);
  return n;
}

SavedState parseVtpFrame(std::string_view text, std::string_view fileName,
                         const SpeciesTable& species) {
  const std::string file(fileName);
  const std::string accepted(kFrameAccepted);
  const std::uint64_t n = vtpDeclaredPoints(text, text.size(), fileName);
  if (!trimmedRight(text).ends_with("</VTKFile>"))
    fail(file, "does not end with </VTKFile> (cut, or something after it)" + accepted);
  // The tags are all before the appended data (which may hold any byte).
  const std::size_t appendedAt = text.find("<AppendedData");
  const Appended app = appendedData(text, appendedAt, file);
  const std::string_view xml = text.substr(0, appendedAt);
  if (xml.find("<Piece ", xml.find("<Piece ") + 1) != std::string_view::npos)
    fail(file, "more than one Piece" + accepted);

  // The arrays analysis reads, and their components.
  std::array<Needed, 6> needed{{{"TimeValue", 1, {}},
                                {"radius", 1, {}},
                                {"species", 1, {}},
                                {"velocity", 3, {}},
                                {"angular_velocity", 3, {}},
                                {"Points", 3, {}}}};
  std::vector<std::string> names;
  const auto nextArray = [&](std::size_t from) {
    return std::min(xml.find("<DataArray", from), xml.find("<Array ", from));
  };
  for (std::size_t pos = nextArray(0); pos != std::string_view::npos; pos = nextArray(pos)) {
    const std::string where = file + ":" + std::to_string(lineAt(text, pos));
    const auto tagEnd = xml.find('>', pos);
    if (tagEnd == std::string_view::npos) fail(where, "cut inside a DataArray tag" + accepted);
    const std::string_view tag = xml.substr(pos, tagEnd - pos);
    const bool stringArray = tag.starts_with("<Array ");
    const auto name = attribute(tag, "Name");
    if (!name) fail(where, "a DataArray without a Name" + accepted);
    const std::string array = (stringArray ? "Array \"" : "DataArray \"") + echoed(*name) + "\"";
    if (std::find(names.begin(), names.end(), *name) != names.end())
      fail(where, array + " a second time" + accepted);
    names.emplace_back(*name);
    const auto format = attribute(tag, "format");
    const bool appended = format == std::string_view("appended");
    if (format != std::string_view("ascii") && !(appended && !stringArray))
      fail(where, array + ": format \"" + echoed(format.value_or("")) +
                      "\"; accepted: ascii or appended (as `electrodem run` writes it)");
    // An appended array is one self-closed tag; an ASCII one holds its values up to its end tag.
    const std::string_view kClose = stringArray ? "</Array>" : "</DataArray>";
    const auto close = appended ? tagEnd : xml.find(kClose, tagEnd);
    const std::string_view data = close == std::string_view::npos
                                      ? xml.substr(tagEnd + 1)
                                      : xml.substr(tagEnd + 1, close - tagEnd - 1);
    if (appended ? !tag.ends_with("/")
                 : close == std::string_view::npos || data.find('<') != std::string_view::npos)
      fail(where, array + " is not closed by " + (appended ? "/>" : std::string(kClose)) +
                      " (cut?)" + accepted);
    pos = appended ? tagEnd + 1 : close + kClose.size();
    if (stringArray) {
      if (*name == "species_names") checkSpeciesNames(tag, data, species, file, where);
      continue; // other string arrays: not read
    }
    // TimeValue is field data (one tuple); every other array has a tuple per point.
    const bool field = *name == "TimeValue";
    const std::uint64_t components =
        field ? countAttribute(tag, "NumberOfTuples", fileName, array)
              : countAttribute(tag, "NumberOfComponents", fileName, array);
    if (components < 1 || components > 9 || (field && components != 1))
      fail(where, array + ": " + (field ? "NumberOfTuples " : "NumberOfComponents ") +
                      std::to_string(components) + "; accepted: " + (field ? "1" : "1 to 9"));
    const std::uint64_t expected = field ? 1 : n * components;
    auto slot = std::find_if(needed.begin(), needed.end(),
                             [&](const Needed& s) { return s.name == *name; });
    if (slot != needed.end()) {
      if (slot->components != components)
        fail(where, array + ": NumberOfComponents " + std::to_string(components) +
                        "; accepted: " + std::to_string(slot->components));
      slot->seen = true;
    }
    std::vector<double>* keep = slot != needed.end() ? &slot->values : nullptr;
    if (appended)
      binaryValues(app, tag, expected, keep, file, where, array);
    else
      asciiValues(data, expected, keep, where, array,
                  field ? std::string(" (NumberOfTuples 1)")
                        : " (Piece NumberOfPoints " + std::to_string(n) + " x NumberOfComponents " +
                              std::to_string(components) + ")");
  }
  for (const Needed& s : needed)
    if (!s.seen && s.name != "TimeValue")
      fail(file, "no DataArray \"" + std::string(s.name) + "\"" + accepted);
  return savedState(needed, n, file, species);
}

SavedState readVtpFrame(const fs::path& path, const SpeciesTable& species) {
  const std::string file = path.string();
  std::uint64_t bytes = 0;
  const std::string head = readInputFileHead(path, "frame", kMaxCsvBytes, kVtpHeadBytes, bytes);
  vtpDeclaredPoints(head, bytes, file); // the declared size against the file's, before the rest
  return parseVtpFrame(readInputFile(path, "frame", kMaxCsvBytes), file, species);
}

// ---------------------------------------------------------------- frames.pvd

std::vector<std::pair<double, std::string>> parsePvd(std::string_view text,
                                                     std::string_view fileName) {
  const std::string file(fileName);
  const std::string accepted = "; accepted: frames.pvd as `electrodem run` writes it";
  const auto closing = text.rfind("</Collection>");
  if (text.find("<VTKFile type=\"Collection\"") == std::string_view::npos ||
      closing == std::string_view::npos || !trimmedRight(text).ends_with("</VTKFile>"))
    fail(file, "not a whole VTK collection (<VTKFile type=\"Collection\"> ... </Collection> "
               "</VTKFile>, nothing after it: cut?)" +
                   accepted);
  std::vector<std::pair<double, std::string>> frames;
  for (std::size_t pos = text.find("<DataSet "); pos != std::string_view::npos && pos < closing;
       pos = text.find("<DataSet ", pos)) {
    const std::string where = file + ":" + std::to_string(lineAt(text, pos));
    const auto end = text.find("/>", pos);
    if (end == std::string_view::npos || end > closing)
      fail(where, "a DataSet tag not closed by />" + accepted);
    const std::string_view tag = text.substr(pos, end - pos);
    const auto t = attribute(tag, "timestep");
    const auto time = t ? exactNumber<double>(*t) : std::nullopt;
    if (!time)
      fail(where, "DataSet " + std::to_string(frames.size()) + ": timestep \"" +
                      echoed(t.value_or("")) + "\"; accepted: a finite time [s]");
    const std::string want = "frames/" + frameFileName(frames.size());
    const auto name = attribute(tag, "file");
    if (name != std::string_view(want))
      fail(where, "DataSet " + std::to_string(frames.size()) + ": file \"" +
                      echoed(name.value_or("")) + "\"; accepted: " + want +
                      " (the run's frames in order)");
    frames.emplace_back(*time, want);
    pos = end;
  }
  return frames;
}

std::vector<std::pair<double, std::string>> readPvd(const fs::path& path) {
  return parsePvd(readInputFile(path, "frames.pvd", kMaxScenarioBytes), path.string());
}

} // namespace electrodem::io
