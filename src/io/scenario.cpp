// Scenario files (TOML): parse, validate, derive, echo. Keys: docs/scenario.md.
#include "electrodem/io/scenario.hpp"
#include "electrodem/io/output.hpp"
#include "electrodem/io/particle_csv.hpp"

#include "electrodem/integrate/velocity_verlet.hpp"
#include "electrodem/neighbor/neighbor_list.hpp"
#include "electrodem/packing/rsa_packing.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>
#include <unordered_map>
#include <utility>

namespace electrodem::io {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// ------------------------------------------------------------------ enum names

template <class E>
using Names = std::vector<std::pair<std::string_view, E>>;

const Names<ChargeRule> kChargeRules{{"per_particle", ChargeRule::PerParticle},
                                     {"per_unit_mass", ChargeRule::PerUnitMass},
                                     {"per_unit_area", ChargeRule::PerUnitArea}};
const Names<int> kNormalLaws{{"zohdi_power", 0}, {"hertz", 1}, {"hooke", 2}};
const Names<int> kFrictionLaws{
    {"stick_slip", 0}, {"cundall_strack", 1}, {"none", 2}, {"mindlin", 3}};
const Names<DissipationMode> kDissipation{{"contact_point", DissipationMode::ContactPoint},
                                          {"centre", DissipationMode::Centre},
                                          {"normal", DissipationMode::Normal},
                                          {"linear_dashpot", DissipationMode::LinearDashpot},
                                          {"none", DissipationMode::None},
                                          {"tsuji", DissipationMode::Tsuji}};
const Names<NearFieldBasis> kBases{{"charge", NearFieldBasis::Charge},
                                   {"surface_area", NearFieldBasis::SurfaceArea},
                                   {"volume", NearFieldBasis::Volume},
                                   {"mass", NearFieldBasis::Mass}};
const Names<FieldRegion::Kind> kFieldRegions{{"everywhere", FieldRegion::Kind::Everywhere},
                                             {"below_x", FieldRegion::Kind::HalfSpace},
                                             {"box", FieldRegion::Kind::Box}};
const Names<DragModel> kDragModels{
    {"chow", DragModel::Chow}, {"stokes", DragModel::Stokes}, {"none", DragModel::None}};
const Names<NeighborMethod> kNeighborMethods{{"cell_list", NeighborMethod::CellList},
                                             {"brute_force", NeighborMethod::BruteForce}};
const Names<int> kSchemes{{"implicit", 1}, {"verlet", 0}};
const Names<NearFieldSum> kNearFieldSums{{"direct", NearFieldSum::Direct},
                                         {"tree", NearFieldSum::Tree}};
const Names<SweepOrdering> kOrderings{{"gauss_seidel", SweepOrdering::GaussSeidel},
                                      {"jacobi", SweepOrdering::Jacobi},
                                      {"coloured", SweepOrdering::Coloured}};
const Names<Acceleration> kAccelerations{{"none", Acceleration::None},
                                         {"anderson", Acceleration::Anderson}};
const Names<Predictor> kPredictors{{"none", Predictor::None},
                                   {"explicit", Predictor::Explicit},
                                   {"extrapolated", Predictor::Extrapolated}};
const Names<StepRule> kStepRules{{"paper", StepRule::Paper}, {"pi", StepRule::PI}};
const Names<int> kRsaRegions{{"cylinder", 0}, {"box", 1}};
const Names<OnExit> kOnExit{{"error", OnExit::Error}, {"remove", OnExit::Remove}};
constexpr const char* kAxisNames[3] = {"x", "y", "z"};

template <class E>
std::string nameOf(const Names<E>& names, E v) {
  for (const auto& [n, e] : names)
    if (e == v) return std::string(n);
  return "?";
}

template <class E>
std::string listOf(const Names<E>& names) {
  std::string s = "one of";
  for (std::size_t k = 0; k < names.size(); ++k)
    s += (k == 0 ? " \"" : ", \"") + std::string(names[k].first) + "\"";
  return s;
}

// ------------------------------------------------------------------ errors

/// Tables and arrays nested deeper than this are shown as "{ ... }" and "[ ... ]" in
/// messages: a table header of 15000 dotted parts made the renderer recurse 15000 deep
/// (a stack overflow, exit 139).
constexpr int kMaxRenderDepth = 8;

void renderTo(const toml::node& n, std::string& out, int depth) {
  // Arrays and tables element by element, in toml++'s inline layout ("[ 1, 2 ]",
  // "{ a = 1 }"): toml++ 3.3's formatter sizes them up by casting log10(|v|) of each float
  // to size_t unchecked, undefined for |v| < 0.1, inf and nan (found by fuzz/fuzz_scenario:
  // `[1e-5]` under an unknown key). Scalars are still printed by toml++.
  if (const toml::array* a = n.as_array()) {
    if (a->empty()) {
      out += "[]";
    } else if (depth >= kMaxRenderDepth) {
      out += "[ ... ]";
    } else {
      out += "[ ";
      for (std::size_t i = 0; i < a->size(); ++i) {
        if (i) out += ", ";
        renderTo(*a->get(i), out, depth + 1);
      }
      out += " ]";
    }
    return;
  }
  if (const toml::table* t = n.as_table()) {
    if (t->empty()) {
      out += "{}";
    } else if (depth >= kMaxRenderDepth) {
      out += "{ ... }";
    } else {
      out += "{ ";
      bool first = true;
      for (const auto& [k, v] : *t) {
        std::ostringstream key;
        key << k;
        out += (first ? "" : ", ") + key.str() + " = ";
        renderTo(v, out, depth + 1);
        first = false;
      }
      out += " }";
    }
    return;
  }
  // Floats in the shortest form that reads back (-0.1, not toml++'s -0.10000000000000001;
  // the rule of core/error.hpp), with ".0" kept on whole numbers so "expected an integer;
  // got 3.0" still shows why.
  if (const auto* f = n.as_floating_point()) {
    const double v = f->get();
    if (std::isinf(v)) {
      out += v > 0 ? "inf" : "-inf";
      return;
    }
    char buf[64];
    const auto res = std::to_chars(buf, buf + sizeof buf, v);
    const std::string_view text(buf, static_cast<std::size_t>(res.ptr - buf));
    out += text;
    if (text.find_first_of(".eEn") == std::string_view::npos) out += ".0";
    return;
  }
  std::ostringstream os;
  n.visit([&](const auto& v) { os << v; });
  out += os.str();
}

/// A value as a message shows it: nesting cut at kMaxRenderDepth, the text at kMaxEchoChars
/// (a 1e6-element array or a 10 MB string was printed whole).
std::string render(const toml::node& n) {
  std::string out;
  renderTo(n, out, 0);
  return cutForMessage(std::move(out));
}

/// The source path of what an override (--set) brings: messages name the override.
std::string overrideSource(const std::string& text) {
  return "--set " + echoed(text);
}
bool isOverrideSource(const std::string& path) {
  return path.rfind("--set ", 0) == 0;
}

[[noreturn]] void fail(const std::string& file, const toml::source_region& src,
                       const std::string& key, const std::string& problem,
                       const std::string& got = {}, const std::string& accepted = {}) {
  // A node made by --set carries the path "--set <override>": report that instead of the
  // file (without a line: an override has one).
  const std::string where = src.path && !src.path->empty() ? *src.path : file;
  std::string msg = where;
  if (src.begin.line > 0 && !isOverrideSource(where)) msg += ":" + std::to_string(src.begin.line);
  msg += ": " + key + ": " + problem;
  if (!got.empty()) msg += "; got " + got;
  if (!accepted.empty()) msg += "; accepted: " + accepted;
  throw ScenarioError(msg);
}

// ------------------------------------------------------------------ nesting

/// The most parts of a dotted key or table header, and the deepest nesting of tables and
/// arrays, that a scenario may have (docs/scenario.md).
constexpr std::size_t kMaxKeyParts = 32;
constexpr std::size_t kMaxNesting = 64;

bool isBareKeyChar(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '-';
}

/// Refuses TOML text whose keys or nesting go deeper than kMaxKeyParts / kMaxNesting,
/// before toml++ sees it: toml++ 3.3 recurses once per level while it parses and frees a
/// table, so a header of 100000 dotted parts (a 200 KB file) overflowed the stack (exit
/// 139). A light lexer: strings and comments are skipped; a key is a run of bare words,
/// quoted strings and dots that ends in '=' (or ']' for a header). A value's run has at most
/// one dot (a float, a time), so only keys can reach the limit. `where` names the text.
void checkNesting(std::string_view t, const std::string& where, bool fromOverride) {
  std::size_t line = 1, lineBegin = 0, dots = 0, runStart = 0, headerParts = 0, open = 0,
              pending = 0;
  bool inRun = false, lineStart = true, inHeader = false;
  std::vector<std::size_t> stack; // what each open '{' or '[' adds to the depth
  auto refuse = [&](const std::string& problem, std::string_view got, const std::string& acc) {
    std::string msg = where;
    if (!fromOverride) msg += ":" + std::to_string(line);
    throw ScenarioError(msg + ": " + problem + "; got " + echoed(got) + "; accepted: " + acc);
  };
  auto depthCheck = [&](std::size_t depth, std::size_t i) {
    if (depth > kMaxNesting)
      refuse("tables and arrays nested " + std::to_string(depth) + " deep",
             t.substr(lineBegin, i + 1 - lineBegin),
             "at most " + std::to_string(kMaxNesting) + " levels (docs/scenario.md)");
  };
  for (std::size_t i = 0; i < t.size(); ++i) {
    const char c = t[i];
    if (c == '\n') {
      ++line;
      lineBegin = i + 1;
      lineStart = true;
      inRun = false;
      pending = 0;
      continue;
    }
    if (c == ' ' || c == '\t' || c == '\r') continue;
    const bool atLineStart = lineStart;
    lineStart = false;
    if (c == '#') { // a comment, to the end of the line
      const auto nl = t.find('\n', i);
      if (nl == std::string_view::npos) break;
      i = nl - 1;
      continue;
    }
    if (c == '"' || c == '\'') {
      const bool basic = c == '"';
      if (t.substr(i, 3) == (basic ? "\"\"\"" : "'''")) { // multi-line: a value, never a key
        std::size_t j = i + 3;
        while (j < t.size() && t.substr(j, 3) != (basic ? "\"\"\"" : "'''")) {
          if (basic && t[j] == '\\' && j + 1 < t.size() && t[j + 1] != '\n') ++j;
          if (t[j] == '\n') {
            ++line;
            lineBegin = j + 1;
          }
          ++j;
        }
        // Up to two more quotes belong to the string ("""a""""" ends in a"").
        for (int extra = 0; extra < 2 && j + 3 < t.size() && t[j + 3] == c; ++extra) ++j;
        i = std::min(j + 2, t.size());
        inRun = false;
        continue;
      }
      if (!inRun) {
        runStart = i;
        dots = 0;
      }
      std::size_t j = i + 1;
      while (j < t.size() && t[j] != c && t[j] != '\n') {
        if (basic && t[j] == '\\' && j + 1 < t.size() && t[j + 1] != '\n') ++j;
        ++j;
      }
      i = j < t.size() && t[j] == '\n' ? j - 1 : j; // the newline is counted above
      inRun = true;
      continue;
    }
    if (isBareKeyChar(c) || c == '.') {
      if (!inRun) {
        runStart = i;
        dots = 0;
      }
      inRun = true;
      if (c == '.') ++dots;
      continue;
    }
    // Anything else ends the run.
    const std::size_t parts = inRun ? dots + 1 : 0;
    const bool closesHeader = inHeader && c == ']';
    if ((c == '=' || closesHeader) && parts > kMaxKeyParts)
      refuse("a key of " + std::to_string(parts) + " dotted parts",
             t.substr(runStart, i - runStart),
             "keys and table headers of at most " + std::to_string(kMaxKeyParts) +
                 " parts (docs/scenario.md)");
    if (c == '=') {
      pending = parts;
      depthCheck(headerParts + open + pending, i);
    } else if (c == '[' && atLineStart && stack.empty() && !inHeader) {
      inHeader = true; // a table header, [a.b] or [[a.b]]
      if (i + 1 < t.size() && t[i + 1] == '[') ++i;
    } else if (closesHeader) {
      inHeader = false;
      headerParts = parts;
      open = 0;
      if (i + 1 < t.size() && t[i + 1] == ']') ++i;
    } else if (c == '{' || c == '[') {
      // "a.b = {": a, then b the inline table; "[" in an array: one level more.
      stack.push_back(std::max<std::size_t>(pending, 1));
      open += stack.back();
      pending = 0;
      depthCheck(headerParts + open, i);
    } else if ((c == '}' || c == ']') && !stack.empty()) {
      open -= stack.back();
      stack.pop_back();
      pending = 0;
    } else if (c == ',') {
      pending = 0;
    }
    inRun = false;
  }
}

// ------------------------------------------------------------------ reader

/// Reads one table: every key read is marked, finish() rejects the keys nobody read.
class Reader {
public:
  Reader(const toml::table& t, std::string path, const std::string& file)
      : t_(t), path_(std::move(path)), file_(file) {}

  std::string key(std::string_view k) const {
    return path_.empty() ? std::string(k) : path_ + "." + std::string(k);
  }
  const std::string& path() const { return path_; }
  const std::string& file() const { return file_; }
  const toml::source_region& source() const { return t_.source(); }
  int line() const { return static_cast<int>(t_.source().begin.line); }
  /// The table's line in the file; 0 when the file has no such table (absent, or made by
  /// --set), so that a build-time message names no line of the file that is not there.
  int fileLine() const {
    const auto& p = t_.source().path;
    return p && !p->empty() && !isOverrideSource(*p) ? line() : 0;
  }

  const toml::node* get(std::string_view k) {
    seen_.insert(std::string(k));
    return t_.get(k);
  }
  bool has(std::string_view k) const { return t_.contains(k); }

  [[noreturn]] void missing(std::string_view k, const std::string& accepted) const {
    fail(file_, t_.source(), key(k), "missing required key", {}, accepted);
  }
  [[noreturn]] void bad(const toml::node& n, std::string_view k, const std::string& problem,
                        const std::string& accepted) const {
    fail(file_, n.source(), key(k), problem, render(n), accepted);
  }

  using Check = std::function<bool(double)>;

  double number(std::string_view k, std::optional<double> def, const Check& ok,
                const std::string& accepted) {
    const toml::node* n = get(k);
    if (!n) {
      if (!def) missing(k, "a number, " + accepted);
      return *def;
    }
    return numberOf(*n, key(k), ok, accepted);
  }
  double numberOf(const toml::node& n, const std::string& fullKey, const Check& ok,
                  const std::string& accepted) const {
    double v = 0.0;
    if (auto i = n.as_integer())
      v = static_cast<double>(i->get());
    else if (auto f = n.as_floating_point())
      v = f->get();
    else
      fail(file_, n.source(), fullKey, "wrong type (expected a number)", render(n), accepted);
    if (std::isnan(v) || !ok(v))
      fail(file_, n.source(), fullKey, "value out of range", render(n), accepted);
    return v;
  }

  std::int64_t integer(std::string_view k, std::optional<std::int64_t> def, std::int64_t lo,
                       std::int64_t hi) {
    const std::string accepted =
        "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    const toml::node* n = get(k);
    if (!n) {
      if (!def) missing(k, accepted);
      return *def;
    }
    auto i = n->as_integer();
    if (!i) bad(*n, k, "wrong type (expected an integer)", accepted);
    if (i->get() < lo || i->get() > hi) bad(*n, k, "value out of range", accepted);
    return i->get();
  }

  bool boolean(std::string_view k, bool def) {
    const toml::node* n = get(k);
    if (!n) return def;
    auto b = n->as_boolean();
    if (!b) bad(*n, k, "wrong type (expected a boolean)", "true or false");
    return b->get();
  }

  std::string string(std::string_view k, std::optional<std::string> def,
                     const std::string& accepted = "a non-empty string") {
    const toml::node* n = get(k);
    if (!n) {
      if (!def) missing(k, accepted);
      return *def;
    }
    auto s = n->as_string();
    if (!s) bad(*n, k, "wrong type (expected a string)", accepted);
    if (s->get().empty()) bad(*n, k, "value out of range", accepted);
    return s->get();
  }

  template <class E>
  E choice(std::string_view k, E def, const Names<E>& names) {
    const toml::node* n = get(k);
    if (!n) return def;
    auto s = n->as_string();
    if (!s) bad(*n, k, "wrong type (expected a string)", listOf(names));
    for (const auto& [name, e] : names)
      if (name == s->get()) return e;
    bad(*n, k, "unknown value", listOf(names));
  }

  Vec3 vec(std::string_view k, std::optional<Vec3> def, const std::string& accepted = "finite") {
    const toml::node* n = get(k);
    if (!n) {
      if (!def) missing(k, "an array of 3 numbers, " + accepted);
      return *def;
    }
    auto a = n->as_array();
    const std::string acc = "an array of 3 numbers, " + accepted;
    if (!a) bad(*n, k, "wrong type (expected an array of 3 numbers)", acc);
    if (a->size() != 3) bad(*n, k, "wrong length (expected 3 numbers)", acc);
    double c[3];
    for (std::size_t d = 0; d < 3; ++d)
      c[d] = numberOf(
          *a->get(d), key(k) + "[" + std::to_string(d) + "]",
          [](double v) { return std::isfinite(v); }, "a finite number");
    return {c[0], c[1], c[2]};
  }

  /// A sub-table (absent: an empty one, so defaults apply).
  const toml::table& table(std::string_view k) {
    static const toml::table kEmpty;
    const toml::node* n = get(k);
    if (!n) return kEmpty;
    auto t = n->as_table();
    if (!t) bad(*n, k, "wrong type (expected a table)", "a table [" + key(k) + "]");
    return *t;
  }
  /// An array of tables (absent: empty).
  std::vector<const toml::table*> tables(std::string_view k) {
    std::vector<const toml::table*> out;
    const toml::node* n = get(k);
    if (!n) return out;
    auto a = n->as_array();
    const std::string acc = "an array of tables [[" + key(k) + "]]";
    if (!a) bad(*n, k, "wrong type (expected an array of tables)", acc);
    for (std::size_t i = 0; i < a->size(); ++i) {
      auto t = a->get(i)->as_table();
      if (!t) bad(*a->get(i), k, "wrong type (expected an array of tables)", acc);
      out.push_back(t);
    }
    return out;
  }

  /// Rejects keys nobody read.
  void finish() const {
    for (const auto& [k, n] : t_)
      if (!seen_.count(std::string(k.str())))
        fail(file_, n.source(), key(k.str()), "unknown key", render(n),
             "see docs/scenario.md for the keys of " + (path_.empty() ? "the top level" : path_));
  }

private:
  const toml::table& t_;
  std::string path_;
  const std::string& file_;
  std::set<std::string> seen_;
};

const Reader::Check positive = [](double v) { return std::isfinite(v) && v > 0.0; };
const Reader::Check nonNegative = [](double v) { return std::isfinite(v) && v >= 0.0; };
const Reader::Check finite = [](double v) { return std::isfinite(v); };

std::string indexed(const std::string& k, std::size_t i) {
  return k + "[" + std::to_string(i) + "]";
}

/// Calls f; a core InvalidArgument becomes a ScenarioError located at the reader's table.
template <class F>
void coreCheck(const Reader& r, const std::string& key, F&& f) {
  try {
    f();
  } catch (const ScenarioError&) {
    throw;
  } catch (const InvalidArgument& e) {
    fail(r.file(), r.source(), key, e.what());
  }
}

// ------------------------------------------------------------------ sections

constexpr std::size_t kMaxNameChars = 100;
/// The most output intervals (frames after the one at t = 0) a scenario may ask for.
constexpr std::size_t kMaxFrames = 10000;

bool isValidName(const std::string& n) {
  auto alnum = [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9');
  };
  if (n.empty() || n.size() > kMaxNameChars || !alnum(n[0])) return false;
  return std::all_of(n.begin(), n.end(),
                     [&](char c) { return alnum(c) || c == '_' || c == '-' || c == '.'; });
}

void readScenario(Reader& top, Scenario& s) {
  Reader r(top.table("scenario"), "scenario", top.file());
  if (!top.has("scenario")) top.missing("scenario", "a table [scenario] with at least name");
  // The CLI writes to out/<name>: "../../x", an absolute path, "..", "." or a NUL (which cut
  // the name) escaped out/ or named no folder of its own.
  const std::string nameRule = "1 to " + std::to_string(kMaxNameChars) +
                               " characters from A-Z a-z 0-9 _ - ., the first a letter or a "
                               "digit (the name is the output folder out/<name>)";
  s.name = r.string("name", std::nullopt, nameRule);
  if (!isValidName(s.name)) r.bad(*r.get("name"), "name", "not a valid name", nameRule);
  s.duration = r.number("duration", 1.0, positive, "finite and > 0 [s]");
  s.outputInterval = r.number("output_interval", s.duration / 7.0, positive,
                              "finite and > 0 [s] (default duration / 7: the paper's 8 frames)");
  // 1e-7 wrote 1e5 frames (or 1e7) without a word. The slack lets duration / kMaxFrames
  // itself through when the division rounds up.
  if (s.duration / s.outputInterval > static_cast<double>(kMaxFrames) * (1.0 + 1e-9))
    r.bad(*r.get("output_interval"), "output_interval",
          "too many frames: duration " + detail::concat(s.duration) + " s / output_interval " +
              detail::concat(s.outputInterval) +
              " s = " + detail::concat(s.duration / s.outputInterval) + " intervals",
          "at most " + std::to_string(kMaxFrames) +
              " intervals (docs/scenario.md): an interval >= " +
              detail::concat(s.duration / static_cast<double>(kMaxFrames)) + " s");
  const std::int64_t seed = r.integer("seed", 1, 0, std::numeric_limits<std::int64_t>::max());
  s.seed = static_cast<std::uint64_t>(seed);
  r.finish();
}

/// Species name -> id: a lookup per use (particles, walls, pairs) in O(1), not a scan of the
/// species (thousands of species made the reader quadratic).
using SpeciesIds = std::unordered_map<std::string, std::size_t>;

SpeciesIds speciesIds(const Scenario& s) {
  SpeciesIds ids;
  ids.reserve(s.species.size());
  for (std::size_t k = 0; k < s.species.size(); ++k) ids.emplace(s.species[k].name, k);
  return ids;
}

void readSpecies(Reader& top, Scenario& s) {
  const auto list = top.tables("species");
  SpeciesIds seen;
  if (list.empty()) top.missing("species", "at least one [[species]] table with a name");
  for (std::size_t i = 0; i < list.size(); ++i) {
    Reader r(*list[i], indexed("species", i), top.file());
    Species sp;
    sp.name = r.string("name", std::nullopt);
    if (!seen.emplace(sp.name, i).second)
      r.bad(*r.get("name"), "name", "duplicate species name",
            "a name not used before (species[" + std::to_string(seen[sp.name]) + "] has it)");
    sp.density = r.number("density", sp.density, positive, "finite and > 0 [kg/m^3]");
    sp.kp0 = r.number("kp0", sp.kp0, nonNegative, "finite and >= 0 [N/m^2]");
    sp.pp = r.number("pp", sp.pp, positive, "finite and > 0");
    sp.damping = r.number("damping", sp.damping, nonNegative, "finite and >= 0 [N s/m^3]");
    sp.kf = r.number("kf", sp.kf, nonNegative, "finite and >= 0 [N/m^3]");
    sp.muS = r.number("mu_s", sp.muS, nonNegative, "finite and >= 0");
    sp.muD = r.number("mu_d", sp.muD, nonNegative, "finite and >= 0");
    sp.knb = r.number("knb", sp.knb, nonNegative, "finite and >= 0 [N/m^2]");
    sp.pb = r.number("pb", sp.pb, positive, "finite and > 0");
    sp.ktb = r.number("ktb", sp.ktb, nonNegative, "finite and >= 0 [N/m^3]");
    sp.youngs = r.number("youngs", sp.youngs, positive, "finite and > 0 [Pa]");
    sp.poisson = r.number(
        "poisson", sp.poisson, [](double v) { return v > -1.0 && v < 0.5; }, "in (-1, 0.5)");
    sp.kt = r.number("kt", sp.kt, nonNegative, "finite and >= 0 [N/m]");
    sp.restitution = r.number(
        "restitution", sp.restitution, [](double v) { return v > 0.0 && v <= 1.0; },
        "in (0, 1] (used by the tsuji dissipation)");
    r.finish();
    coreCheck(r, r.path(), [&] { SpeciesTable::validate(sp); });
    s.species.push_back(sp);
  }
}

void requireSpecies(const Reader& r, const Scenario& s, const SpeciesIds& ids,
                    const std::string& name, const toml::node* n, std::string_view k) {
  if (ids.count(name)) return;
  constexpr std::size_t kListed = 10;
  std::string acc = "the name of a [[species]]:";
  for (std::size_t j = 0; j < s.species.size() && j < kListed; ++j)
    acc += " \"" + echoed(s.species[j].name) + "\"";
  if (s.species.size() > kListed)
    acc += " and " + std::to_string(s.species.size() - kListed) + " more";
  r.bad(*n, k, "unknown species", acc);
}

/// The pair parameters a [[species_pairs]] table may set, with their ranges.
struct PairKey {
  const char* key;
  double PairParams::*member;
  bool positiveOnly;
  const char* unit;
};
constexpr PairKey kPairKeys[] = {
    {"pp", &PairParams::pp, true, ""},
    {"damping", &PairParams::damping, false, " [N s/m^3]"},
    {"kf", &PairParams::kf, false, " [N/m^3]"},
    {"mu_s", &PairParams::muS, false, ""},
    {"mu_d", &PairParams::muD, false, ""},
    {"knb", &PairParams::knb, false, " [N/m^2]"},
    {"pb", &PairParams::pb, true, ""},
    {"ktb", &PairParams::ktb, false, " [N/m^3]"},
    {"kt", &PairParams::kt, false, " [N/m]"},
    {"youngs_star", &PairParams::youngsStar, true, " [Pa]"},
    {"shear_star", &PairParams::shearStar, true, " [Pa]"},
    {"restitution", &PairParams::restitution, true, " and <= 1"},
};

void readSpeciesPairs(Reader& top, Scenario& s, const SpeciesIds& ids) {
  const auto list = top.tables("species_pairs");
  std::set<std::pair<std::size_t, std::size_t>> given;
  for (std::size_t i = 0; i < list.size(); ++i) {
    Reader r(*list[i], indexed("species_pairs", i), top.file());
    SpeciesPairSpec ps;
    ps.line = r.line();
    const std::string acc = "an array of two [[species]] names, e.g. [\"binder\", \"substrate\"]";
    const toml::node* n = r.get("between");
    if (!n) r.missing("between", acc);
    const toml::array* arr = n->as_array();
    if (!arr || arr->size() != 2 || !arr->get(0)->is_string() || !arr->get(1)->is_string())
      r.bad(*n, "between", "wrong type", acc);
    ps.a = arr->get(0)->as_string()->get();
    ps.b = arr->get(1)->as_string()->get();
    requireSpecies(r, s, ids, ps.a, n, "between");
    requireSpecies(r, s, ids, ps.b, n, "between");
    const std::size_t a = ids.at(ps.a), b = ids.at(ps.b);
    if (!given.emplace(std::min(a, b), std::max(a, b)).second)
      r.bad(*n, "between", "pair given twice", "each pair at most once");
    ps.params = SpeciesTable::combine(s.species[a], s.species[b]);
    for (const PairKey& k : kPairKeys) {
      double& v = ps.params.*k.member;
      if (k.positiveOnly)
        v = r.number(k.key, v, positive, std::string("finite and > 0") + k.unit);
      else
        v = r.number(k.key, v, nonNegative, std::string("finite and >= 0") + k.unit);
    }
    if (ps.params.restitution > 1.0)
      r.bad(*r.get("restitution"), "restitution", "value out of range", "in (0, 1]");
    r.finish();
    s.speciesPairs.push_back(ps);
  }
}

void readParticles(Reader& top, Scenario& s, const SpeciesIds& ids) {
  Reader r(top.table("particles"), "particles", top.file());
  const auto rsa = r.tables("rsa");
  for (std::size_t i = 0; i < rsa.size(); ++i) {
    Reader q(*rsa[i], indexed("particles.rsa", i), top.file());
    RsaSource src;
    src.line = q.line();
    src.region = nameOf(kRsaRegions, q.choice("region", 0, kRsaRegions));
    if (src.region == "cylinder") {
      src.centre = q.vec("centre", src.centre);
      src.radius = q.number("radius", src.radius, positive, "finite and > 0 [m]");
      src.length = q.number("length", src.length, positive, "finite and > 0 [m] (along x)");
    } else {
      src.lo = q.vec("lo", std::nullopt);
      src.hi = q.vec("hi", std::nullopt, "finite, each component > lo's");
      if (!(src.hi.x > src.lo.x && src.hi.y > src.lo.y && src.hi.z > src.lo.z))
        q.bad(*q.get("hi"), "hi", "value out of range", "each component > lo's");
    }
    const auto members = q.tables("members");
    if (members.empty())
      q.missing("members", "an array of tables {species, count, radius}, at least one");
    for (std::size_t m = 0; m < members.size(); ++m) {
      Reader mr(*members[m], indexed(q.path() + ".members", m), top.file());
      RsaMember mem;
      mem.species = mr.string("species", std::nullopt);
      requireSpecies(mr, s, ids, mem.species, mr.get("species"), "species");
      mem.count = static_cast<std::size_t>(mr.integer("count", std::nullopt, 0, 100000000));
      mem.radius = mr.number("radius", std::nullopt, positive, "finite and > 0 [m]");
      mr.finish();
      src.members.push_back(mem);
    }
    src.maxAttempts = static_cast<std::size_t>(q.integer("max_attempts", 100000, 1, 1000000000));
    src.velocity = q.vec("velocity", src.velocity);
    q.finish();
    s.rsa.push_back(src);
  }
  const auto inl = r.tables("inline");
  for (std::size_t i = 0; i < inl.size(); ++i) {
    Reader q(*inl[i], indexed("particles.inline", i), top.file());
    InlineParticle p;
    p.line = q.line();
    p.position = q.vec("position", std::nullopt);
    p.velocity = q.vec("velocity", Vec3{});
    p.angularVelocity = q.vec("angular_velocity", Vec3{});
    p.radius = q.number("radius", std::nullopt, positive, "finite and > 0 [m]");
    p.species = q.string("species", std::nullopt);
    requireSpecies(q, s, ids, p.species, q.get("species"), "species");
    p.sign = static_cast<int>(q.integer("sign", 1, -1, 1));
    if (p.sign == 0) q.bad(*q.get("sign"), "sign", "value out of range", "+1 or -1");
    p.temperature = q.number("temperature", s.particleTemperature, positive, "finite and > 0 [K]");
    q.finish();
    s.inlineParticles.push_back(p);
  }
  if (r.has("csv")) {
    // Made absolute here (relative to the scenario file's folder), so the resolved scenario
    // names the file that was used wherever the resolved copy is written.
    const std::filesystem::path p(r.string("csv", std::nullopt, "a path to a CSV file"));
    s.csvPath = p.is_absolute()
                    ? p.string()
                    : std::filesystem::absolute(std::filesystem::path(top.file()).parent_path() / p)
                          .lexically_normal()
                          .string();
  }
  s.allowOverlap = r.boolean("allow_overlap", s.allowOverlap);
  r.finish();
  if (s.rsa.empty() && s.inlineParticles.empty() && s.csvPath.empty())
    fail(top.file(), top.source(), "particles", "no particle source", {},
         "at least one of [[particles.rsa]], [[particles.inline]], particles.csv");
}

void readCharge(Reader& top, Scenario& s) {
  Reader r(top.table("charge"), "charge", top.file());
  s.chargeRule = r.choice("rule", s.chargeRule, kChargeRules);
  s.qbar = r.number("qbar", s.qbar, finite, "finite [C, C/kg or C/m^2 by rule]");
  s.chargeLine = r.fileLine();
  r.finish();
}

void readWalls(Reader& top, Scenario& s, const SpeciesIds& ids) {
  const auto list = top.tables("walls");
  for (std::size_t i = 0; i < list.size(); ++i) {
    Reader r(*list[i], indexed("walls", i), top.file());
    WallSpec w;
    w.line = r.line();
    w.point = r.vec("point", w.point);
    w.normal = r.vec("normal", w.normal, "finite and not zero (normalized on use)");
    // Scaled by its largest |component| first: norm() of [1e300, 1e300, 0] overflowed (the
    // normal became 0, refused) and of [1e-160, 0, 0] underflowed (1.0000055664551362).
    const double big = std::max({std::abs(w.normal.x), std::abs(w.normal.y), std::abs(w.normal.z)});
    if (big == 0.0)
      r.bad(*r.get("normal"), "normal", "value out of range", "3 finite numbers, not all zero");
    // Divided component by component: Vec3's operator/ multiplies by 1 / big, which is inf
    // for big = 5e-324.
    const Vec3 scaled{w.normal.x / big, w.normal.y / big, w.normal.z / big};
    const double length = norm(scaled); // in [1, sqrt(3)]
    // Normalized once: a normal already of unit length (a resolved file) is kept bit for bit.
    if (std::abs(length * big - 1.0) > 1e-12)
      w.normal = Vec3{scaled.x / length, scaled.y / length, scaled.z / length};
    w.species = r.string("species", std::nullopt);
    requireSpecies(r, s, ids, w.species, r.get("species"), "species");
    w.temperature = r.number("temperature", w.temperature, positive, "finite and > 0 [K]");
    r.finish();
    s.walls.push_back(w);
  }
}

void readModel(Reader& top, Scenario& s) {
  ForceModel& m = s.model;
  {
    Reader r(top.table("contact"), "contact", top.file());
    m.contacts = r.boolean("particle_contacts", m.contacts);
    const int normal = r.choice("normal", static_cast<int>(m.normal.index()), kNormalLaws);
    m.normal = normal == 0 ? NormalLaw{ZohdiPowerLaw{}}
                           : (normal == 1 ? NormalLaw{HertzLaw{}} : NormalLaw{HookeLaw{}});
    m.dissipation.mode = r.choice("dissipation", m.dissipation.mode, kDissipation);
    const int fr = r.choice("friction", static_cast<int>(m.friction.index()), kFrictionLaws);
    m.friction = fr == 0   ? FrictionLaw{RegularizedStickSlip{}}
                 : fr == 1 ? FrictionLaw{CundallStrack{}}
                 : fr == 2 ? FrictionLaw{NoFriction{}}
                           : FrictionLaw{MindlinFriction{}};
    if (auto* mindlin = std::get_if<MindlinFriction>(&m.friction))
      mindlin->dampingRatio = r.number("mindlin_damping", mindlin->dampingRatio, nonNegative,
                                       "finite and >= 0 (eta_t / eta_n)");
    r.finish();
  }
  {
    Reader r(top.table("bond"), "bond", top.file());
    m.bond.enabled = r.boolean("enabled", m.bond.enabled);
    m.bond.epsCrit = r.number("eps_crit", m.bond.epsCrit, nonNegative, "finite and >= 0");
    r.finish();
  }
  {
    Reader r(top.table("thermal"), "thermal", top.file());
    m.thermal.enabled = r.boolean("enabled", m.thermal.enabled);
    m.thermal.a = r.number("a", m.thermal.a, finite, "finite");
    m.thermal.thetaStar =
        r.number("theta_star", m.thermal.thetaStar, positive, "finite and > 0 [K]");
    m.thermal.kLim = r.number("k_lim", m.thermal.kLim, nonNegative, "finite and >= 0 [N/m^2]");
    s.particleTemperature =
        r.number("temperature", s.particleTemperature, positive, "finite and > 0 [K]");
    r.finish();
  }
  {
    Reader r(top.table("near_field"), "near_field", top.file());
    auto& nf = m.nearField;
    nf.enabled = r.boolean("enabled", false);
    nf.basis = r.choice("basis", nf.basis, kBases);
    nf.abar1 = r.number("abar1", nf.abar1, finite, "finite");
    nf.beta1 = r.number("beta1", nf.beta1, positive, "finite and > 0");
    nf.abar2 = r.number("abar2", nf.abar2, finite, "finite");
    nf.beta2 = r.number("beta2", nf.beta2, positive, "finite and > 0");
    const std::string acc = "a centre distance > 0 [m] or \"all_pairs\"";
    nf.cutoff = 0.5; // PROVISIONAL default (MODEL.md §5; calibrated in docs/calibration.md)
    if (const toml::node* n = r.get("cutoff")) {
      if (auto str = n->as_string()) {
        if (str->get() != "all_pairs") r.bad(*n, "cutoff", "unknown value", acc);
        nf.cutoff = kInf;
      } else {
        nf.cutoff = r.numberOf(*n, r.key("cutoff"), positive, acc);
      }
    }
    nf.taper = r.number(
        "taper", 0.1, [](double v) { return v >= 0.0 && v <= 1.0; },
        "in [0, 1] (fraction of the cut-off; 0 = sharp)");
    nf.sum = r.choice("sum", nf.sum, kNearFieldSums);
    if (nf.sum == NearFieldSum::Tree && !nf.allPairs())
      r.bad(*r.get("sum"), "sum", "the tree sums all pairs, but a cut-off is set",
            "\"tree\" with cutoff = \"all_pairs\", or \"direct\"");
    nf.theta = r.number(
        "theta", nf.theta, [](double v) { return v >= 0.0 && v <= 1.0; },
        "in [0, 1] (Barnes-Hut opening angle; 0 = exact)");
    r.finish();
  }
  {
    Reader r(top.table("electric"), "electric", top.file());
    auto& lz = m.lorentz;
    lz.electric = r.vec("E", Vec3{});
    lz.magnetic = r.vec("B", Vec3{});
    const auto kind = r.choice("region", FieldRegion::Kind::Everywhere, kFieldRegions);
    if (kind == FieldRegion::Kind::HalfSpace)
      lz.region = FieldRegion::belowX(r.number("x0", std::nullopt, finite, "finite [m]"));
    else if (kind == FieldRegion::Kind::Box) {
      const Vec3 lo = r.vec("lo", std::nullopt);
      const Vec3 hi = r.vec("hi", std::nullopt, "finite, each component > lo's");
      if (!(hi.x > lo.x && hi.y > lo.y && hi.z > lo.z))
        r.bad(*r.get("hi"), "hi", "value out of range", "each component > lo's");
      lz.region = FieldRegion::box(lo, hi);
    } else {
      lz.region = FieldRegion::everywhere();
    }
    r.finish();
  }
  {
    Reader r(top.table("drag"), "drag", top.file());
    m.drag.model = r.choice("model", m.drag.model, kDragModels);
    m.drag.rhoGas = r.number("rho_gas", m.drag.rhoGas, nonNegative, "finite and >= 0 [kg/m^3]");
    m.drag.muGas = r.number("mu_gas", m.drag.muGas, positive, "finite and > 0 [Pa s]");
    m.drag.gasVelocity = r.vec("gas_velocity", Vec3{});
    r.finish();
  }
  {
    Reader r(top.table("gravity"), "gravity", top.file());
    m.gravity.g = r.vec("g", Vec3{-9.81, 0.0, 0.0});
    r.finish();
  }
  coreCheck(top, "model", [&] { validate(m, s.species.size()); });
}

void readIntegrator(Reader& top, Scenario& s) {
  Reader r(top.table("integrator"), "integrator", top.file());
  s.implicit = r.choice("scheme", 1, kSchemes) == 1;
  if (s.implicit) {
    auto& ip = s.implicitParams;
    auto& c = ip.control;
    ip.phi = r.number(
        "phi", ip.phi, [](double v) { return v >= 0.0 && v <= 1.0; }, "in [0, 1]");
    ip.ordering = r.choice("ordering", ip.ordering, kOrderings);
    ip.acceleration = r.choice("acceleration", ip.acceleration, kAccelerations);
    auto& aa = ip.anderson;
    aa.window = static_cast<int>(r.integer("anderson_window", aa.window, 1, 16));
    aa.regularization = r.number("anderson_regularization", aa.regularization, nonNegative,
                                 "finite and >= 0 (relative to |dF|^2 / m)");
    aa.safeguard = r.boolean("anderson_safeguard", aa.safeguard);
    aa.maxCondition = r.number(
        "anderson_max_condition", aa.maxCondition, [](double v) { return v > 1.0; }, "> 1, or inf");
    ip.predictor = r.choice("predictor", ip.predictor, kPredictors);
    c.rule = r.choice("step_rule", c.rule, kStepRules);
    c.piIntegral = r.number("pi_integral", c.piIntegral, positive, "finite and > 0 (k_I)");
    c.piProportional =
        r.number("pi_proportional", c.piProportional, nonNegative, "finite and >= 0 (k_P)");
    c.dtInitial = r.number("dt0", c.dtInitial, positive, "finite and > 0 [s]");
    c.dtMax = r.number(
        "dt_max", c.dtMax, [&](double v) { return std::isfinite(v) && v >= c.dtInitial; },
        "finite and >= dt0 [s]");
    c.dtMin = r.number(
        "dt_min", c.dtMin, [&](double v) { return v > 0.0 && v <= c.dtInitial; },
        "> 0 and <= dt0 [s]");
    c.tol = r.number("tol", c.tol, positive, "finite and > 0");
    c.maxSweeps = static_cast<int>(r.integer("max_sweeps", c.maxSweeps, 1, 100000));
    c.order = r.number("order", c.order, positive, "finite and > 0 (p of (C.5))");
    c.growthCap = r.number(
        "growth_cap", c.growthCap, [](double v) { return v > 1.0; },
        "> 1, or inf for none (the paper's rule)");
    c.fallbackReduction = r.number(
        "fallback_reduction", c.fallbackReduction, [](double v) { return v > 0.0 && v < 1.0; },
        "in (0, 1)");
    c.maxRestartFactor = r.number(
        "max_restart_factor", c.maxRestartFactor, [](double v) { return v > 0.0 && v <= 1.0; },
        "in (0, 1] (1 = the paper's rule)");
    coreCheck(r, "integrator", [&] { validate(ip); });
  } else {
    s.verletDt = r.number("dt", std::nullopt, positive, "finite and > 0 [s]");
  }
  r.finish();
}

void readNeighbors(Reader& top, Scenario& s) {
  Reader r(top.table("neighbors"), "neighbors", top.file());
  s.neighbors.method = r.choice("method", s.neighbors.method, kNeighborMethods);
  s.neighbors.skin =
      r.number("skin", s.neighbors.skin, nonNegative, "finite and >= 0 [m] (0 = automatic)");
  // Half lists (issue 12): how an all-particle evaluation visits the pairs (PairEvaluation).
  auto half = [&](const char* key, PairEvaluation& e) {
    e = r.boolean(key, e == PairEvaluation::Half) ? PairEvaluation::Half : PairEvaluation::Full;
  };
  half("half", s.model.contactPairs);
  half("half_near_field", s.model.nearFieldPairs);
  r.finish();
}

/// [domain] periodic: distinct axis names from "x", "y", "z" (absent: none).
std::array<bool, 3> readPeriodic(Reader& r) {
  std::array<bool, 3> periodic{false, false, false};
  const toml::node* n = r.get("periodic");
  if (!n) return periodic;
  const std::string accepted =
      "an array of distinct axes from \"x\", \"y\", \"z\" (e.g. [\"y\", \"z\"]; [] for none)";
  const toml::array* a = n->as_array();
  if (!a) r.bad(*n, "periodic", "wrong type (expected an array of axis names)", accepted);
  for (std::size_t k = 0; k < a->size(); ++k) {
    const toml::node& e = *a->get(k);
    const std::string key = indexed("periodic", k);
    const auto name = e.as_string();
    if (!name) r.bad(e, key, "wrong type (expected an axis name)", accepted);
    const auto axis = std::find(std::begin(kAxisNames), std::end(kAxisNames), name->get());
    if (axis == std::end(kAxisNames)) r.bad(e, key, "unknown axis", accepted);
    const auto d = static_cast<std::size_t>(axis - std::begin(kAxisNames));
    if (periodic[d]) r.bad(e, key, "axis given twice", accepted);
    periodic[d] = true;
  }
  return periodic;
}

void readDomain(Reader& top, Scenario& s) {
  if (!top.has("domain")) return;
  Reader r(top.table("domain"), "domain", top.file());
  const Vec3 lo = r.vec("lo", std::nullopt);
  const Vec3 hi = r.vec("hi", std::nullopt, "finite, each component > lo's");
  if (!(hi.x > lo.x && hi.y > lo.y && hi.z > lo.z))
    r.bad(*r.get("hi"), "hi", "value out of range", "each component > lo's");
  DomainBox box{lo, hi};
  box.onExit = r.choice("on_exit", box.onExit, kOnExit);
  box.periodic = readPeriodic(r);
  // A wall cannot cut a periodic direction: its normal must have no component along one.
  const auto walls = top.tables("walls");
  for (std::size_t i = 0; i < s.walls.size() && i < walls.size(); ++i) {
    const Vec3& nrm = s.walls[i].normal;
    const double c[3] = {nrm.x, nrm.y, nrm.z};
    for (std::size_t d = 0; d < 3; ++d) {
      if (!box.periodic[d] || c[d] == 0.0) continue;
      const toml::node* given = walls[i]->get("normal");
      fail(top.file(), given ? given->source() : walls[i]->source(),
           indexed("walls", i) + ".normal",
           std::string("a wall cannot cut the periodic axis ") + kAxisNames[d] +
               " of [domain] periodic",
           given ? render(*given) : "[1, 0, 0] (the default)",
           std::string("a normal with no ") + kAxisNames[d] +
               " component while that axis is periodic");
    }
  }
  s.domain = box;
  s.domainLine = r.fileLine();
  r.finish();
}

Scenario fromTable(const toml::table& root, const std::string& file) {
  Scenario s;
  s.fileName = file;
  Reader top(root, "", file);
  readScenario(top, s);
  readSpecies(top, s);
  const SpeciesIds ids = speciesIds(s);
  readSpeciesPairs(top, s, ids);
  readModel(top, s); // before particles: [thermal].temperature is the particles' default
  readParticles(top, s, ids);
  readCharge(top, s);
  readWalls(top, s, ids);
  readIntegrator(top, s);
  readNeighbors(top, s);
  readDomain(top, s);
  top.finish();
  return s;
}

// ------------------------------------------------------------------ overrides

bool isIndex(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

const char* const kKeyPathGrammar =
    "a key path of parts separated by '.', each a bare key [A-Za-z0-9_-]+ optionally followed "
    "by [index], or an index (digits): species[0].density or species.0.density "
    "(docs/scenario.md)";

/// Splits a --set key path into parts by the grammar of kKeyPathGrammar ("a.b[1].c",
/// "a.b.1.c"); parts of digits are array indices. The loose splitter before took
/// "species[0.density" and "species]0[.density" for species[0].density. `offset` is where the
/// path starts in the override (for the position a message names).
std::vector<std::string> splitPath(std::string_view path, std::size_t offset,
                                   const std::function<void(const std::string&)>& bad) {
  std::vector<std::string> seg;
  std::size_t i = 0;
  auto malformed = [&](const std::string& what) {
    bad("malformed key path at character " + std::to_string(offset + i + 1) + " (" + what + ")");
  };
  auto charAt = [&] {
    return i < path.size() ? "'" + echoed(path.substr(i, 1)) + "'" : std::string("the end");
  };
  for (;;) {
    const std::size_t b = i;
    while (i < path.size() && isBareKeyChar(path[i])) ++i;
    if (i == b) malformed(charAt() + " where a key or an index must start");
    seg.emplace_back(path.substr(b, i - b));
    if (i < path.size() && path[i] == '[') {
      const std::size_t d = ++i;
      while (i < path.size() && path[i] >= '0' && path[i] <= '9') ++i;
      if (i == d) malformed(charAt() + " where an index (digits) must follow '['");
      if (i == path.size() || path[i] != ']')
        malformed(charAt() + " where ']' must close the index");
      seg.emplace_back(path.substr(d, i - d));
      ++i;
    }
    if (seg.size() > kMaxKeyParts)
      bad("a key path of more than " + std::to_string(kMaxKeyParts) +
          " parts (a key or an index each)");
    if (i == path.size()) return seg;
    if (path[i] != '.') malformed(charAt() + " where '.' or the end must follow a part");
    ++i;
  }
}

/// A table an override creates: its source path is the override's, so a message about it
/// (an unknown key, say) names the --set, not the scenario file.
toml::table overrideTable(const std::string& source) {
  toml::table doc = toml::parse(std::string_view("[t]"), std::string_view(source));
  return std::move(*doc.get_as<toml::table>("t"));
}

void applyOverride(toml::table& root, const std::string& text) {
  const std::string source = overrideSource(text);
  auto badSet = [&](const std::string& problem, const std::string& accepted) {
    throw ScenarioError(source + ": " + problem + "; accepted: " + accepted);
  };
  const auto eq = text.find('=');
  if (eq == std::string::npos) badSet("no '=' (key without a value)", "key.path=value");
  // Blanks around the key are dropped (--set ' scenario.duration = 0.1 ').
  const std::string_view rawKey = std::string_view(text).substr(0, eq);
  const auto kb = rawKey.find_first_not_of(" \t");
  if (kb == std::string_view::npos) badSet("no key", "key.path=value");
  const std::string_view keyPath = rawKey.substr(kb, rawKey.find_last_not_of(" \t") + 1 - kb);
  const std::string valueText = text.substr(eq + 1);
  const auto seg =
      splitPath(keyPath, kb, [&](const std::string& problem) { badSet(problem, kKeyPathGrammar); });
  if (isIndex(seg.back()))
    badSet("the key path ends in an index", "a path that ends in a key: species[0].density");

  // The value as TOML; a bare word is a string (--set contact.friction=none). The value's
  // source path is the override's, so an error in it names the override, not the file.
  toml::table parsed;
  const std::string doc = "v = " + valueText;
  checkNesting(doc, source, true);
  bool ok = false;
  try {
    parsed = toml::parse(std::string_view(doc), std::string_view(source));
    ok = parsed.size() == 1 && parsed.contains("v");
  } catch (const toml::parse_error&) {
  }
  if (!ok) {
    std::string v = valueText;
    while (!v.empty() && (v.front() == ' ' || v.front() == '\t')) v.erase(v.begin());
    while (!v.empty() && (v.back() == ' ' || v.back() == '\t')) v.pop_back();
    if (v.empty()) badSet("no value", "key.path=value with a TOML value");
    const std::string quoted = "v = '" + v + "'";
    try {
      parsed = toml::parse(std::string_view(quoted), std::string_view(source));
    } catch (const toml::parse_error&) {
      badSet("value is not TOML", "a TOML value (number, string, boolean, array)");
    }
  }

  toml::node* cur = &root;
  for (std::size_t k = 0; k + 1 < seg.size(); ++k) {
    const std::string& s = seg[k];
    if (isIndex(s)) {
      auto a = cur->as_array();
      // from_chars, not std::stoul: an index beyond size_t made stoul throw
      // std::out_of_range, which the CLI reported as a numerical failure (exit 3).
      std::size_t i = 0;
      const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), i);
      const bool fits = ec == std::errc{} && end == s.data() + s.size();
      if (!a)
        badSet("index " + echoed(s) + " applied to a non-array",
               "an index into an array of tables");
      if (!fits || i >= a->size())
        badSet("index " + echoed(s) + " out of range",
               a->empty() ? std::string("none: the array is empty")
                          : "0 to " + std::to_string(a->size() - 1));
      cur = a->get(i);
    } else {
      auto t = cur->as_table();
      if (!t) badSet("'" + echoed(s) + "' is not in a table", "a path of tables");
      if (!t->contains(s)) {
        if (k + 1 < seg.size() && isIndex(seg[k + 1]))
          badSet("no array '" + echoed(s) + "'", "an existing array of tables");
        t->insert(s, overrideTable(source));
      }
      toml::node* next = t->get(s);
      // An array of tables addressed without an index: the only element if there is one.
      if (auto a = next->as_array(); a && !(k + 1 < seg.size() && isIndex(seg[k + 1]))) {
        if (a->size() != 1)
          badSet("'" + echoed(s) + "' has " + std::to_string(a->size()) + " entries",
                 "an index: " + echoed(s) + "[i]");
        next = a->get(0);
      }
      cur = next;
    }
  }
  auto t = cur->as_table();
  if (!t) badSet("parent of '" + echoed(seg.back()) + "' is not a table", "a path of tables");
  if (auto a = t->get_as<toml::array>(seg.back()); a && a->is_array_of_tables())
    badSet("cannot replace an array of tables", "a key inside one entry");
  parsed.get("v")->visit([&](auto& n) { t->insert_or_assign(seg.back(), std::move(n)); });
}

// ------------------------------------------------------------------ echo

/// Writes TOML by hand: sections in the documented order, numbers in the shortest form that
/// reads back to the same double.
struct TomlWriter {
  std::ostringstream out;

  static std::string num(double v) {
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    char buf[64];
    const auto res = std::to_chars(buf, buf + sizeof buf, v);
    std::string s(buf, res.ptr);
    if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
    return s;
  }
  static std::string quote(const std::string& v) { return quotedString(v); }
  void section(const char* header) { out << "\n" << header << "\n"; }
  void kv(const char* k, double v) { out << k << " = " << num(v) << "\n"; }
  void kv(const char* k, const std::string& v) { out << k << " = " << quote(v) << "\n"; }
  void kv(const char* k, const Vec3& v) {
    out << k << " = [" << num(v.x) << ", " << num(v.y) << ", " << num(v.z) << "]\n";
  }
  void kvInt(const char* k, std::int64_t v) { out << k << " = " << v << "\n"; }
  void kvBool(const char* k, bool v) { out << k << " = " << (v ? "true" : "false") << "\n"; }
};

} // namespace

Scenario parseScenario(std::string_view text, std::string_view fileName,
                       std::span<const std::string> overrides) {
  const std::string file(fileName);
  text = withoutBom(text); // toml++ skips one too; the line numbers stay the same
  checkNesting(text, file, false);
  toml::table root;
  try {
    root = toml::parse(text, fileName);
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    throw ScenarioError(file + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) +
                        ": TOML syntax error: " + std::string(e.description()));
  }
  for (const std::string& o : overrides) applyOverride(root, o);
  return fromTable(root, file);
}

Scenario loadScenario(const std::string& path, std::span<const std::string> overrides) {
  return parseScenario(readInputFile(path, "scenario file", kMaxScenarioBytes), path, overrides);
}

std::string resolvedToml(const Scenario& s) {
  TomlWriter w;
  w.out << "# Resolved scenario: every parameter as used, defaults filled in (docs/scenario.md).\n";
  w.section("[scenario]");
  w.kv("name", s.name);
  w.kv("duration", s.duration);
  w.kv("output_interval", s.outputInterval);
  w.kvInt("seed", static_cast<std::int64_t>(s.seed));
  for (const Species& sp : s.species) {
    w.section("[[species]]");
    w.kv("name", sp.name);
    w.kv("density", sp.density);
    w.kv("kp0", sp.kp0);
    w.kv("pp", sp.pp);
    w.kv("damping", sp.damping);
    w.kv("kf", sp.kf);
    w.kv("mu_s", sp.muS);
    w.kv("mu_d", sp.muD);
    w.kv("knb", sp.knb);
    w.kv("pb", sp.pb);
    w.kv("ktb", sp.ktb);
    w.kv("youngs", sp.youngs);
    w.kv("poisson", sp.poisson);
    w.kv("kt", sp.kt);
    w.kv("restitution", sp.restitution);
  }
  for (const SpeciesPairSpec& ps : s.speciesPairs) {
    w.section("[[species_pairs]]");
    w.out << "between = [" << TomlWriter::quote(ps.a) << ", " << TomlWriter::quote(ps.b) << "]\n";
    for (const PairKey& k : kPairKeys) w.kv(k.key, ps.params.*k.member);
  }
  w.section("[particles]");
  w.kvBool("allow_overlap", s.allowOverlap);
  if (!s.csvPath.empty()) w.kv("csv", s.csvPath);
  for (const RsaSource& r : s.rsa) {
    w.section("[[particles.rsa]]");
    w.kv("region", r.region);
    if (r.region == "cylinder") {
      w.kv("centre", r.centre);
      w.kv("radius", r.radius);
      w.kv("length", r.length);
    } else {
      w.kv("lo", r.lo);
      w.kv("hi", r.hi);
    }
    w.kvInt("max_attempts", static_cast<std::int64_t>(r.maxAttempts));
    w.kv("velocity", r.velocity);
    w.out << "members = [\n";
    for (const RsaMember& m : r.members)
      w.out << "  { species = " << TomlWriter::quote(m.species) << ", count = " << m.count
            << ", radius = " << TomlWriter::num(m.radius) << " },\n";
    w.out << "]\n";
  }
  for (const InlineParticle& p : s.inlineParticles) {
    w.section("[[particles.inline]]");
    w.kv("position", p.position);
    w.kv("velocity", p.velocity);
    w.kv("angular_velocity", p.angularVelocity);
    w.kv("radius", p.radius);
    w.kv("species", p.species);
    w.kvInt("sign", p.sign);
    w.kv("temperature", p.temperature);
  }
  w.section("[charge]");
  w.kv("rule", nameOf(kChargeRules, s.chargeRule));
  w.kv("qbar", s.qbar);
  for (const WallSpec& wl : s.walls) {
    w.section("[[walls]]");
    w.kv("point", wl.point);
    w.kv("normal", wl.normal);
    w.kv("species", wl.species);
    w.kv("temperature", wl.temperature);
  }
  const ForceModel& m = s.model;
  w.section("[contact]");
  w.kvBool("particle_contacts", m.contacts);
  w.kv("normal", nameOf(kNormalLaws, static_cast<int>(m.normal.index())));
  w.kv("dissipation", nameOf(kDissipation, m.dissipation.mode));
  w.kv("friction", nameOf(kFrictionLaws, static_cast<int>(m.friction.index())));
  if (const auto* mindlin = std::get_if<MindlinFriction>(&m.friction))
    w.kv("mindlin_damping", mindlin->dampingRatio);
  w.section("[bond]");
  w.kvBool("enabled", m.bond.enabled);
  w.kv("eps_crit", m.bond.epsCrit);
  w.section("[thermal]");
  w.kvBool("enabled", m.thermal.enabled);
  w.kv("a", m.thermal.a);
  w.kv("theta_star", m.thermal.thetaStar);
  w.kv("k_lim", m.thermal.kLim);
  w.kv("temperature", s.particleTemperature);
  const auto& nf = m.nearField;
  w.section("[near_field]");
  w.kvBool("enabled", nf.enabled);
  w.kv("basis", nameOf(kBases, nf.basis));
  w.kv("abar1", nf.abar1);
  w.kv("beta1", nf.beta1);
  w.kv("abar2", nf.abar2);
  w.kv("beta2", nf.beta2);
  if (nf.allPairs())
    w.kv("cutoff", std::string("all_pairs"));
  else
    w.kv("cutoff", nf.cutoff);
  w.kv("taper", nf.taper);
  w.kv("sum", nameOf(kNearFieldSums, nf.sum));
  w.kv("theta", nf.theta);
  const auto& lz = m.lorentz;
  w.section("[electric]");
  w.kv("E", lz.electric);
  w.kv("B", lz.magnetic);
  w.kv("region", nameOf(kFieldRegions, lz.region.kind));
  if (lz.region.kind == FieldRegion::Kind::HalfSpace) w.kv("x0", lz.region.offset);
  if (lz.region.kind == FieldRegion::Kind::Box) {
    w.kv("lo", lz.region.lo);
    w.kv("hi", lz.region.hi);
  }
  w.section("[drag]");
  w.kv("model", nameOf(kDragModels, m.drag.model));
  w.kv("rho_gas", m.drag.rhoGas);
  w.kv("mu_gas", m.drag.muGas);
  w.kv("gas_velocity", m.drag.gasVelocity);
  w.section("[gravity]");
  w.kv("g", m.gravity.g);
  w.section("[integrator]");
  if (s.implicit) {
    const auto& ip = s.implicitParams;
    const auto& c = ip.control;
    w.kv("scheme", std::string("implicit"));
    w.kv("phi", ip.phi);
    w.kv("ordering", nameOf(kOrderings, ip.ordering));
    w.kv("acceleration", nameOf(kAccelerations, ip.acceleration));
    w.kvInt("anderson_window", ip.anderson.window);
    w.kv("anderson_regularization", ip.anderson.regularization);
    w.kvBool("anderson_safeguard", ip.anderson.safeguard);
    w.kv("anderson_max_condition", ip.anderson.maxCondition);
    w.kv("predictor", nameOf(kPredictors, ip.predictor));
    w.kv("step_rule", nameOf(kStepRules, c.rule));
    w.kv("pi_integral", c.piIntegral);
    w.kv("pi_proportional", c.piProportional);
    w.kv("dt0", c.dtInitial);
    w.kv("dt_max", c.dtMax);
    w.kv("dt_min", c.dtMin);
    w.kv("tol", c.tol);
    w.kvInt("max_sweeps", c.maxSweeps);
    w.kv("order", c.order);
    w.kv("growth_cap", c.growthCap);
    w.kv("fallback_reduction", c.fallbackReduction);
    w.kv("max_restart_factor", c.maxRestartFactor);
  } else {
    w.kv("scheme", std::string("verlet"));
    w.kv("dt", s.verletDt);
  }
  w.section("[neighbors]");
  w.kv("method", nameOf(kNeighborMethods, s.neighbors.method));
  w.kv("skin", s.neighbors.skin);
  w.kvBool("half", s.model.contactPairs == PairEvaluation::Half);
  w.kvBool("half_near_field", s.model.nearFieldPairs == PairEvaluation::Half);
  if (s.domain) {
    w.section("[domain]");
    w.kv("lo", s.domain->lo);
    w.kv("hi", s.domain->hi);
    w.kv("on_exit", nameOf(kOnExit, s.domain->onExit));
    std::string axes;
    for (std::size_t d = 0; d < 3; ++d)
      if (s.domain->periodic[d])
        axes += (axes.empty() ? "\"" : ", \"") + std::string(kAxisNames[d]) + "\"";
    w.out << "periodic = [" << axes << "]\n";
  }
  return w.out.str();
}

// ------------------------------------------------------------------ build

namespace {

std::uint32_t speciesId(const Scenario& s, const SpeciesIds& ids, const std::string& name) {
  const auto it = ids.find(name);
  if (it == ids.end())
    throw ScenarioError(s.fileName + ": unknown species \"" + echoed(name) + "\"");
  return static_cast<std::uint32_t>(it->second);
}

} // namespace

namespace {

void readCsv(const Scenario& s, BuiltScenario& b) {
  std::string text;
  try {
    text = readInputFile(s.csvPath, "particles.csv", kMaxCsvBytes);
  } catch (const ScenarioError& e) {
    throw ScenarioError(s.fileName + ": " + e.what()); // which scenario named it
  }
  b.inputFiles.push_back(digestOf("particles.csv", s.csvPath, text));
  parseParticleCsv(text, s.csvPath, b.species, s.particleTemperature, b.particles);
}

/// Particles [previous end, end) came from source `label`.
struct SourceRange {
  std::size_t end;
  std::string label;
};

std::string sourceOf(const std::vector<SourceRange>& sources, std::size_t i) {
  std::size_t begin = 0;
  for (const SourceRange& r : sources) {
    if (i < r.end)
      return r.end - begin == 1 ? r.label : r.label + " particle " + std::to_string(i - begin);
    begin = r.end;
  }
  return "particle " + std::to_string(i);
}

/// Along a periodic axis every pair range plus the skin must fit in half the period (a pair
/// then has exactly one image within range, the minimum image): name the key to change here
/// rather than fail at the first list build.
void checkPeriodicRanges(const Scenario& s, const BuiltScenario& b) {
  const ParticleStore& p = b.particles;
  const PeriodicBox& box = b.neighbors.periodic;
  double rmin = std::numeric_limits<double>::infinity(), rmax = 0.0;
  for (double r : p.radii()) {
    rmin = std::min(rmin, r);
    rmax = std::max(rmax, r);
  }
  const double skin = s.neighbors.skin > 0.0 ? s.neighbors.skin : (p.size() > 0 ? 0.5 * rmin : 0.0);
  const std::string where = s.fileName +
                            (s.domainLine > 0 ? ":" + std::to_string(s.domainLine) : "") +
                            ": domain.periodic: ";
  auto num = [](double v) { return TomlWriter::num(v); };
  const NearFieldLaw& nf = b.model.nearField;
  if (nf.enabled && nf.allPairs())
    throw ScenarioError(where + "the near field over all pairs (near_field.cutoff = " +
                        "\"all_pairs\") has no minimum image in a periodic box; accepted: a " +
                        "finite near_field.cutoff of at most half the period minus the skin");
  for (int a = 0; a < 3; ++a) {
    if (!box.axes[static_cast<std::size_t>(a)]) continue;
    const double half = 0.5 * box.length(a);
    const std::string axis(1, "xyz"[a]);
    if (2.0 * rmax + skin > half)
      throw ScenarioError(where + "the contact range 2 R_max + skin = " + num(2.0 * rmax + skin) +
                          " m exceeds half the period along " + axis + " (" + num(half) +
                          " m); accepted: a box at least twice that range wide along " + axis);
    if (nf.enabled && nf.cutoff + skin > half)
      throw ScenarioError(where + "near_field.cutoff " + num(nf.cutoff) + " m plus the skin " +
                          num(skin) + " m exceeds half the period along " + axis + " (" +
                          num(half) + " m); accepted: near_field.cutoff <= " + num(half - skin) +
                          " m, or a wider box");
  }
}

/// Initial overlaps are almost always a mistake (two sources filling the same space, a CSV
/// in other units) and start the run with a violent, unphysical push; reject them unless
/// particles.allow_overlap says otherwise. The relative slack 1e-9 lets exactly touching
/// particles (lattices written with rounded coordinates) through.
void checkNoInitialOverlap(const Scenario& s, const BuiltScenario& b,
                           const std::vector<SourceRange>& sources) {
  constexpr double kSlack = 1e-9;
  const ParticleStore& p = b.particles;
  auto fmt = [](double v) { return detail::concat(v); };
  NeighborSettings periodicOnly;
  periodicOnly.periodic = b.neighbors.periodic; // overlaps across a periodic face count too
  NeighborList list(CutoffRule{1.0, 0.0}, periodicOnly);
  list.build(p);
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t k = 0; k < list.neighbors(i).size(); ++k) {
      const std::uint32_t j = list.neighbors(i)[k];
      if (j <= i) continue;
      const double sum = p.radius(i) + p.radius(j);
      const Vec3 rj = p.positions()[j] + list.partnerShift(list.entryBegin(i) + k);
      const double d = norm(rj - p.positions()[i]);
      if (d < sum * (1.0 - kSlack))
        throw ScenarioError(
            s.fileName + ": particles: " + sourceOf(sources, i) + " and " + sourceOf(sources, j) +
            " overlap by " + fmt(sum - d) + " m (centre distance " + fmt(d) + " m, radii sum " +
            fmt(sum) +
            " m); accepted: non-overlapping particles, or particles.allow_overlap = true");
    }
  for (std::size_t w = 0; w < s.walls.size(); ++w) {
    const Plane& pl = b.model.walls[w].plane;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double d = dot(p.positions()[i] - pl.point, pl.normal);
      if (d < p.radius(i) * (1.0 - kSlack))
        throw ScenarioError(s.fileName + ":" + std::to_string(s.walls[w].line) + ": walls[" +
                            std::to_string(w) + "]: " + sourceOf(sources, i) +
                            (d < 0 ? " lies behind the wall" : " overlaps the wall") +
                            " (signed centre distance " + fmt(d) + " m, radius " +
                            fmt(p.radius(i)) +
                            " m); accepted: particles on the wall's normal side, at least one "
                            "radius away, or particles.allow_overlap = true");
    }
  }
}

} // namespace

std::unique_ptr<Integrator> BuiltScenario::makeIntegrator() const {
  if (implicit) return std::make_unique<ImplicitStaggered>(implicitParams);
  return std::make_unique<VelocityVerlet>(verletDt);
}

BuiltScenario build(const Scenario& s) {
  BuiltScenario b;
  b.name = s.name;
  const SpeciesIds names = speciesIds(s);
  b.species.reserve(s.species.size());
  // parseScenario() checked these; a Scenario made in code may not have been.
  for (std::size_t k = 0; k < s.species.size(); ++k) try {
      b.species.add(s.species[k]);
    } catch (const InvalidArgument& e) {
      throw ScenarioError(s.fileName + ": species[" + std::to_string(k) + "]: " + e.what());
    }
  for (std::size_t k = 0; k < s.speciesPairs.size(); ++k) {
    const SpeciesPairSpec& ps = s.speciesPairs[k];
    b.species.setPair(speciesId(s, names, ps.a), speciesId(s, names, ps.b), ps.params);
  }
  b.model = s.model;
  b.model.walls.clear();
  for (const WallSpec& w : s.walls)
    b.model.walls.push_back(
        Wall{Plane{w.point, w.normal}, speciesId(s, names, w.species), w.temperature});
  b.neighbors = s.neighbors;
  if (s.domain && s.domain->anyPeriodic()) {
    b.neighbors.periodic.axes = s.domain->periodic;
    b.neighbors.periodic.lo = s.domain->lo;
    b.neighbors.periodic.hi = s.domain->hi;
  }
  b.implicit = s.implicit;
  b.implicitParams = s.implicitParams;
  b.verletDt = s.verletDt;
  b.duration = s.duration;
  b.outputInterval = s.outputInterval;

  std::vector<SourceRange> sources;
  for (std::size_t k = 0; k < s.rsa.size(); ++k) {
    const RsaSource& r = s.rsa[k];
    const std::string where =
        s.fileName + ":" + std::to_string(r.line) + ": particles.rsa[" + std::to_string(k) + "]: ";
    // Spheres of more volume than the region cannot all fit: say so before allocating and
    // packing (count may be 1e8 per member: that took minutes and gigabytes to fail).
    double memberVolume = 0.0;
    for (const RsaMember& m : r.members)
      memberVolume += static_cast<double>(m.count) * (4.0 / 3.0) * std::numbers::pi * m.radius *
                      m.radius * m.radius;
    const PackingRegion region = r.region == "cylinder"
                                     ? PackingRegion::cylinderX(r.centre, r.radius, r.length)
                                     : PackingRegion::box(0.5 * (r.lo + r.hi), r.hi - r.lo);
    const double regionVolume = region.volume();
    if (memberVolume > regionVolume)
      throw ScenarioError(where + "the members' spheres have a volume of " +
                          detail::concat(memberVolume) + " m^3, more than the region's " +
                          detail::concat(regionVolume) +
                          " m^3; accepted: spheres that fit (random packing reaches about "
                          "0.3 to 0.4 of the region's volume)");
    std::vector<double> radii;
    std::vector<std::uint32_t> ids;
    for (const RsaMember& m : r.members) {
      radii.insert(radii.end(), m.count, m.radius);
      ids.insert(ids.end(), m.count, speciesId(s, names, m.species));
    }
    RsaResult res;
    try {
      res = rsaPack(radii, region, RsaParams{s.seed + k, r.maxAttempts});
    } catch (const InvalidArgument& e) {
      throw ScenarioError(where + e.what());
    }
    b.rsaVolumeFractions.push_back(res.volumeFraction);
    sources.push_back(
        {b.particles.size() + radii.size(), "particles.rsa[" + std::to_string(k) + "]"});
    // The particles in member order: members[m] gave [memberBegin, memberBegin + count).
    std::size_t m = 0, memberBegin = 0;
    for (std::size_t i = 0; i < radii.size(); ++i) {
      while (i >= memberBegin + r.members[m].count) memberBegin += r.members[m++].count;
      ParticleSpec p;
      p.position = res.centres[i];
      p.velocity = r.velocity;
      p.radius = radii[i];
      p.species = ids[i];
      p.temperature = s.particleTemperature;
      try {
        b.particles.add(p, b.species);
      } catch (const InvalidArgument& e) {
        // A mass of 0 or inf from the density and the radius (density 5e-324, radius
        // 1e-300) named only "particle 0".
        const RsaMember& mem = r.members[m];
        throw ScenarioError(
            s.fileName + ":" + std::to_string(r.line) + ": particles.rsa[" + std::to_string(k) +
            "].members[" + std::to_string(m) + "]: species \"" + echoed(mem.species) +
            "\" (density " + detail::concat(b.species[p.species].density) + " kg/m^3), radius " +
            detail::concat(mem.radius) + " m: " + e.what() +
            "; accepted: a density and a radius whose sphere has a finite mass > 0");
      }
    }
  }
  if (!s.csvPath.empty()) {
    readCsv(s, b);
    sources.push_back({b.particles.size(), "particles.csv"});
  }
  for (std::size_t k = 0; k < s.inlineParticles.size(); ++k) {
    const InlineParticle& q = s.inlineParticles[k];
    ParticleSpec p;
    p.position = q.position;
    p.velocity = q.velocity;
    p.angularVelocity = q.angularVelocity;
    p.radius = q.radius;
    p.species = speciesId(s, names, q.species);
    p.sign = q.sign;
    p.temperature = q.temperature;
    try {
      b.particles.add(p, b.species);
    } catch (const InvalidArgument& e) {
      throw ScenarioError(s.fileName + ":" + std::to_string(q.line) + ": particles.inline[" +
                          std::to_string(k) + "]: " + e.what());
    }
    sources.push_back({b.particles.size(), "particles.inline[" + std::to_string(k) + "]"});
  }
  if (b.particles.size() == 0)
    throw ScenarioError(s.fileName + ": particles: the sources give no particle; accepted: at "
                                     "least one particle");
  try {
    assignCharges(b.particles, s.chargeRule, s.qbar);
  } catch (const InvalidArgument& e) {
    // qbar times a huge mass or area: not a finite charge.
    throw ScenarioError(s.fileName + (s.chargeLine > 0 ? ":" + std::to_string(s.chargeLine) : "") +
                        ": charge: qbar = " + detail::concat(s.qbar) + " (rule \"" +
                        nameOf(kChargeRules, s.chargeRule) + "\"): " + e.what() +
                        "; accepted: a qbar that gives every particle a finite charge");
  }
  try {
    validate(b.model, b.species.size());
  } catch (const InvalidArgument& e) {
    throw ScenarioError(s.fileName + ": walls: " + e.what());
  }
  if (b.neighbors.periodic.any()) checkPeriodicRanges(s, b);
  if (!s.allowOverlap) checkNoInitialOverlap(s, b, sources);
  b.domain = s.domain;
  if (b.domain)
    if (const auto i = firstOutside(b.particles, *b.domain)) {
      const Vec3 r = b.particles.position(*i);
      throw ScenarioError(s.fileName +
                          (s.domainLine > 0 ? ":" + std::to_string(s.domainLine) : "") +
                          ": domain: " + sourceOf(sources, *i) + " at (" + TomlWriter::num(r.x) +
                          ", " + TomlWriter::num(r.y) + ", " + TomlWriter::num(r.z) +
                          ") starts outside the domain; accepted: every particle centre in "
                          "[lo, hi]");
    }
  return b;
}

} // namespace electrodem::io
