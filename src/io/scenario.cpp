// Scenario files (TOML): parse, validate, derive, echo. Keys: docs/scenario.md.
#include "electrodem/io/scenario.hpp"
#include "electrodem/io/field_map.hpp"
#include "electrodem/io/output.hpp"
#include "electrodem/io/particle_csv.hpp"
#include "electrodem/io/resources.hpp"
#include "electrodem/io/stl.hpp"

#include "laws.hpp"
#include "schema_reader.hpp"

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

using namespace schema;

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

// ------------------------------------------------------------------ the schema

// The sections' keys, each declared once: read in this order, echoed in this order,
// documented in this order (docs/scenario.md's tables are generated from them). The laws
// and the per-species and per-pair parameters are in laws.cpp.

/// The accessor of a part of a Scenario: AT(model.bond.enabled).
#define AT(member)                                                                                 \
  [](Scenario & s) -> auto& {                                                                      \
    return s.member;                                                                               \
  }

const Names<ChargeRule> kChargeRules{{"per_particle", ChargeRule::PerParticle},
                                     {"per_unit_mass", ChargeRule::PerUnitMass},
                                     {"per_unit_area", ChargeRule::PerUnitArea}};
const Names<ChargeSpread> kChargeSpreads{{"normal", ChargeSpread::Normal},
                                         {"uniform", ChargeSpread::Uniform}};
const Names<NearFieldBasis> kBases{{"charge", NearFieldBasis::Charge},
                                   {"surface_area", NearFieldBasis::SurfaceArea},
                                   {"volume", NearFieldBasis::Volume},
                                   {"mass", NearFieldBasis::Mass}};
const Names<DragModel> kDragModels{
    {"chow", DragModel::Chow}, {"stokes", DragModel::Stokes}, {"none", DragModel::None}};
const Names<NeighborMethod> kNeighborMethods{{"cell_list", NeighborMethod::CellList},
                                             {"brute_force", NeighborMethod::BruteForce}};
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
const Names<OnExit> kOnExit{{"error", OnExit::Error}, {"remove", OnExit::Remove}};
const Names<FarRemoval> kFarRemovals{{"in_flight", FarRemoval::InFlight}, {"all", FarRemoval::All}};
constexpr const char* kAxisNames[3] = {"x", "y", "z"};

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

/// f echoed only when its value differs from the default T{} (a key added after runs whose
/// resolved file, and with it the resume's scenario hash, must not change).
template <class T>
Field<T> nonZeroEcho(Field<T> f) {
  f.write = [w = f.write](TomlWriter& tw, const T& t) {
    TomlWriter mine, def;
    w(mine, t);
    w(def, T{});
    if (mine.out.str() != def.out.str()) w(tw, t);
  };
  return f;
}

/// A check after the keys before it were read (no key of its own: not echoed, not listed).
template <class T>
Field<T> check(std::function<void(Reader&, T&)> f) {
  return {{}, std::move(f), [](TomlWriter&, const T&) {}, {}};
}

/// A direction read as a vector, made safe to normalise. One whose largest |component| lies
/// in [1e-150, 1e150] is returned as given: its norm is accurate, and the code using it
/// normalises it as before, bit for bit. A smaller or larger one is scaled by that component
/// and normalised here, since its squares underflow or overflow: [5e-324, 0, 0] had length
/// 0 (refused as "got 0" next to the value), [1e300, 1e300, 0] inf. Nothing when all are 0.
std::optional<Vec3> safeDirection(const Vec3& v) {
  const double big = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
  if (!(big > 0.0) || !std::isfinite(big)) return std::nullopt;
  if (big >= 1e-150 && big <= 1e150) return v;
  // Component by component: Vec3's operator/ multiplies by 1 / big, inf for big = 5e-324.
  const Vec3 scaled{v.x / big, v.y / big, v.z / big};
  const double length = norm(scaled); // in [1, sqrt(3)]
  return Vec3{scaled.x / length, scaled.y / length, scaled.z / length};
}

/// Checks that `key` (acc(t) gives it) is a direction (safeDirection) and makes it safe;
/// refused, naming the key and the value, when all its components are 0.
template <class T, class Acc>
Field<T> directionCheck(std::string key, Acc acc) {
  return check<T>([key = std::move(key), acc](Reader& r, T& t) {
    const std::optional<Vec3> d = safeDirection(acc(t));
    if (!d) r.bad(*r.get(key), key, "value out of range", "a direction: not all zero");
    acc(t) = *d;
  });
}

/// hi of a box: three numbers, each component above lo's (acc(t) gives lo and hi).
template <class T, class Lo, class Hi>
std::vector<Field<T>> boxCorners(Lo lo, Hi hi, const std::string& meaning) {
  return {
      vec<T>("lo", lo, {"m", meaning + ": the low corner"}, true),
      vec<T>("hi", hi, {"m", meaning + ": the high corner"}, true, "finite, each component > lo's"),
      check<T>([lo, hi](Reader& r, T& t) {
        const Vec3 l = lo(t), h = hi(t);
        if (!(h.x > l.x && h.y > l.y && h.z > l.z))
          r.bad(*r.get("hi"), "hi", "value out of range", "each component > lo's");
      })};
}

const std::string kNameRule = "1 to " + std::to_string(kMaxNameChars) +
                              " characters from A-Z a-z 0-9 _ - ., the first a letter or a "
                              "digit (the name is the output folder out/<name>)";

const std::vector<Field<Scenario>>& scenarioFields() {
  static const std::vector<Field<Scenario>> f{
      custom<Scenario>(
          {"name",
           "-",
           "*required*",
           kNameRule,
           "scenario name: the output folder is `out/<name>`",
           {}},
          [](Reader& r, Scenario& s) {
            // The CLI writes to out/<name>: "../../x", an absolute path, "..", "." or a NUL
            // (which cut the name) escaped out/ or named no folder of its own.
            s.name = r.string("name", std::nullopt, kNameRule);
            if (!isValidName(s.name)) r.bad(*r.get("name"), "name", "not a valid name", kNameRule);
          },
          [](TomlWriter& w, const Scenario& s) { w.kv("name", s.name); }),
      number<Scenario>("duration", AT(duration), positive, "finite and > 0 [s]",
                       {"s", "simulated end time"}),
      custom<Scenario>(
          {"output_interval",
           "s",
           "duration / 7 (the paper's frames at t = 0, 1/7, ..., 1)",
           "finite and > 0 [s], and duration / output_interval <= " + std::to_string(kMaxFrames),
           "time between output frames",
           {}},
          [](Reader& r, Scenario& s) {
            s.outputInterval =
                r.number("output_interval", s.duration / 7.0, positive,
                         "finite and > 0 [s] (default duration / 7: the paper's 8 frames)");
            // 1e-7 wrote 1e5 frames (or 1e7) without a word. The slack lets duration /
            // kMaxFrames itself through when the division rounds up.
            if (s.duration / s.outputInterval > static_cast<double>(kMaxFrames) * (1.0 + 1e-9))
              r.bad(*r.get("output_interval"), "output_interval",
                    "too many frames: duration " + detail::concat(s.duration) +
                        " s / output_interval " + detail::concat(s.outputInterval) +
                        " s = " + detail::concat(s.duration / s.outputInterval) + " intervals",
                    "at most " + std::to_string(kMaxFrames) +
                        " intervals (docs/scenario.md): an interval >= " +
                        detail::concat(s.duration / static_cast<double>(kMaxFrames)) + " s");
          },
          [](TomlWriter& w, const Scenario& s) { w.kv("output_interval", s.outputInterval); }),
      integer<Scenario>("seed", AT(seed), 0, std::numeric_limits<std::int64_t>::max(),
                        {"-", "RSA seed; `[[particles.rsa]]` number k uses seed + k"}),
  };
  return f;
}

const Field<Species>& speciesName() {
  static const Field<Species> f = string<Species>(
      "name", mem(&Species::name), {"-", "name that particles and walls refer to (unique)"}, true);
  return f;
}

const KeyDoc kBetweenDoc{"between",
                         "-",
                         "*required*",
                         "an array of two [[species]] names, e.g. [\"binder\", \"substrate\"]",
                         "the two species (either order; the same name twice for a self pair); "
                         "each pair at most once",
                         {}};

/// The path of key `k`, absolute (relative ones to the scenario file's folder).
std::string pathNextTo(Reader& r, const char* k, const char* accepted) {
  const std::filesystem::path p(r.string(k, std::nullopt, accepted));
  return p.is_absolute()
             ? p.string()
             : std::filesystem::absolute(std::filesystem::path(r.file()).parent_path() / p)
                   .lexically_normal()
                   .string();
}

const std::vector<Field<Scenario>>& particlesFields() {
  static const std::vector<Field<Scenario>> f{
      boolean<Scenario>("allow_overlap", AT(allowOverlap),
                        {"-", "accept initial overlaps (pre-compressed states)"}),
      custom<Scenario>(
          {"csv",
           "-",
           "none",
           "a path to a CSV file",
           "a particle CSV file (relative to the scenario's folder; echoed absolute)",
           {}},
          [](Reader& r, Scenario& s) {
            if (!r.has("csv")) return;
            // Made absolute here (relative to the scenario file's folder), so the resolved
            // scenario names the file that was used wherever the resolved copy is written.
            s.csvPath = pathNextTo(r, "csv", "a path to a CSV file");
          },
          [](TomlWriter& w, const Scenario& s) {
            if (!s.csvPath.empty()) w.kv("csv", s.csvPath);
          }),
  };
  return f;
}

std::vector<Option<RsaSource>> rsaRegions() {
  auto region = [](const char* name) {
    return [name](const RsaSource& r) { return r.region == name; };
  };
  return {
      {"cylinder",
       "axis along x",
       region("cylinder"),
       [](RsaSource& r) { r.region = "cylinder"; },
       {vec<RsaSource>("centre", mem(&RsaSource::centre), {"m", "cylinder centre"}),
        number<RsaSource>("radius", mem(&RsaSource::radius), positive, "finite and > 0 [m]",
                          {"m", "cylinder radius"}),
        number<RsaSource>("length", mem(&RsaSource::length), positive,
                          "finite and > 0 [m] (along x)", {"m", "cylinder length along x"})}},
      {"box", "", region("box"), [](RsaSource& r) { r.region = "box"; },
       boxCorners<RsaSource>(mem(&RsaSource::lo), mem(&RsaSource::hi), "box")},
  };
}

const std::vector<Field<RsaSource>>& rsaFields() {
  static const std::vector<Option<RsaSource>> regions = rsaRegions();
  static const std::vector<Field<RsaSource>> f{
      choice<RsaSource>("region", [](RsaSource& r) -> RsaSource& { return r; }, regions,
                        {"-", "packing region"}),
      integer<RsaSource>("max_attempts", mem(&RsaSource::maxAttempts), 1, 1000000000,
                         {"-", "random candidate positions tried per sphere"}),
      vec<RsaSource>("velocity", mem(&RsaSource::velocity),
                     {"m/s", "initial velocity of every particle of this source"}),
  };
  return f;
}

const KeyDoc kMembersDoc{"members",
                         "-",
                         "*required*, at least one",
                         "an array of tables {species, count, radius}, at least one",
                         "the spheres to place: `{ species, count, radius }` each (below)",
                         {}};

const std::vector<Field<RsaMember>>& memberFields() {
  static const std::vector<Field<RsaMember>> f{
      string<RsaMember>("species", mem(&RsaMember::species), {"-", "a `[[species]]` name"}, true),
      integer<RsaMember>("count", mem(&RsaMember::count), 0, 100000000, {"-", "number of spheres"},
                         true),
      number<RsaMember>("radius", mem(&RsaMember::radius), positive, "finite and > 0 [m]",
                        {"m", "their radius"}, true),
  };
  return f;
}

// ------------------------------------------------------------------ [[feed]]

/// A number array key of a feed (custom: arrays of numbers, of 3-vectors).
std::vector<double> numbersOf(Reader& r, std::string_view k, std::size_t minCount,
                              const std::string& accepted) {
  const toml::node* n = r.get(k);
  if (!n) r.missing(k, accepted);
  const auto a = n->as_array();
  if (!a) r.bad(*n, k, "wrong type (expected an array)", accepted);
  if (a->size() < minCount) r.bad(*n, k, "too few values", accepted);
  std::vector<double> out;
  for (std::size_t i = 0; i < a->size(); ++i)
    out.push_back(r.numberOf(*a->get(i), r.key(k) + "[" + std::to_string(i) + "]", positive,
                             "a finite number > 0"));
  return out;
}

std::string numbersText(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + TomlWriter::num(v[i]);
  return s + "]";
}

std::vector<Option<FeedSpec>> feedExits() {
  auto exit = [](const char* name) { return [name](const FeedSpec& f) { return f.exit == name; }; };
  const std::string sizeAcc = "an array of 2 numbers, each finite and > 0 [m]";
  return {
      {"disk",
       "a disk normal to `axis`",
       exit("disk"),
       [](FeedSpec& f) { f.exit = "disk"; },
       {number<FeedSpec>("radius", mem(&FeedSpec::radius), positive, "finite and > 0 [m]",
                         {"m", "the exit disk's radius"}, true)}},
      {"rectangle",
       "a rectangle normal to `axis`, sides along e1 (x projected onto the exit plane; y when "
       "the axis is along x) and e2 = axis x e1",
       exit("rectangle"),
       [](FeedSpec& f) { f.exit = "rectangle"; },
       {custom<FeedSpec>(
           {"size", "m", "*required*", sizeAcc, "the exit's side lengths along e1 and e2", {}},
           [sizeAcc](Reader& r, FeedSpec& f) {
             const std::vector<double> v = numbersOf(r, "size", 2, sizeAcc);
             if (v.size() != 2) r.bad(*r.get("size"), "size", "wrong length", sizeAcc);
             f.sizeA = v[0];
             f.sizeB = v[1];
           },
           [](TomlWriter& w, const FeedSpec& f) {
             w.out << "size = " << numbersText({f.sizeA, f.sizeB}) << "\n";
           })}},
  };
}

std::vector<Option<FeedSpec>> feedPaths() {
  auto path = [](const char* name) { return [name](const FeedSpec& f) { return f.path == name; }; };
  auto speed = [] {
    return number<FeedSpec>("path_speed", mem(&FeedSpec::pathSpeed), positive,
                            "finite and > 0 [m/s]", {"m/s", "the nozzle's speed along its path"},
                            true);
  };
  auto origin = [](const char* meaning) {
    return vec<FeedSpec>("origin", mem(&FeedSpec::origin), {"m", meaning}, true);
  };
  const std::string pointsAcc = "an array of at least 2 arrays of 3 finite numbers";
  const std::string speedsAcc = "an array of numbers, each finite and > 0, one per segment";
  return {
      {"fixed",
       "the nozzle stays at `position`",
       path("fixed"),
       [](FeedSpec& f) { f.path = "fixed"; },
       {vec<FeedSpec>("position", mem(&FeedSpec::position), {"m", "the nozzle's position"}, true)}},
      {"line",
       "from `origin` along `direction` at `path_speed`",
       path("line"),
       [](FeedSpec& f) { f.path = "line"; },
       {origin("the nozzle's position at t = 0"),
        vec<FeedSpec>("direction", mem(&FeedSpec::direction),
                      {"-", "the direction of travel (normalised)"}),
        directionCheck<FeedSpec>("direction", mem(&FeedSpec::direction)), speed()}},
      {"raster",
       "a serpentine of `passes` passes of length `width` along `direction`, each `pitch` "
       "after the last along `step`, at `path_speed`; at rest at its end",
       path("raster"),
       [](FeedSpec& f) { f.path = "raster"; },
       {origin("the first pass's start"),
        vec<FeedSpec>("direction", mem(&FeedSpec::direction),
                      {"-", "the pass direction u (normalised)"}),
        directionCheck<FeedSpec>("direction", mem(&FeedSpec::direction)),
        vec<FeedSpec>("step", mem(&FeedSpec::step),
                      {"-", "the step direction v between passes (its part along u removed)"}),
        number<FeedSpec>("width", mem(&FeedSpec::width), positive, "finite and > 0 [m]",
                         {"m", "the length of one pass"}, true),
        number<FeedSpec>("pitch", mem(&FeedSpec::pitch), positive, "finite and > 0 [m]",
                         {"m", "the distance between passes"}, true),
        integer<FeedSpec>("passes", mem(&FeedSpec::passes), 1, 100000, {"-", "the passes"}),
        speed()}},
      {"polyline",
       "through `points` with `speeds[k]` on segment k; at rest at its end",
       path("polyline"),
       [](FeedSpec& f) { f.path = "polyline"; },
       {custom<FeedSpec>(
            {"points", "m", "*required*", pointsAcc, "the corners of the path, in order", {}},
            [pointsAcc](Reader& r, FeedSpec& f) {
              const toml::node* n = r.get("points");
              if (!n) r.missing("points", pointsAcc);
              const auto a = n->as_array();
              if (!a || a->size() < 2) r.bad(*n, "points", "wrong type or length", pointsAcc);
              f.points.clear();
              for (std::size_t i = 0; i < a->size(); ++i) {
                const auto p = a->get(i)->as_array();
                if (!p || p->size() != 3)
                  r.bad(*a->get(i), "points", "wrong type (expected 3 numbers)", pointsAcc);
                double c[3];
                for (std::size_t d = 0; d < 3; ++d)
                  c[d] = r.numberOf(*p->get(d),
                                    r.key("points") + "[" + std::to_string(i) + "][" +
                                        std::to_string(d) + "]",
                                    finite, "a finite number");
                f.points.push_back({c[0], c[1], c[2]});
              }
            },
            [](TomlWriter& w, const FeedSpec& f) {
              w.out << "points = [";
              for (std::size_t i = 0; i < f.points.size(); ++i)
                w.out << (i ? ", " : "") << vecText(f.points[i]);
              w.out << "]\n";
            }),
        custom<FeedSpec>(
            {"speeds", "m/s", "*required*", speedsAcc, "the nozzle's speed on each segment", {}},
            [speedsAcc](Reader& r, FeedSpec& f) {
              f.speeds = numbersOf(r, "speeds", 1, speedsAcc);
              if (f.speeds.size() + 1 != f.points.size())
                r.bad(*r.get("speeds"), "speeds", "wrong length",
                      speedsAcc + " (" + std::to_string(f.points.size() - 1) + " here)");
            },
            [](TomlWriter& w, const FeedSpec& f) {
              w.out << "speeds = " << numbersText(f.speeds) << "\n";
            })}},
  };
}

const std::vector<Field<FeedSpec>>& feedFields() {
  static const std::vector<Option<FeedSpec>> exits = feedExits(), paths = feedPaths();
  const auto self = [](FeedSpec& f) -> FeedSpec& { return f; };
  static const std::vector<Field<FeedSpec>> f{
      choice<FeedSpec>("exit", self, exits, {"-", "the exit's shape"}),
      vec<FeedSpec>("axis", mem(&FeedSpec::axis),
                    {"-", "the exit velocity's mean direction (normalised; the exit is normal "
                          "to it)"},
                    false, "finite, not all 0"),
      directionCheck<FeedSpec>("axis", mem(&FeedSpec::axis)),
      number<FeedSpec>("speed", mem(&FeedSpec::speed), nonNegative, "finite and >= 0 [m/s]",
                       {"m/s", "the mean exit speed"}),
      numberIn<FeedSpec>(
          "speed_spread", mem(&FeedSpec::speedSpread),
          [](const FeedSpec& f, double v) { return std::isfinite(v) && v >= 0.0 && v <= f.speed; },
          "finite, >= 0 and <= speed [m/s]",
          {"m/s", "half-width of the uniform speed distribution: speed +- speed_spread"}),
      number<FeedSpec>(
          "cone_angle", mem(&FeedSpec::coneAngle),
          [](double v) { return std::isfinite(v) && v >= 0.0 && v <= 90.0; }, "in [0, 90] [deg]",
          {"deg", "half-angle of the velocity cone about the axis (uniform in solid angle)"}),
      boolean<FeedSpec>("add_nozzle_velocity", mem(&FeedSpec::addNozzleVelocity),
                        {"-", "add the nozzle's own velocity to the exit velocity"}),
      number<FeedSpec>("start", mem(&FeedSpec::start), nonNegative, "finite and >= 0 [s]",
                       {"s", "the feed opens"}),
      numberIn<FeedSpec>("stop", mem(&FeedSpec::stop),
                         [](const FeedSpec& f, double v) { return !std::isnan(v) && v >= f.start; },
                         ">= start [s] (inf: never)", {"s", "the feed closes"}),
      integer<FeedSpec>("max_attempts", mem(&FeedSpec::maxAttempts), 1, 1000000,
                        {"-", "draws per particle before it counts as a shortfall"}),
      choice<FeedSpec>("path", self, paths, {"-", "the nozzle's path"}),
  };
  return f;
}

const KeyDoc kFeedMembersDoc{
    "members",
    "-",
    "*required*, at least one",
    "an array of tables {species, radius, count_rate or mass_rate, sign}, at least one",
    "the particles fed: `{ species, radius, count_rate | mass_rate, sign }` each (below)",
    {}};

const std::vector<Field<FeedMemberSpec>>& feedMemberFields() {
  static const std::vector<Field<FeedMemberSpec>> f{
      string<FeedMemberSpec>("species", mem(&FeedMemberSpec::species),
                             {"-", "a `[[species]]` name"}, true),
      number<FeedMemberSpec>("radius", mem(&FeedMemberSpec::radius), positive, "finite and > 0 [m]",
                             {"m", "their radius"}, true),
      custom<FeedMemberSpec>(
          {"count_rate",
           "1/s",
           "*one of count_rate, mass_rate*",
           "finite and >= 0 [1/s]",
           "particles per second",
           {}},
          [](Reader& r, FeedMemberSpec& m) {
            const bool count = r.has("count_rate"), mass = r.has("mass_rate");
            const std::string one = "exactly one of count_rate [1/s] and mass_rate [kg/s]";
            if (count && mass)
              r.bad(*r.get("mass_rate"), "mass_rate", "given with count_rate", one);
            if (!count && !mass) r.missing("count_rate", one);
            m.byMass = mass;
            if (count)
              m.countRate =
                  r.number("count_rate", std::nullopt, nonNegative, "finite and >= 0 [1/s]");
            else
              m.massRate =
                  r.number("mass_rate", std::nullopt, nonNegative, "finite and >= 0 [kg/s]");
          },
          [](TomlWriter& w, const FeedMemberSpec& m) {
            if (m.byMass)
              w.kv("mass_rate", m.massRate);
            else
              w.kv("count_rate", m.countRate);
          }),
      custom<FeedMemberSpec>(
          {"mass_rate",
           "kg/s",
           "*one of count_rate, mass_rate*",
           "finite and >= 0 [kg/s]",
           "mass per second (count rate = mass_rate / (rho 4/3 pi R^3))",
           {}},
          [](Reader&, FeedMemberSpec&) {}, [](TomlWriter&, const FeedMemberSpec&) {}),
      custom<FeedMemberSpec>(
          {"sign", "-", "1", "+1 or -1", "sign c_i of the near-field law (2.15)", {}},
          [](Reader& r, FeedMemberSpec& m) {
            m.sign = static_cast<int>(r.integer("sign", m.sign, -1, 1));
            if (m.sign == 0) r.bad(*r.get("sign"), "sign", "value out of range", "+1 or -1");
          },
          [](TomlWriter& w, const FeedMemberSpec& m) { w.kvInt("sign", m.sign); }),
  };
  return f;
}

const std::vector<Field<InlineParticle>>& inlineFields() {
  static const std::vector<Field<InlineParticle>> f{
      vec<InlineParticle>("position", mem(&InlineParticle::position), {"m", "centre"}, true),
      vec<InlineParticle>("velocity", mem(&InlineParticle::velocity), {"m/s", "velocity"}),
      vec<InlineParticle>("angular_velocity", mem(&InlineParticle::angularVelocity),
                          {"rad/s", "spin"}),
      number<InlineParticle>("radius", mem(&InlineParticle::radius), positive, "finite and > 0 [m]",
                             {"m", "radius"}, true),
      string<InlineParticle>("species", mem(&InlineParticle::species),
                             {"-", "species name (a `[[species]]` name)"}, true),
      custom<InlineParticle>(
          {"sign", "-", "1", "+1 or -1", "sign c_i of the near-field law (2.15)", {}},
          [](Reader& r, InlineParticle& p) {
            p.sign = static_cast<int>(r.integer("sign", p.sign, -1, 1));
            if (p.sign == 0) r.bad(*r.get("sign"), "sign", "value out of range", "+1 or -1");
          },
          [](TomlWriter& w, const InlineParticle& p) { w.kvInt("sign", p.sign); }),
      number<InlineParticle>("temperature", mem(&InlineParticle::temperature), positive,
                             "finite and > 0 [K]", {"K", "Θ_i", "`[thermal].temperature`"}),
  };
  return f;
}

const std::vector<Field<Scenario>>& chargeFields() {
  static const std::vector<Field<Scenario>> f{
      named<Scenario>("rule", AT(chargeRule), kChargeRules,
                      {"-", "q_i = qbar (`per_particle`), qbar m_i (`per_unit_mass`), qbar "
                            "4πR_i² (`per_unit_area`, the paper's label)"}),
      number<Scenario>("qbar", AT(qbar), finite, "finite [C, C/kg or C/m^2 by rule]",
                       {"C, C/kg or C/m²", "charge density"}),
      // Echoed only when given (not 0): the resolved file of a run without a spread, and the
      // resume's scenario hash, stay what they were.
      nonZeroEcho(number<Scenario>(
          "spread", AT(chargeSpread), nonNegative, "finite and >= 0 (relative)",
          {"-", "every species' default charge spread s: q = q0 (1 + s ξ), ξ standard normal "
                "(`normal`: s is the relative standard deviation) or uniform on [-1, 1) "
                "(`uniform`: s is the relative half-width); 0: q = q0 exactly "
                "(docs/fields.md)"})),
      nonZeroEcho(named<Scenario>("spread_kind", AT(chargeSpreadKind), kChargeSpreads,
                                  {"-", "the distribution of ξ (see `spread`)"})),
  };
  return f;
}

/// An optional override of a [charge] key (unset: [charge]'s), echoed only when given.
template <class T, class E>
Field<T> optionalNamed(std::string key, std::optional<E> T::*m, const Names<E>& names,
                       std::string fallback, std::string meaning) {
  std::vector<std::string> list;
  for (const auto& [n, e] : names) list.emplace_back(n);
  return custom<T>(
      {key, "-", "`" + fallback + "`", quotedList(list), meaning, {}},
      [key, m, &names](Reader& r, T& t) {
        if (r.has(key)) t.*m = r.choice(key, E{}, names);
      },
      [key, m, &names](TomlWriter& w, const T& t) {
        if (t.*m) w.kv(key.c_str(), nameOf(names, *(t.*m)));
      });
}
template <class T>
Field<T> optionalNumber(std::string key, std::optional<double> T::*m, Reader::Check ok,
                        std::string accepted, std::string unit, std::string fallback,
                        std::string meaning) {
  return custom<T>(
      {key, unit, "`" + fallback + "`", accepted, meaning, {}},
      [key, m, ok, accepted](Reader& r, T& t) {
        if (r.has(key)) t.*m = r.number(key, std::nullopt, ok, accepted);
      },
      [key, m](TomlWriter& w, const T& t) {
        if (t.*m) w.kv(key.c_str(), *(t.*m));
      });
}

/// A [[species]] table's charge keys: each overrides [charge]'s for that species' particles
/// (binder and functionalizing particles charge differently); echoed only when given.
const std::vector<Field<SpeciesChargeSpec>>& speciesChargeFields() {
  using C = SpeciesChargeSpec;
  static const std::vector<Field<C>> f{
      optionalNamed<C>("charge_rule", &C::rule, kChargeRules, "[charge].rule",
                       "this species' charge rule (as `[charge].rule`)"),
      optionalNumber<C>("qbar", &C::qbar, finite, "finite [C, C/kg or C/m^2 by rule]",
                        "C, C/kg or C/m²", "[charge].qbar",
                        "this species' charge density (as `[charge].qbar`)"),
      optionalNumber<C>("charge_spread", &C::spread, nonNegative, "finite and >= 0 (relative)", "-",
                        "[charge].spread", "this species' charge spread (as `[charge].spread`)"),
      optionalNamed<C>("charge_spread_kind", &C::kind, kChargeSpreads, "[charge].spread_kind",
                       "this species' spread distribution (as `[charge].spread_kind`)"),
  };
  return f;
}

std::vector<Field<WallSpec>> planeKeys();

// [[walls]] shape (docs/substrates.md): the plane's keys, a box's corners, a mesh's STL file.
std::vector<Option<WallSpec>> wallShapes() {
  auto is = [](WallShape k) { return [k](const WallSpec& w) { return w.shape == k; }; };
  auto pick = [](WallShape k) { return [k](WallSpec& w) { w.shape = k; }; };
  return {
      {"plane", "the infinite plane through `point` with `normal`", is(WallShape::Plane),
       pick(WallShape::Plane), planeKeys()},
      {"box",
       "the solid axis-aligned box [`lo`, `hi`] (a raised pad, a step); a sphere whose centre "
       "is inside is pushed out through the nearest face",
       is(WallShape::Box),
       pick(WallShape::Box),
       {vec<WallSpec>("lo", mem(&WallSpec::lo), {"m", "the box's low corner"}),
        vec<WallSpec>("hi", mem(&WallSpec::hi), {"m", "the box's high corner"}, false,
                      "finite, each component > lo's"),
        check<WallSpec>([](Reader& r, WallSpec& w) {
          if (w.hi.x > w.lo.x && w.hi.y > w.lo.y && w.hi.z > w.lo.z) return;
          const char* key = r.has("hi") ? "hi" : "lo"; // the one given (the defaults agree)
          r.bad(*r.get(key), key, "value out of range", "hi's components > lo's");
        })}},
      {"mesh",
       "the two-sided triangle surface of the STL file `file` (ASCII or binary), each vertex "
       "placed at `scale` × v + `translate`",
       is(WallShape::Mesh),
       pick(WallShape::Mesh),
       {custom<WallSpec>(
            {"file",
             "-",
             "none",
             "a path to an STL file",
             "the STL file (relative to the scenario's folder; echoed absolute)",
             {}},
            [](Reader& r, WallSpec& w) {
              if (!r.has("file")) r.missing("file", "a path to an STL file");
              // Absolute, as particles.csv: the resolved copy names the file that was used.
              w.meshPath = pathNextTo(r, "file", "a path to an STL file");
            },
            [](TomlWriter& tw, const WallSpec& w) { tw.kv("file", w.meshPath); }),
        number<WallSpec>(
            "scale", mem(&WallSpec::scale), positive, "finite and > 0",
            {"m per file unit", "the STL's length unit in metres (1e-3: millimetres)"}),
        vec<WallSpec>("translate", mem(&WallSpec::translate),
                      {"m", "shift of the scaled vertices"})}},
  };
}

/// The shape choice. A plane is echoed without `shape`, as before shapes existed: the
/// resolved file of plane walls, and with it the scenario hash a resume compares
/// (docs/checkpoint.md), stay those of earlier versions.
Field<WallSpec> shapeField(const std::vector<Option<WallSpec>>& shapes) {
  Field<WallSpec> f = choice<WallSpec>("shape", [](WallSpec& w) -> WallSpec& { return w; }, shapes,
                                       {"-", "the wall's shape"});
  f.write = [write = f.write, &shapes](TomlWriter& w, const WallSpec& s) {
    if (s.shape != WallShape::Plane) return write(w, s);
    for (const Field<WallSpec>& k : shapes[0].keys) k.write(w, s); // the plane's keys
  };
  return f;
}

const std::vector<Field<WallSpec>>& wallFields() {
  static const std::vector<Option<WallSpec>> shapes = wallShapes();
  static const std::vector<Field<WallSpec>> f{
      shapeField(shapes),
      string<WallSpec>("species", mem(&WallSpec::species),
                       {"-", "the wall's species (its stiffness, friction, ...)"}, true),
      number<WallSpec>("temperature", mem(&WallSpec::temperature), positive, "finite and > 0 [K]",
                       {"K", "wall temperature (thermal softening)"}),
  };
  return f;
}

std::vector<Field<WallSpec>> planeKeys() {
  return {
      vec<WallSpec>("point", mem(&WallSpec::point), {"m", "a point on the plane"}),
      custom<WallSpec>(
          {"normal",
           "-",
           vecText(WallSpec{}.normal),
           "an array of 3 numbers, finite and not zero (normalized on use)",
           "normal pointing into the domain (normalized on reading, scaled by its largest "
           "component first, so `[1e300, 1e300, 0]` and `[1e-160, 0, 0]` work; a unit normal is "
           "kept bit for bit)",
           {}},
          [](Reader& r, WallSpec& w) {
            w.normal = r.vec("normal", w.normal, "finite and not zero (normalized on use)");
            // Scaled by its largest |component| first: norm() of [1e300, 1e300, 0]
            // overflowed (the normal became 0, refused) and of [1e-160, 0, 0] underflowed
            // (1.0000055664551362).
            const double big =
                std::max({std::abs(w.normal.x), std::abs(w.normal.y), std::abs(w.normal.z)});
            if (big == 0.0)
              r.bad(*r.get("normal"), "normal", "value out of range",
                    "3 finite numbers, not all zero");
            // Divided component by component: Vec3's operator/ multiplies by 1 / big, which
            // is inf for big = 5e-324.
            const Vec3 scaled{w.normal.x / big, w.normal.y / big, w.normal.z / big};
            const double length = norm(scaled); // in [1, sqrt(3)]
            // Normalized once: a normal already of unit length (a resolved file) is kept bit
            // for bit.
            if (std::abs(length * big - 1.0) > 1e-12)
              w.normal = Vec3{scaled.x / length, scaled.y / length, scaled.z / length};
          },
          [](TomlWriter& w, const WallSpec& s) { w.kv("normal", s.normal); }),
  };
}

std::vector<Field<Scenario>> contactSection() {
  std::vector<Field<Scenario>> f;
  for (const Field<ForceModel>& k : contactFields()) f.push_back(project<Scenario>(k, AT(model)));
  return f;
}

const std::vector<Field<Scenario>>& bondFields() {
  static const std::vector<Field<Scenario>> f{
      boolean<Scenario>("enabled", AT(model.bond.enabled), {"-", "bonding on/off"}),
      number<Scenario>("eps_crit", AT(model.bond.epsCrit), nonNegative, "finite and >= 0",
                       {"-", "critical strain ε above which a bond forms (illegible in the "
                             "scan)"}),
  };
  return f;
}

const std::vector<Field<Scenario>>& thermalFields() {
  static const std::vector<Field<Scenario>> f{
      boolean<Scenario>("enabled", AT(model.thermal.enabled),
                        {"-", "thermal softening K_p = max(K_p0 exp(-a(Θ/Θ*-1)), K_lim)"}),
      number<Scenario>("a", AT(model.thermal.a), finite, "finite", {"-", "softening rate"}),
      number<Scenario>("theta_star", AT(model.thermal.thetaStar), positive, "finite and > 0 [K]",
                       {"K", "reference temperature Θ*"}),
      number<Scenario>("k_lim", AT(model.thermal.kLim), nonNegative, "finite and >= 0 [N/m^2]",
                       {"N/m²", "stiffness floor K_lim (printed \"10%\")"}),
      number<Scenario>("temperature", AT(particleTemperature), positive, "finite and > 0 [K]",
                       {"K", "the particles' temperature Θ (fixed field)"}),
  };
  return f;
}

const std::vector<Field<Scenario>>& nearFieldFields() {
  static const std::string cutoffAcc = "a centre distance > 0 [m] or \"all_pairs\"";
  static const std::vector<Field<Scenario>> f{
      boolean<Scenario>("enabled", AT(model.nearField.enabled),
                        {"-", "near-field interaction on/off"}),
      named<Scenario>("basis", AT(model.nearField.basis), kBases,
                      {"-", "s_i in α = abar s_i s_j c_i c_j: q_i, 4πR_i², volume, m_i"}),
      number<Scenario>("abar1", AT(model.nearField.abar1), finite, "finite",
                       {"depends on basis", "attraction coefficient"}),
      number<Scenario>("beta1", AT(model.nearField.beta1), positive, "finite and > 0",
                       {"-", "attraction exponent"}),
      number<Scenario>("abar2", AT(model.nearField.abar2), finite, "finite",
                       {"depends on basis", "repulsion coefficient"}),
      number<Scenario>("beta2", AT(model.nearField.beta2), positive, "finite and > 0",
                       {"-", "repulsion exponent"}),
      custom<Scenario>(
          {"cutoff",
           "m",
           TomlWriter::num(NearFieldLaw{}.cutoff),
           cutoffAcc,
           "radius of influence (a centre distance), or all pairs (the paper gives none; the "
           "default is calibrated against its figures in docs/calibration.md)",
           {}},
          [](Reader& r, Scenario& s) {
            auto& nf = s.model.nearField;
            if (const toml::node* n = r.get("cutoff")) {
              if (auto str = n->as_string()) {
                if (str->get() != "all_pairs") r.bad(*n, "cutoff", "unknown value", cutoffAcc);
                nf.cutoff = kInf;
              } else {
                nf.cutoff = r.numberOf(*n, r.key("cutoff"), positive, cutoffAcc);
              }
            }
          },
          [](TomlWriter& w, const Scenario& s) {
            const auto& nf = s.model.nearField;
            if (nf.allPairs())
              w.kv("cutoff", std::string("all_pairs"));
            else
              w.kv("cutoff", nf.cutoff);
          }),
      number<Scenario>(
          "taper", AT(model.nearField.taper), [](double v) { return v >= 0.0 && v <= 1.0; },
          "in [0, 1] (fraction of the cut-off; 0 = sharp)",
          {"-", "smooth switch-off over this outer fraction of the cut-off (0 = sharp; the "
                "default is not the paper's: it cuts restarts, BENCHMARKS.md)"}),
      named<Scenario>("sum", AT(model.nearField.sum), kNearFieldSums,
                      {"-", "how the all-pairs sum is evaluated: `direct` (every pair, exact, "
                            "O(N²)) or `tree` (Barnes-Hut octree, O(N log N), only with cutoff "
                            "= \"all_pairs\": a distant group acts through its moments (total "
                            "measure, dipole, quadrupole) about its centre; error ~ theta³)"}),
      check<Scenario>([](Reader& r, Scenario& s) {
        const auto& nf = s.model.nearField;
        if (nf.sum == NearFieldSum::Tree && !nf.allPairs())
          r.bad(*r.get("sum"), "sum", "the tree sums all pairs, but a cut-off is set",
                "\"tree\" with cutoff = \"all_pairs\", or \"direct\"");
      }),
      number<Scenario>(
          "theta", AT(model.nearField.theta), [](double v) { return v >= 0.0 && v <= 1.0; },
          "in [0, 1] (Barnes-Hut opening angle; 0 = exact)",
          {"-", "opening angle of the tree: a group of edge h at distance D is used when h/D < "
                "theta; 0 = exact. BENCHMARKS.md gives the force error against the direct "
                "sum"}),
  };
  return f;
}

std::vector<Option<FieldRegion>> fieldRegions() {
  using K = FieldRegion::Kind;
  auto is = [](K k) { return [k](const FieldRegion& r) { return r.kind == k; }; };
  // below_x is the half-space of normal +x (its echo stays "below_x"); any other normal is a
  // half_space.
  auto belowX = [](const FieldRegion& r) {
    return r.kind == K::HalfSpace && r.normal == Vec3{1.0, 0.0, 0.0};
  };
  return {
      {"everywhere",
       "",
       is(K::Everywhere),
       [](FieldRegion& r) { r = FieldRegion::everywhere(); },
       {}},
      {"below_x",
       "where x < x0",
       belowX,
       [](FieldRegion& r) { r = FieldRegion::belowX(0.0); },
       {number<FieldRegion>("x0", mem(&FieldRegion::offset), finite, "finite [m]",
                            {"m", "fields act where x < x0"}, true)}},
      {"half_space",
       "where n·r < offset, n = normal/|normal|",
       [belowX](const FieldRegion& r) { return r.kind == K::HalfSpace && !belowX(r); },
       [](FieldRegion& r) {
         r = FieldRegion::halfSpace({0.0, 0.0, 0.0}, 0.0);
       },
       {vec<FieldRegion>("normal", mem(&FieldRegion::normal),
                         {"-", "the half-space's outward normal (normalised on reading)"}, true,
                         "finite, not all zero"),
        number<FieldRegion>("offset", mem(&FieldRegion::offset), finite, "finite [m]",
                            {"m", "fields act where n·r < offset (n the unit normal)"}),
        directionCheck<FieldRegion>("normal", mem(&FieldRegion::normal)),
        check<FieldRegion>(
            [](Reader&, FieldRegion& f) { f.normal = (1.0 / norm(f.normal)) * f.normal; })}},
      {"box", "where lo ≤ r < hi", is(K::Box), [](FieldRegion& r) { r = FieldRegion::box({}, {}); },
       boxCorners<FieldRegion>(mem(&FieldRegion::lo), mem(&FieldRegion::hi),
                               "fields act where "
                               "lo ≤ r < hi")},
  };
}

/// A region as an inline table, `{ kind = "box", lo = [...], hi = [...] }`: the echo of
/// E_region and B_region when the two differ.
std::string inlineRegion(const Field<FieldRegion>& kind, const FieldRegion& region) {
  TomlWriter tw;
  kind.write(tw, region);
  std::string out = "{ ", line;
  std::istringstream lines(tw.out.str());
  for (bool first = true; std::getline(lines, line); first = false)
    out += (first ? "" : ", ") + line;
  return out + " }";
}

const Field<FieldRegion>& regionKind() {
  static const std::vector<Option<FieldRegion>> regions = fieldRegions();
  static const Field<FieldRegion> f = choice<FieldRegion>(
      "kind", [](FieldRegion& r) -> FieldRegion& { return r; }, regions, {"-", "region kind"});
  return f;
}

/// E_region or B_region: a table { kind = ..., the kind's keys } for one field alone; given
/// with `region` it is refused (region already sets both).
Field<Scenario> fieldRegion(const char* key, FieldRegion LorentzLaw::*member, const char* what) {
  return custom<Scenario>(
      {key,
       "-",
       "`region`",
       "a table { kind = \"everywhere\" | \"below_x\" | \"half_space\" | \"box\", and that "
       "kind's keys as under `region` }",
       std::string("where ") + what + " acts, if not where `region` says (docs/fields.md)",
       {}},
      [key, member](Reader& r, Scenario& s) {
        if (!r.has(key)) return;
        const toml::node* n = r.get(key);
        if (r.has("region"))
          r.bad(*n, key, "given together with region (which sets the region of E and B both)",
                "either region, or E_region and/or B_region");
        Reader sub(r.table(key), r.key(key), r);
        LorentzLaw& l = s.model.lorentz;
        regionKind().read(sub, l.*member);
        sub.finish();
        l.setRegions(l.electricRegion, l.magneticRegion);
      },
      [](TomlWriter&, const Scenario&) {}); // echoed by `region`
}

/// A field map's keys (E_map... or B_map...): echoed only when the map is given, so that the
/// resolved file (and the resume's scenario hash) of a run without maps is what it was.
std::vector<Field<Scenario>> mapKeys(const std::string& p, FieldMapSpec Scenario::*spec,
                                     const char* field, const char* unit) {
  static const Names<FieldMap::Outside> outside{{"zero", FieldMap::Outside::Zero},
                                                {"clamp", FieldMap::Outside::Clamp}};
  auto acc = [spec](Scenario& s) -> FieldMapSpec& { return s.*spec; };
  auto withMap = [spec](Field<Scenario> f) {
    f.write = [w = f.write, spec](TomlWriter& tw, const Scenario& s) {
      if (!(s.*spec).path.empty()) w(tw, s);
    };
    return f;
  };
  const std::string mapKey = p + "_map";
  std::vector<Field<Scenario>> f{
      custom<Scenario>(
          {mapKey,
           "-",
           "none",
           "a path to a .vti or .csv file",
           std::string("a field map of ") + field +
               " (VTK ImageData or CSV, docs/fields.md), trilinearly interpolated and added to `" +
               p + "` inside its region (relative to the scenario's folder; echoed absolute)",
           {}},
          [mapKey, acc](Reader& r, Scenario& s) {
            if (!r.has(mapKey)) return;
            acc(s).path = pathNextTo(r, mapKey.c_str(), "a path to a .vti or .csv file");
            acc(s).line = r.fileLine();
          },
          [mapKey, spec](TomlWriter& tw, const Scenario& s) {
            if (!(s.*spec).path.empty()) tw.kv(mapKey.c_str(), (s.*spec).path);
          }),
      withMap(number<Scenario>(
          mapKey + "_scale", [acc](Scenario& s) -> double& { return acc(s).scale; }, finite,
          "finite",
          {"-", std::string("multiplies every value of ") + mapKey + " (values in " + unit + ")"})),
      withMap(custom<Scenario>(
          {mapKey + "_array",
           "-",
           "the only one",
           "a non-empty string",
           "the .vti PointData array to read (needed when the file has several 3-component "
           "arrays)",
           {}},
          [k = mapKey + "_array", acc](Reader& r, Scenario& s) {
            if (r.has(k)) acc(s).array = r.string(k, std::nullopt);
          },
          [k = mapKey + "_array", spec](TomlWriter& tw, const Scenario& s) {
            if (!(s.*spec).array.empty()) tw.kv(k.c_str(), (s.*spec).array);
          })),
      withMap(named<Scenario>(
          mapKey + "_outside", [acc](Scenario& s) -> FieldMap::Outside& { return acc(s).outside; },
          outside,
          {"-", "the map's value outside its grid: `zero` (no field) or `clamp` (the nearest "
                "boundary value, each coordinate clamped into the grid)"})),
      check<Scenario>([mapKey, acc](Reader& r, Scenario& s) {
        if (!acc(s).path.empty()) return;
        for (const char* tail : {"_scale", "_array", "_outside"})
          if (r.has(mapKey + tail))
            r.bad(*r.get(mapKey + tail), mapKey + tail, "given without " + mapKey,
                  "this key only with " + mapKey + " = \"<file>\"");
      }),
  };
  return f;
}

const std::vector<Field<Scenario>>& electricFields() {
  static const std::vector<Option<FieldRegion>> regions = fieldRegions();
  static const std::vector<Field<Scenario>> f = [] {
    Field<Scenario> region = choice<Scenario>(
        "region", AT(model.lorentz.electricRegion), regions,
        {"-", "where the fields act (tested at the particle centre): E and B both, unless "
              "E_region or B_region is given"});
    // region sets both fields' region; the echo writes it while the two agree (all runs of
    // before E_region and B_region: their resolved file is unchanged), else the two tables.
    region.read = [read = region.read](Reader& r, Scenario& s) {
      read(r, s);
      s.model.lorentz.setRegion(s.model.lorentz.electricRegion);
    };
    region.write = [write = region.write](TomlWriter& tw, const Scenario& s) {
      const LorentzLaw& l = s.model.lorentz;
      if (!l.separateRegions) return write(tw, s);
      tw.out << "E_region = " << inlineRegion(regionKind(), l.electricRegion) << "\n";
      tw.out << "B_region = " << inlineRegion(regionKind(), l.magneticRegion) << "\n";
    };
    std::vector<Field<Scenario>> v{
        vec<Scenario>("E", AT(model.lorentz.electric), {"N/C", "uniform electric field E_ext"}),
        vec<Scenario>("B", AT(model.lorentz.magnetic), {"T", "uniform magnetic field B_ext"}),
        region,
        fieldRegion("E_region", &LorentzLaw::electricRegion, "E"),
        fieldRegion("B_region", &LorentzLaw::magneticRegion, "B"),
    };
    for (auto& k : mapKeys("E", &Scenario::electricMap, "E [N/C]", "N/C")) v.push_back(k);
    for (auto& k : mapKeys("B", &Scenario::magneticMap, "B [T]", "T")) v.push_back(k);
    return v;
  }();
  return f;
}

const std::vector<Field<Scenario>>& dragFields() {
  static const std::vector<Field<Scenario>> f{
      named<Scenario>("model", AT(model.drag.model), kDragModels,
                      {"-", "Chow's C_D(Re) (2.16) / Stokes 6πμRu / off"}),
      number<Scenario>("rho_gas", AT(model.drag.rhoGas), nonNegative, "finite and >= 0 [kg/m^3]",
                       {"kg/m³", "gas density ρ_g"}),
      number<Scenario>("mu_gas", AT(model.drag.muGas), positive, "finite and > 0 [Pa s]",
                       {"Pa s", "gas viscosity μ_g"}),
      vec<Scenario>("gas_velocity", AT(model.drag.gasVelocity), {"m/s", "gas velocity v_g"}),
  };
  return f;
}

const std::vector<Field<Scenario>>& gravityFields() {
  static const std::vector<Field<Scenario>> f{
      vec<Scenario>("g", AT(model.gravity.g), {"m/s²", "gravitational acceleration"}),
  };
  return f;
}

template <class Acc>
Field<Scenario> inUnit(std::string key, Acc acc, std::string meaning) {
  return number<Scenario>(std::move(key), acc, [](double v) { return v >= 0.0 && v <= 1.0; },
                          "in [0, 1]", {"-", std::move(meaning)});
}

std::vector<Option<Scenario>> schemes() {
  std::vector<Field<Scenario>> implicitKeys{
      inUnit("phi", AT(implicitParams.phi), "φ: 0 explicit, 0.5 trapezoidal, 1 backward Euler"),
      named<Scenario>(
          "ordering", AT(implicitParams.ordering), kOrderings,
          {"-",
           "particle order within a fixed-point sweep: `gauss_seidel` is the paper's staggered "
           "scheme (sequential); `jacobi` updates every particle from the previous sweep's "
           "iterate (parallel over `OMP_NUM_THREADS`, same fixed point); `coloured` is "
           "Gauss-Seidel colour by colour: particles that share no contact or near-field list "
           "entry get one colour and are updated in parallel, each seeing the earlier colours' "
           "latest iterate (same fixed point, bit for bit the same for any thread count; with an "
           "all-pairs near field the near field reads the positions at the sweep's start). With "
           "the default mixing and predictor, Example 4 takes 2.5 sweeps per step in every "
           "ordering, and Jacobi is the fastest on 2 threads (BENCHMARKS.md \"Implicit "
           "solver\"); with the paper's plain sweeps Jacobi restarts far more often than "
           "Gauss-Seidel in dense droplets. The default was chosen by measurement; the paper's "
           "is `\"gauss_seidel\"`"}),
      named<Scenario>(
          "acceleration", AT(implicitParams.acceleration), kAccelerations,
          {"-", "how the sweeps of one step are combined: `none` is the paper's plain "
                "fixed-point iteration, each sweep from the last; `anderson` mixes the last "
                "`anderson_window` sweeps (Anderson acceleration, `integrate/anderson.hpp`). "
                "Acceptance and (C.5) still use the plain sweep's error w_K of (3.5), and the "
                "accepted state is a sweep's output. The default was chosen by measurement; the "
                "paper's is `\"none\"`"}),
      integer<Scenario>("anderson_window", AT(implicitParams.anderson.window), 1, 16,
                        {"-", "m: past differences kept (`anderson`)"}),
      number<Scenario>("anderson_regularization", AT(implicitParams.anderson.regularization),
                       nonNegative, "finite and >= 0 (relative to |dF|^2 / m)",
                       {"-", "Tikhonov λ of the mixing least squares, relative to |ΔF|²/m "
                             "(`anderson`)"}),
      boolean<Scenario>("anderson_safeguard", AT(implicitParams.anderson.safeguard),
                        {"-", "fall back to the plain sweep (and empty the window) when a mixed "
                              "iterate raised the residual (`anderson`)"}),
      number<Scenario>(
          "anderson_max_condition", AT(implicitParams.anderson.maxCondition),
          [](double v) { return v > 1.0; }, "> 1, or inf",
          {"-", "drop the oldest differences while cond(ΔFᵀΔF) exceeds this (`anderson`)"}),
      named<Scenario>(
          "predictor", AT(implicitParams.predictor), kPredictors,
          {"-",
           "the iterate the first sweep starts from: `none` is the paper's start state r^L (w_1 "
           "= 1, §12.2); `explicit` one explicit φ-step with F^{L+1} = F^L; `extrapolated` the "
           "same with F^{L+1} = F^L + (dt/dt_prev)(F^L − F^{L−1}) (`explicit` on a first step). "
           "The default was chosen by measurement; the paper's is `\"none\"`"}),
      named<Scenario>(
          "step_rule", AT(implicitParams.control.rule), kStepRules,
          {"-",
           "the step-size rule: `paper` is (C.5); `pi` a proportional-integral controller on the "
           "same error estimate e = (w_K/w_0)^{K_d/K} w_0/TOL, Λ = e^{−k_I/(pK_d)} "
           "(e_prev/e)^{k_P/(pK_d)} (restarts still by (C.5)); after a step with e ≤ 1 the factor "
           "is at least 1. Measured no better than (C.5) (BENCHMARKS.md)"}),
      number<Scenario>("pi_integral", AT(implicitParams.control.piIntegral), positive,
                       "finite and > 0 (k_I)",
                       {"-", "k_I of the `pi` rule (1 with `pi_proportional = 0` is (C.5))"}),
      number<Scenario>("pi_proportional", AT(implicitParams.control.piProportional), nonNegative,
                       "finite and >= 0 (k_P)", {"-", "k_P of the `pi` rule"}),
      number<Scenario>("dt0", AT(implicitParams.control.dtInitial), positive, "finite and > 0 [s]",
                       {"s", "initial step dt_0"}),
      numberIn<Scenario>("dt_max", AT(implicitParams.control.dtMax),
                         [](const Scenario& s, double v) {
                           return std::isfinite(v) && v >= s.implicitParams.control.dtInitial;
                         },
                         "finite and >= dt0 [s]", {"s", "largest step"}),
      numberIn<Scenario>("dt_min", AT(implicitParams.control.dtMin),
                         [](const Scenario& s, double v) {
                           return v > 0.0 && v <= s.implicitParams.control.dtInitial;
                         },
                         "> 0 and <= dt0 [s]",
                         {"s", "floor: the run stops with an error below it"}),
      number<Scenario>("tol", AT(implicitParams.control.tol), positive, "finite and > 0",
                       {"-", "TOL of (3.5)"}),
      integer<Scenario>("max_sweeps", AT(implicitParams.control.maxSweeps), 1, 100000,
                        {"-", "K_d: the sweeps a step may take"}),
      number<Scenario>("order", AT(implicitParams.control.order), positive,
                       "finite and > 0 (p of (C.5))", {"-", "p in (C.5)"}),
      number<Scenario>(
          "growth_cap", AT(implicitParams.control.growthCap), [](double v) { return v > 1.0; },
          "> 1, or inf for none (the paper's rule)",
          {"-", "largest dt_new / dt per accepted step (§12.13; inf: the paper's rule)"}),
      number<Scenario>("fallback_reduction", AT(implicitParams.control.fallbackReduction),
                       [](double v) { return v > 0.0 && v < 1.0; }, "in (0, 1)",
                       {"-", "restart factor when (C.5) gives no reduction"}),
      number<Scenario>("max_restart_factor", AT(implicitParams.control.maxRestartFactor),
                       [](double v) { return v > 0.0 && v <= 1.0; },
                       "in (0, 1] (1 = the paper's rule)",
                       {"-", "a restart shrinks dt by at least this factor (1: the paper's rule; "
                             "the shipped examples use 0.9)"}),
      check<Scenario>([](Reader& r, Scenario& s) {
        coreCheck(r, "integrator", [&] { validate(s.implicitParams); });
      }),
  };
  return {
      {"implicit", "implicit φ-scheme with staggered sweeps and adaptive dt",
       [](const Scenario& s) { return s.implicit; }, [](Scenario& s) { s.implicit = true; },
       std::move(implicitKeys)},
      {"verlet",
       "explicit velocity Verlet with fixed dt",
       [](const Scenario& s) { return !s.implicit; },
       [](Scenario& s) { s.implicit = false; },
       {number<Scenario>("dt", AT(verletDt), positive, "finite and > 0 [s]", {"s", "fixed step"})}},
  };
}

const std::vector<Field<Scenario>>& integratorFields() {
  static const std::vector<Option<Scenario>> options = schemes();
  static const std::vector<Field<Scenario>> f{
      choice<Scenario>("scheme", [](Scenario& s) -> Scenario& { return s; }, options,
                       {"-", "the time integrator"}),
  };
  return f;
}

/// Half lists: how an all-particle evaluation visits the pairs.
template <class Acc>
Field<Scenario> half(std::string key, Acc acc, std::string meaning) {
  Scenario def;
  return custom<Scenario>(
      {key,
       "-",
       acc(def) == PairEvaluation::Half ? "true" : "false",
       "true or false",
       std::move(meaning),
       {}},
      [key, acc](Reader& r, Scenario& s) {
        PairEvaluation& e = acc(s);
        e = r.boolean(key, e == PairEvaluation::Half) ? PairEvaluation::Half : PairEvaluation::Full;
      },
      [key, acc](TomlWriter& w, const Scenario& s) {
        w.kvBool(key.c_str(), acc(const_cast<Scenario&>(s)) == PairEvaluation::Half);
      });
}

const std::vector<Field<Scenario>>& neighborFields() {
  static const std::vector<Field<Scenario>> f{
      named<Scenario>("method", AT(neighbors.method), kNeighborMethods,
                      {"-", "cell binning (O(N)) or the brute-force O(N²) oracle"}),
      number<Scenario>("skin", AT(neighbors.skin), nonNegative,
                       "finite and >= 0 [m] (0 = automatic)",
                       {"m", "Verlet skin (0 = half the smallest radius)"}),
      integer<Scenario>("sort_every", AT(neighbors.sortEvery), 0, 1000000000,
                        {"steps", "reorder the particles in memory by cell every this many "
                                  "steps (0: never): neighbours then share cache lines, which "
                                  "pays from some 10^4 particles in random input order. "
                                  "Outputs still list particles by id; results agree to the "
                                  "order of the force sums"}),
      half("half", AT(model.contactPairs),
           "contact pairs of an all-particle force evaluation (Verlet, the implicit start forces, "
           "Jacobi sweeps) once per pair, gathered by both partners; bitwise the same forces as "
           "`false` (each particle sums its own list, each pair twice)"),
      half("half_near_field", AT(model.nearFieldPairs),
           "the same for the near-field pairs of a cut-off list; agrees with `false` (the "
           "per-particle SIMD sum) to rounding, is antisymmetric bit for bit and independent of "
           "the thread count, but was slower (the gather reads a result per entry out of cache). "
           "The all-pairs and tree sums are always per particle"),
  };
  return f;
}

/// [domain] periodic: distinct axis names from "x", "y", "z" (absent: none).
void readPeriodic(Reader& r, DomainBox& box) {
  std::array<bool, 3>& periodic = box.periodic;
  const toml::node* n = r.get("periodic");
  if (!n) return;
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
}

const std::vector<Field<DomainBox>>& domainFields() {
  static const std::vector<Field<DomainBox>> f = [] {
    auto v = boxCorners<DomainBox>(mem(&DomainBox::lo), mem(&DomainBox::hi),
                                   "the box every particle centre must stay in (lo ≤ r ≤ hi)");
    v.push_back(named<DomainBox>(
        "on_exit", mem(&DomainBox::onExit), kOnExit,
        {"-", "what a particle whose centre leaves the box gets: a numerical failure, or "
              "removal"}));
    v.push_back(custom<DomainBox>(
        {"periodic",
         "-",
         "[]",
         "an array of distinct axes from \"x\", \"y\", \"z\" (e.g. [\"y\", \"z\"]; [] for none)",
         "the periodic axes: along them nothing leaves the box (the box test and removal skip "
         "them; the core wraps positions into the box along them and counts the image "
         "crossings)",
         {}},
        readPeriodic, [](TomlWriter& w, const DomainBox& b) {
          std::string axes;
          for (std::size_t d = 0; d < 3; ++d)
            if (b.periodic[d])
              axes += (axes.empty() ? "\"" : ", \"") + std::string(kAxisNames[d]) + "\"";
          w.out << "periodic = [" << axes << "]\n";
        }));
    // Removal far from the print (docs/printing.md "Long prints").
    v.push_back(number<DomainBox>(
        "far_distance", mem(&DomainBox::farDistance),
        [](double x) { return !std::isnan(x) && x > 0.0; }, "> 0 [m] (inf: off)",
        {"m",
         "particles whose centre is farther than this from every feed's nozzle (minimum "
         "image along periodic axes) are removed and counted as lost (needs a [[feed]])",
         "inf"}));
    v.push_back(named<DomainBox>(
        "far_removes", mem(&DomainBox::farRemoves), kFarRemovals,
        {"-", "which far particles go: `in_flight` (not deposited: stray overspray; the deposit "
              "stays whole) or `all` (the deposit far behind the nozzle too: bounds the particle "
              "count of a long print)"}));
    v.push_back(integer<DomainBox>(
        "far_every", mem(&DomainBox::farEvery), 1, 1000000,
        {"steps", "the far test runs every this many steps (with `in_flight` it costs a "
                  "contact-graph pass when some particle is far)"}));
    return v;
  }();
  return f;
}

// [analysis] (docs/analysis.md): the deposit metrics' grid and substrate, and the effective
// conductivity (sim/conductivity.hpp). Read after [[walls]]: substrate_wall is checked
// against them. Further analyses append their keys to analysisFields().
const Names<AnalysisSettings::LineMode> kLineModes{{"auto", AnalysisSettings::LineMode::Auto},
                                                   {"on", AnalysisSettings::LineMode::On},
                                                   {"off", AnalysisSettings::LineMode::Off}};

/// Whether direction d has a part in the plane of normal n (the printed-line track's).
bool inSubstratePlane(const Vec3& d, const Vec3& n) {
  const Vec3 dd = d / norm(d), nn = n / norm(n);
  return norm(dd - dot(dd, nn) * nn) > 1e-9;
}

const Names<ConductivityAxis> kConductivityAxes{{"normal", ConductivityAxis::Normal},
                                                {"x", ConductivityAxis::X},
                                                {"y", ConductivityAxis::Y},
                                                {"z", ConductivityAxis::Z}};

std::vector<Option<ConductivityOptions>> electrodeLayouts() {
  using Layout = ElectrodeLayout;
  auto is = [](Layout l) {
    return [l](const ConductivityOptions& o) { return o.electrodes == l; };
  };
  auto pick = [](Layout l) { return [l](ConductivityOptions& o) { o.electrodes = l; }; };
  return {
      {"substrate_to_top",
       "the substrate wall `substrate_wall` (V = 1) and a plane parallel to it `top_depth` below "
       "the deposit's highest sphere top (V = 0); the particles joined by contacts to the "
       "substrate take part; A is the deposit's footprint area",
       is(Layout::SubstrateToTop),
       pick(Layout::SubstrateToTop),
       {number<ConductivityOptions>(
           "top_depth", mem(&ConductivityOptions::topDepth), nonNegative,
           "finite and >= 0 [m] (0 = automatic)",
           {"m", "how far the top electrode lies below the highest sphere top (the top particles "
                 "press into it); 0: 0.05 × the deposit's smallest radius"})}},
      {"box",
       "the planes through `box_lo` (V = 1) and `box_hi` (V = 0) normal to the axis (a "
       "coordinate axis); the particles with centres inside the box's other two extents whose "
       "spheres meet the slab take part, a sphere crossing a plane touches it in the circle of "
       "the cut; A is the box's cross-section",
       is(Layout::Box),
       pick(Layout::Box),
       {vec<ConductivityOptions>("box_lo", mem(&ConductivityOptions::boxLo),
                                 {"m", "the box's low corner"}, true),
        vec<ConductivityOptions>("box_hi", mem(&ConductivityOptions::boxHi),
                                 {"m", "the box's high corner"}, true,
                                 "finite, each component > box_lo's"),
        check<ConductivityOptions>([](Reader& r, ConductivityOptions& o) {
          const Vec3 l = o.boxLo, h = o.boxHi;
          if (!(h.x > l.x && h.y > l.y && h.z > l.z))
            r.bad(*r.get("box_hi"), "box_hi", "value out of range", "each component > box_lo's");
        })}},
  };
}

const std::vector<Field<Scenario>>& analysisFields() {
  static const std::vector<Option<ConductivityOptions>> layouts = electrodeLayouts();
  static const std::vector<Field<Scenario>> f{
      number<Scenario>("cell_size", AT(analysis.cellSize), nonNegative,
                       "finite and >= 0 [m] (0 = automatic)",
                       {"m", "edge h of the footprint and height-map grid (0: a quarter of the "
                             "smallest deposited radius)"}),
      integer<Scenario>("substrate_wall", AT(analysis.substrateWall), 0, 1000000,
                        {"-", "index of the `[[walls]]` entry that is the substrate plane of the "
                              "footprint and height map, and the conductivity's substrate "
                              "electrode"}),
      check<Scenario>([](Reader& r, Scenario& s) {
        if (s.analysis.substrateWall > 0 && s.analysis.substrateWall >= s.walls.size())
          r.bad(*r.get("substrate_wall"), "substrate_wall", "no such wall",
                "the index of a [[walls]] entry (" +
                    (s.walls.empty() ? std::string("there are none: 0")
                                     : "0 to " + std::to_string(s.walls.size() - 1)) +
                    ")");
      }),
      integer<Scenario>("droplet_min_size", AT(analysis.dropletMinSize), 1, 1000000000,
                        {"-", "the fewest particles of a cluster tracked as a droplet "
                              "(clusters.csv, cluster_events.csv); 1 tracks single particles "
                              "too"}),
      boolean<Scenario>("conductivity", AT(analysis.conductivity),
                        {"-", "compute the effective conductivity σ* of the final state at the end "
                              "of `run` (run.json's \"conductivity\")"}),
      named<Scenario>("conductivity_axis", AT(analysis.conductivityOptions.axis), kConductivityAxes,
                      {"-", "direction of σ*: the substrate wall's normal, or a coordinate axis "
                            "(with `substrate_to_top`, the one along the normal)"}),
      choice<Scenario>("electrodes", AT(analysis.conductivityOptions), layouts,
                       {"-", "where the two electrodes of σ* are"}),
      number<Scenario>(
          "electrode_conductivity", AT(analysis.conductivityOptions.electrodeConductivity),
          [](double v) { return v > 0.0; }, "> 0 [S/m], or inf",
          {"S/m", "conductivity of the electrodes in Holm's constriction of an electrode contact "
                  "(inf: perfect conductors)"}),
      number<Scenario>("cg_tolerance", AT(analysis.conductivityOptions.cgTolerance), positive,
                       "finite and > 0",
                       {"-", "the conjugate gradients stop when ‖b − K V‖ ≤ tol ‖b‖"}),
      integer<Scenario>("cg_max_iterations", AT(analysis.conductivityOptions.cgMaxIterations), 0,
                        1000000000,
                        {"-", "the most CG iterations (0: twice the unknowns plus 100); an "
                              "unconverged solve is reported, not an error"}),
      check<Scenario>([](Reader& r, Scenario& s) {
        const ConductivityOptions& o = s.analysis.conductivityOptions;
        if (!s.analysis.conductivity) return;
        const bool substrate = o.electrodes == ElectrodeLayout::SubstrateToTop;
        const char* key = r.get("electrodes") ? "electrodes" : "conductivity";
        if ((substrate || o.axis == ConductivityAxis::Normal) && s.walls.empty())
          r.bad(*r.get(key), key, "no substrate wall",
                "a [[walls]] entry (the substrate), or electrodes = \"box\" with "
                "conductivity_axis = \"x\", \"y\" or \"z\"");
        if (!substrate || o.axis == ConductivityAxis::Normal) return;
        const Vec3& nrm = s.walls[s.analysis.substrateWall].normal;
        const double c[3] = {nrm.x, nrm.y, nrm.z};
        const auto k = static_cast<std::size_t>(o.axis) - 1;
        if (std::abs(std::abs(c[k]) - 1.0) > 1e-12)
          r.bad(*r.get("conductivity_axis"), "conductivity_axis",
                "not along the substrate's normal",
                "\"normal\", or the coordinate axis along the normal of walls[" +
                    std::to_string(s.analysis.substrateWall) +
                    "] (with electrodes = "
                    "\"substrate_to_top\")");
      }),
      // Printed-line metrics (docs/printing.md).
      named<Scenario>("line", AT(analysis.line), kLineModes,
                      {"-", "the printed-line metrics (line.csv, line_profile_*.csv, top_view.png, "
                            "cross_section.png, run.json's \"line\"): \"auto\" computes them when "
                            "a track is known (a [[feed]] with path = \"line\" moving along the "
                            "substrate, or `line_direction`), \"on\" requires one"}),
      vec<Scenario>("line_direction", AT(analysis.lineDirection),
                    {"-", "the track's direction of travel (projected onto the substrate plane); "
                          "[0, 0, 0]: the first line feed's `direction`"},
                    false, "finite, not normal to the substrate"),
      custom<Scenario>(
          {"line_point",
           "m",
           "the first line feed's `origin`",
           "an array of 3 numbers, finite",
           "a point of the track's intended centre line (projected onto the substrate); "
           "required with `line_direction` when no [[feed]] has a line path",
           {}},
          [](Reader& r, Scenario& s) {
            if (r.has("line_point")) s.analysis.linePoint = r.vec("line_point", std::nullopt);
          },
          [](TomlWriter& w, const Scenario& s) {
            if (s.analysis.linePoint) w.kv("line_point", *s.analysis.linePoint);
          }),
      number<Scenario>(
          "line_fraction", AT(analysis.lineOptions.fraction),
          [](double v) { return v > 0.0 && v < 1.0; }, "in (0, 1)",
          {"-", "the track width is the full width at this fraction of the peak height (0.5: "
                "the full width at half maximum)"}),
      number<Scenario>("line_slice", AT(analysis.lineOptions.sliceLength), nonNegative,
                       "finite and >= 0 [m] (0 = automatic)",
                       {"m", "length of the along-track slices of the along profile and the "
                             "line-edge roughness (0: four height-map cells)"}),
      number<Scenario>("line_trim", AT(analysis.lineOptions.trim), nonNegative,
                       "finite and >= 0 [m]",
                       {"m", "dropped at each end of the along-track range where the nozzle "
                             "passed (start and stop transients)"}),
      number<Scenario>("line_bin", AT(analysis.lineOptions.binWidth), nonNegative,
                       "finite and >= 0 [m] (0 = automatic)",
                       {"m", "width of the cross-track bins of h(w) (at least the height map's "
                             "cell; 0: the cell)"}),
      check<Scenario>([](Reader& r, Scenario& s) {
        const AnalysisSettings& a = s.analysis;
        if (a.line == AnalysisSettings::LineMode::Off) return;
        const bool given = norm(a.lineDirection) > 0.0;
        const FeedSpec* feed = nullptr;
        for (const FeedSpec& f : s.feeds)
          if (!feed && f.path == "line") feed = &f;
        const std::size_t k = std::min(a.substrateWall, s.walls.size());
        auto inPlane = [&](const Vec3& d) {
          return k == s.walls.size() || inSubstratePlane(d, s.walls[k].normal);
        };
        if (given && !inPlane(a.lineDirection))
          r.bad(*r.get("line_direction"), "line_direction", "normal to the substrate",
                "a direction with a part in the plane of walls[" + std::to_string(k) + "]");
        if (given && !feed && !a.linePoint)
          r.missing("line_point", "an array of 3 numbers, finite (no [[feed]] has a line path "
                                  "to take the centre line's point from)");
        if (a.line != AnalysisSettings::LineMode::On) return;
        if (s.walls.empty())
          r.bad(*r.get("line"), "line", "no substrate wall",
                "a [[walls]] entry (the substrate), or \"auto\" or \"off\"");
        if (!given && !(feed && inPlane(feed->direction)))
          r.bad(*r.get("line"), "line", "no track",
                "a [[feed]] with path = \"line\" moving along the substrate, or "
                "line_direction (and line_point), or \"auto\" or \"off\"");
      }),
  };
  return f;
}

#undef AT

// ------------------------------------------------------------------ reader

/// Species name -> id: a lookup per use (particles, walls, pairs) in O(1), not a scan of the
/// species (thousands of species made the reader quadratic).
using SpeciesIds = std::unordered_map<std::string, std::size_t>;

SpeciesIds speciesIds(const Scenario& s) {
  SpeciesIds ids;
  ids.reserve(s.species.size());
  for (std::size_t k = 0; k < s.species.size(); ++k) ids.emplace(s.species[k].name, k);
  return ids;
}

/// A section read through its fields: absent, its defaults.
void readSection(Reader& top, const char* name, Scenario& s,
                 const std::vector<Field<Scenario>>& fields) {
  Reader r(top.table(name), name, top);
  readFields(r, s, fields);
  r.finish();
}

void readScenario(Reader& top, Scenario& s) {
  Reader r(top.table("scenario"), "scenario", top);
  if (!top.has("scenario")) top.missing("scenario", "a table [scenario] with at least name");
  readFields(r, s, scenarioFields());
  r.finish();
}

void readSpecies(Reader& top, Scenario& s) {
  const auto list = top.tables("species");
  SpeciesIds seen;
  if (list.empty()) top.missing("species", "at least one [[species]] table with a name");
  for (std::size_t i = 0; i < list.size(); ++i) {
    Reader r(*list[i], indexed("species", i), top);
    Species sp;
    speciesName().read(r, sp);
    if (!seen.emplace(sp.name, i).second)
      r.bad(*r.get("name"), "name", "duplicate species name",
            "a name not used before (species[" + std::to_string(seen[sp.name]) + "] has it)");
    readFields(r, sp, speciesFields());
    SpeciesChargeSpec charge;
    readFields(r, charge, speciesChargeFields());
    r.finish();
    coreCheck(r, r.path(), [&] { SpeciesTable::validate(sp); });
    s.species.push_back(sp);
    s.speciesCharge.push_back(charge);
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

void readSpeciesPairs(Reader& top, Scenario& s, const SpeciesIds& ids) {
  const auto list = top.tables("species_pairs");
  std::set<std::pair<std::size_t, std::size_t>> given;
  for (std::size_t i = 0; i < list.size(); ++i) {
    Reader r(*list[i], indexed("species_pairs", i), top);
    SpeciesPairSpec ps;
    ps.line = r.line();
    const std::string& acc = kBetweenDoc.accepted;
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
    readFields(r, ps.params, pairFields());
    r.finish();
    s.speciesPairs.push_back(ps);
  }
}

/// Sources with `members` (each naming a species): [[particles.rsa]] and [[feed]], the
/// tables at path[i].
template <class Src, class Mem>
std::vector<Src> readMembered(const Reader& top, const std::vector<const toml::table*>& tables,
                              const std::string& path, const std::vector<Field<Src>>& fields,
                              const std::vector<Field<Mem>>& memFields, const KeyDoc& membersDoc,
                              const Scenario& s, const SpeciesIds& ids) {
  std::vector<Src> out;
  for (std::size_t i = 0; i < tables.size(); ++i) {
    Reader q(*tables[i], indexed(path, i), top);
    Src src;
    src.line = q.line();
    readFields(q, src, fields);
    const auto members = q.tables("members");
    if (members.empty()) q.missing("members", membersDoc.accepted);
    for (std::size_t m = 0; m < members.size(); ++m) {
      Reader mr(*members[m], indexed(q.path() + ".members", m), top);
      Mem mem;
      readFields(mr, mem, memFields);
      requireSpecies(mr, s, ids, mem.species, mr.get("species"), "species");
      mr.finish();
      src.members.push_back(mem);
    }
    q.finish();
    out.push_back(src);
  }
  return out;
}

void readParticles(Reader& top, Scenario& s, const SpeciesIds& ids) {
  Reader r(top.table("particles"), "particles", top);
  s.rsa = readMembered(top, r.tables("rsa"), "particles.rsa", rsaFields(), memberFields(),
                       kMembersDoc, s, ids);
  const auto inl = r.tables("inline");
  for (std::size_t i = 0; i < inl.size(); ++i) {
    Reader q(*inl[i], indexed("particles.inline", i), top);
    InlineParticle p;
    p.line = q.line();
    p.temperature = s.particleTemperature; // the default: [thermal].temperature
    readFields(q, p, inlineFields());
    requireSpecies(q, s, ids, p.species, q.get("species"), "species");
    q.finish();
    s.inlineParticles.push_back(p);
  }
  readFields(r, s, particlesFields());
  r.finish();
  if (s.rsa.empty() && s.inlineParticles.empty() && s.csvPath.empty() && !top.has("feed"))
    fail(top.file(), top.source(), "particles", "no particle source", {},
         "at least one of [[particles.rsa]], [[particles.inline]], particles.csv, [[feed]]");
}

void readFeeds(Reader& top, Scenario& s, const SpeciesIds& ids) {
  s.feeds = readMembered(top, top.tables("feed"), "feed", feedFields(), feedMemberFields(),
                         kFeedMembersDoc, s, ids);
}

void readCharge(Reader& top, Scenario& s) {
  Reader r(top.table("charge"), "charge", top);
  readFields(r, s, chargeFields());
  s.chargeLine = r.fileLine();
  r.finish();
}

void readWalls(Reader& top, Scenario& s, const SpeciesIds& ids) {
  const auto list = top.tables("walls");
  for (std::size_t i = 0; i < list.size(); ++i) {
    Reader r(*list[i], indexed("walls", i), top);
    WallSpec w;
    w.line = r.line();
    readFields(r, w, wallFields());
    requireSpecies(r, s, ids, w.species, r.get("species"), "species");
    r.finish();
    s.walls.push_back(w);
  }
}

void readModel(Reader& top, Scenario& s) {
  static const std::vector<Field<Scenario>> contact = contactSection();
  readSection(top, "contact", s, contact);
  readSection(top, "bond", s, bondFields());
  readSection(top, "thermal", s, thermalFields());
  readSection(top, "near_field", s, nearFieldFields());
  readSection(top, "electric", s, electricFields());
  readSection(top, "drag", s, dragFields());
  readSection(top, "gravity", s, gravityFields());
  coreCheck(top, "model", [&] { validate(s.model, s.species.size()); });
}

void readDomain(Reader& top, Scenario& s) {
  if (!top.has("domain")) return;
  Reader r(top.table("domain"), "domain", top);
  DomainBox box;
  readFields(r, box, domainFields());
  // A wall cannot cut a periodic direction: its normal must have no component along one.
  const auto walls = top.tables("walls");
  for (std::size_t i = 0; i < s.walls.size() && i < walls.size(); ++i) {
    if (s.walls[i].shape != WallShape::Plane) continue; // not imaged across periodic faces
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
  if (box.removesFar() && s.feeds.empty())
    r.bad(*r.get("far_distance"), "far_distance",
          "the distance is measured from the feeds' nozzles, and the scenario has no [[feed]]",
          "inf (off) without a [[feed]], or a [[feed]] table");
  s.domain = box;
  s.domainLine = r.fileLine();
  r.finish();
}

Scenario fromTable(const toml::table& root, const std::string& file) {
  Scenario s;
  s.fileName = file;
  Reader top(root, "", file, &s.warnings);
  readScenario(top, s);
  readSpecies(top, s);
  const SpeciesIds ids = speciesIds(s);
  readSpeciesPairs(top, s, ids);
  readModel(top, s); // before particles: [thermal].temperature is the particles' default
  readParticles(top, s, ids);
  readCharge(top, s);
  readFeeds(top, s, ids);
  readWalls(top, s, ids);
  readSection(top, "integrator", s, integratorFields());
  readSection(top, "neighbors", s, neighborFields());
  readDomain(top, s);
  readSection(top, "analysis", s, analysisFields()); // after [[walls]]: substrate_wall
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

} // namespace

namespace {

/// Scenario text as a TOML table (a syntax error named by file, line and column).
toml::table parseRoot(std::string_view text, std::string_view fileName) {
  const std::string file(fileName);
  text = withoutBom(text); // toml++ skips one too; the line numbers stay the same
  checkNesting(text, file, false);
  try {
    return toml::parse(text, fileName);
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    throw ScenarioError(file + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) +
                        ": TOML syntax error: " + std::string(e.description()));
  }
}

/// A value as TOML text, its floats as their shortest decimal (0.04, not toml++'s
/// 0.040000000000000001), for messages.
std::string valueText(const toml::node& n) {
  if (const auto* d = n.as_floating_point()) return formatNumber(d->get());
  if (const auto* a = n.as_array()) {
    std::string out = "[";
    for (std::size_t k = 0; k < a->size(); ++k) out += (k ? ", " : "") + valueText(*a->get(k));
    return out + "]";
  }
  // Tables are spelt here too: toml++'s formatter sizes an inline array by casting log10 of each
  // float to size_t, undefined for floats below 0.1 (found by fuzz_overrides).
  if (const auto* t = n.as_table()) {
    std::string out = "{";
    bool first = true;
    for (const auto& [k, v] : *t) {
      out += (first ? " " : ", ") + std::string(k.str()) + " = " + valueText(v);
      first = false;
    }
    return out + (first ? "}" : " }");
  }
  std::ostringstream os;
  n.visit([&](const auto& v) { os << v; });
  return os.str();
}

} // namespace

namespace {

/// findScenarioKey in a parsed root.
ScenarioKey keyIn(const toml::table& root, std::string_view keyPath) {
  const auto kb = keyPath.find_first_not_of(" \t"); // blanks dropped as by --set
  keyPath = kb == std::string_view::npos
                ? std::string_view()
                : keyPath.substr(kb, keyPath.find_last_not_of(" \t") + 1 - kb);
  const std::vector<std::string> seg = splitPath(keyPath, 0, [&](const std::string& problem) {
    throw ScenarioError("key " + std::string(keyPath) + ": " + problem +
                        "; accepted: " + kKeyPathGrammar);
  });
  ScenarioKey key;
  // The parts walked as applyOverride walks them, without creating any; past a part the text
  // lacks, the rest is only spelt.
  const toml::node* cur = &root;
  for (std::size_t k = 0; k < seg.size(); ++k) {
    const std::string& s = seg[k];
    const toml::node* next = nullptr;
    if (isIndex(s)) {
      const std::size_t nz = s.find_first_not_of('0');
      key.path += "[" + (nz == std::string::npos ? std::string("0") : s.substr(nz)) + "]";
      std::size_t i = 0;
      const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), i);
      const toml::array* a = cur ? cur->as_array() : nullptr;
      if (a && ec == std::errc{} && end == s.data() + s.size() && i < a->size()) next = a->get(i);
    } else {
      key.path += (key.path.empty() ? "" : ".") + s;
      const toml::table* t = cur ? cur->as_table() : nullptr;
      next = t ? t->get(s) : nullptr;
      const toml::array* a = next ? next->as_array() : nullptr;
      if (a && a->is_array_of_tables() && a->size() == 1 && k + 1 < seg.size() &&
          !isIndex(seg[k + 1])) {
        key.path += "[0]"; // the only entry, as the override takes it
        next = a->get(0);
      }
    }
    cur = next;
  }
  if (cur) key.value = valueText(*cur);
  return key;
}

/// Two overrides of one key (in any spelling: species[0].density and species.0.density) are
/// refused, naming both, as the sweep refuses a key given twice: the later one silently won.
/// `root` is the text before the overrides, which every override was applied to already.
void refuseRepeatedKeys(const toml::table& root, std::span<const std::string> overrides) {
  std::vector<std::pair<std::string, std::size_t>> paths; // canonical path, override index
  for (std::size_t k = 0; k < overrides.size(); ++k) {
    const std::string& o = overrides[k];
    paths.emplace_back(keyIn(root, std::string_view(o).substr(0, o.find('='))).path, k);
  }
  std::stable_sort(paths.begin(), paths.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  for (std::size_t k = 1; k < paths.size(); ++k)
    if (paths[k].first == paths[k - 1].first)
      throw ScenarioError(overrideSource(overrides[paths[k].second]) + ": " + paths[k].first +
                          " is set twice (also by " +
                          overrideSource(overrides[paths[k - 1].second]) +
                          "); accepted: each key at most once among the overrides");
}

} // namespace

ScenarioKey findScenarioKey(std::string_view text, std::string_view fileName,
                            std::string_view keyPath) {
  return keyIn(parseRoot(text, fileName), keyPath);
}

Scenario parseScenario(std::string_view text, std::string_view fileName,
                       std::span<const std::string> overrides) {
  toml::table root = parseRoot(text, fileName);
  if (overrides.size() > 1) {
    const toml::table before = root;
    for (const std::string& o : overrides) applyOverride(root, o);
    refuseRepeatedKeys(before, overrides);
  } else {
    for (const std::string& o : overrides) applyOverride(root, o);
  }
  return fromTable(root, std::string(fileName));
}

Scenario loadScenario(const std::string& path, std::span<const std::string> overrides) {
  return parseScenario(readInputFile(path, "scenario file", kMaxScenarioBytes), path, overrides);
}

ChargeLaw chargeLawOf(const Scenario& s, std::size_t k) {
  ChargeLaw law{s.chargeRule, s.qbar, s.chargeSpread, s.chargeSpreadKind};
  if (k < s.speciesCharge.size()) {
    const SpeciesChargeSpec& c = s.speciesCharge[k];
    if (c.rule) law.rule = *c.rule;
    if (c.qbar) law.qbar = *c.qbar;
    if (c.spread) law.spread = *c.spread;
    if (c.kind) law.kind = *c.kind;
  }
  return law;
}

std::string resolvedToml(const Scenario& s) {
  TomlWriter w;
  w.out << "# Resolved scenario: every parameter as used, defaults filled in (docs/scenario.md).\n";
  w.section("[scenario]");
  writeFields(w, s, scenarioFields());
  for (std::size_t k = 0; k < s.species.size(); ++k) {
    const Species& sp = s.species[k];
    w.section("[[species]]");
    speciesName().write(w, sp);
    writeFields(w, sp, speciesFields());
    if (k < s.speciesCharge.size()) writeFields(w, s.speciesCharge[k], speciesChargeFields());
  }
  for (const SpeciesPairSpec& ps : s.speciesPairs) {
    w.section("[[species_pairs]]");
    w.out << "between = [" << TomlWriter::quote(ps.a) << ", " << TomlWriter::quote(ps.b) << "]\n";
    writeFields(w, ps.params, pairFields());
  }
  w.section("[particles]");
  writeFields(w, s, particlesFields());
  for (const RsaSource& r : s.rsa) {
    w.section("[[particles.rsa]]");
    writeFields(w, r, rsaFields());
    w.out << "members = [\n";
    for (const RsaMember& m : r.members)
      w.out << "  { species = " << TomlWriter::quote(m.species) << ", count = " << m.count
            << ", radius = " << TomlWriter::num(m.radius) << " },\n";
    w.out << "]\n";
  }
  for (const InlineParticle& p : s.inlineParticles) {
    w.section("[[particles.inline]]");
    writeFields(w, p, inlineFields());
  }
  w.section("[charge]");
  writeFields(w, s, chargeFields());
  for (const FeedSpec& f : s.feeds) {
    w.section("[[feed]]");
    writeFields(w, f, feedFields());
    w.out << "members = [\n";
    for (const FeedMemberSpec& m : f.members) {
      TomlWriter mw;
      writeFields(mw, m, feedMemberFields());
      std::string body = mw.out.str(); // "k = v" lines as one inline table
      std::string inl;
      for (std::size_t a = 0, b; a < body.size(); a = b + 1) {
        b = body.find('\n', a);
        inl += (inl.empty() ? "" : ", ") + body.substr(a, b - a);
      }
      w.out << "  { " << inl << " },\n";
    }
    w.out << "]\n";
  }
  for (const WallSpec& wl : s.walls) {
    w.section("[[walls]]");
    writeFields(w, wl, wallFields());
  }
  static const std::vector<Field<Scenario>> contact = contactSection();
  const std::pair<const char*, const std::vector<Field<Scenario>>*> model[] = {
      {"[contact]", &contact},           {"[bond]", &bondFields()},
      {"[thermal]", &thermalFields()},   {"[near_field]", &nearFieldFields()},
      {"[electric]", &electricFields()}, {"[drag]", &dragFields()},
      {"[gravity]", &gravityFields()},   {"[integrator]", &integratorFields()},
      {"[neighbors]", &neighborFields()}};
  for (const auto& [header, fields] : model) {
    w.section(header);
    writeFields(w, s, *fields);
  }
  if (s.domain) {
    w.section("[domain]");
    writeFields(w, *s.domain, domainFields());
  }
  w.section("[analysis]");
  writeFields(w, s, analysisFields());
  return w.out.str();
}

std::vector<SectionDoc> scenarioSchema() {
  static const std::vector<Field<Scenario>> contact = contactSection();
  std::vector<KeyDoc> species{speciesName().doc};
  for (const KeyDoc& k : docsOf(speciesFields())) species.push_back(k);
  for (const KeyDoc& k : docsOf(speciesChargeFields())) species.push_back(k);
  std::vector<KeyDoc> pairs{kBetweenDoc};
  for (const KeyDoc& k : docsOf(pairFields())) pairs.push_back(k);
  std::vector<KeyDoc> rsa = docsOf(rsaFields());
  rsa.push_back(kMembersDoc);
  std::vector<KeyDoc> feedDocs = docsOf(feedFields());
  feedDocs.push_back(kFeedMembersDoc);
  std::vector<SectionDoc> out{
      {"[scenario]", docsOf(scenarioFields())},
      {"[[species]]", species},
      {"[[species_pairs]]", pairs},
      {"[particles]", docsOf(particlesFields())},
      {"[[particles.rsa]]", rsa},
      {"[[particles.rsa]].members", docsOf(memberFields())},
      {"[[particles.inline]]", docsOf(inlineFields())},
      {"[charge]", docsOf(chargeFields())},
      {"[[feed]]", feedDocs},
      {"[[feed]].members", docsOf(feedMemberFields())},
      {"[[walls]]", docsOf(wallFields())},
      {"[contact]", docsOf(contact)},
      {"[bond]", docsOf(bondFields())},
      {"[thermal]", docsOf(thermalFields())},
      {"[near_field]", docsOf(nearFieldFields())},
      {"[electric]", docsOf(electricFields())},
      {"[drag]", docsOf(dragFields())},
      {"[gravity]", docsOf(gravityFields())},
      {"[integrator]", docsOf(integratorFields())},
      {"[neighbors]", docsOf(neighborFields())},
      {"[domain]", docsOf(domainFields())},
      {"[analysis]", docsOf(analysisFields())},
  };
  for (SectionDoc& sec : out) // check() fields have no key
    std::erase_if(sec.keys, [](const KeyDoc& k) { return k.key.empty(); });
  return out;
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

/// walls[k]'s STL file as a mesh; its digest joins the recorded inputs (docs/checkpoint.md).
std::shared_ptr<const TriangleMesh> readMesh(const Scenario& s, std::size_t k, BuiltScenario& b) {
  const WallSpec& w = s.walls[k];
  const std::string where =
      s.fileName + ":" + std::to_string(w.line) + ": walls[" + std::to_string(k) + "].file: ";
  try {
    const std::string text = readInputFile(w.meshPath, "STL file", kMaxStlBytes);
    b.inputFiles.push_back(digestOf("walls[" + std::to_string(k) + "].file", w.meshPath, text));
    return std::make_shared<const TriangleMesh>(
        parseStl(text, w.meshPath, w.scale, w.translate).triangles);
  } catch (const InvalidArgument& e) {
    throw ScenarioError(where + e.what());
  }
}

/// Whether a species has charge keys of its own or there is a spread: then the charges come
/// from the per-species laws (without, from [charge] alone, the path and bits of before).
bool hasChargeLaws(const Scenario& s) {
  if (s.chargeSpread != 0.0) return true;
  for (const SpeciesChargeSpec& c : s.speciesCharge)
    if (c.rule || c.qbar || c.spread || c.kind) return true;
  return false;
}

/// A field map's file (E_map or B_map) as a FieldMap, scaled; its digest joins the recorded
/// inputs (docs/checkpoint.md), so a resume after the file changed is refused.
std::shared_ptr<const FieldMap> readFieldMap(const Scenario& s, const FieldMapSpec& spec,
                                             const std::string& key, BuiltScenario& b) {
  if (spec.path.empty()) return nullptr;
  const std::string where =
      s.fileName + (spec.line > 0 ? ":" + std::to_string(spec.line) : "") + ": " + key + ": ";
  try {
    const std::string text = readInputFile(spec.path, "field map", kMaxFieldMapBytes);
    b.inputFiles.push_back(digestOf(key, spec.path, text));
    FieldMap m = parseFieldMap(text, spec.path, spec.array);
    m.outside = spec.outside;
    if (spec.scale != 1.0)
      for (Vec3& v : m.values) v = spec.scale * v;
    m.validate(); // a scale that overflows a value
    return std::make_shared<const FieldMap>(std::move(m));
  } catch (const ScenarioError& e) { // the reader's: it names the file (and line)
    throw ScenarioError(where + e.what());
  } catch (const InvalidArgument& e) { // the grid's own checks (FieldMap::validate) do not
    throw ScenarioError(where + spec.path + ": " + e.what());
  }
}

/// A member of a particle source (`member`: "particles.rsa[0].members[1]") whose sphere the
/// particle store refuses: a mass of 0 or inf from the density and the radius (density
/// 5e-324, radius 1e-300) was named only "particle 0", or, for a feed, only once the run had
/// written its folder.
[[noreturn]] void memberMassError(const Scenario& s, int line, const std::string& member,
                                  const std::string& species, double density, double radius,
                                  const char* what) {
  throw ScenarioError(s.fileName + ":" + std::to_string(line) + ": " + member + ": species \"" +
                      echoed(species) + "\" (density " + detail::concat(density) +
                      " kg/m^3), radius " + detail::concat(radius) + " m: " + what +
                      "; accepted: a density and a radius whose sphere has a finite mass > 0");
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
  NeighborList list(CutoffRule{.radiusFactor = 1.0, .fixed = 0.0}, periodicOnly);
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
    const Wall& wall = b.model.walls[w];
    const Plane& pl = wall.plane;
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (wall.shape != WallShape::Plane) { // a box or a mesh: its deepest contact
        double deepest = 0.0;
        forEachWallContact(p.positions()[i], p.radius(i), wall,
                           [&](const WallContact& c) { deepest = std::max(deepest, c.g.delta); });
        if (deepest > p.radius(i) * kSlack)
          throw ScenarioError(s.fileName + ":" + std::to_string(s.walls[w].line) + ": walls[" +
                              std::to_string(w) + "]: " + sourceOf(sources, i) +
                              " overlaps the wall by " + fmt(deepest) + " m (radius " +
                              fmt(p.radius(i)) +
                              " m); accepted: particles at least one radius away from the "
                              "wall, or particles.allow_overlap = true");
        continue;
      }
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

ConductivityOptions conductivityOptions(const AnalysisSettings& a) {
  ConductivityOptions o = a.conductivityOptions;
  o.substrateWall = a.substrateWall;
  o.cellSize = a.cellSize;
  return o;
}

std::optional<LineTrack> lineTrack(const Scenario& s, const Vec3& substrateNormal, double t) {
  const AnalysisSettings& a = s.analysis;
  if (a.line == AnalysisSettings::LineMode::Off) return std::nullopt;
  const bool given = norm(a.lineDirection) > 0.0;
  std::optional<LineTrack> track;
  for (const FeedSpec& f : s.feeds)
    if (!track && f.path == "line") {
      // The feed's path as buildFeeds() makes it (a line: origin, direction, speed).
      NozzlePath path;
      path.kind = NozzlePath::Kind::Line;
      path.origin = f.origin;
      path.direction = f.direction;
      path.speed = f.pathSpeed;
      track = lineTrackOf(path, f.start, f.stop, t);
    } else if (!track && f.path == "raster") {
      // A raster patch is measured as one wide track along its passes (docs/printing.md "A
      // raster patch"): the centre line halfway between the first and the last pass, the
      // along range the length of a pass as far as the first pass has gone by t.
      const Vec3 u = f.direction / norm(f.direction);
      const Vec3 side = f.step - dot(f.step, u) * u;
      const Vec3 v = side / norm(side);
      const Vec3 centre = f.origin + (0.5 * static_cast<double>(f.passes - 1) * f.pitch) * v;
      const double open = std::min(t, f.stop) - f.start;
      const double done = open > 0.0 ? std::min(f.width, f.pathSpeed * open) : 0.0;
      track = LineTrack{
          .direction = u, .point = centre, .passed = std::make_pair(centre, centre + done * u)};
    }
  // "auto" with a feed moving normal to the substrate: no track (the reader refused "on").
  if (track && !given && !inSubstratePlane(track->direction, substrateNormal)) return std::nullopt;
  if (!track) {
    if (!given) return std::nullopt;
    track = LineTrack{.direction = a.lineDirection, .point = {}, .passed = std::nullopt};
  }
  if (given) track->direction = a.lineDirection;
  if (a.linePoint) track->point = *a.linePoint;
  // A track along a periodic axis that the nozzle has covered for a whole period (a long print,
  // docs/printing.md): the deposit is wrapped into the box, so the range is the covered cells'
  // extent (the whole period) rather than the nozzle's unwrapped one.
  if (track->passed && s.domain && s.domain->anyPeriodic()) {
    const Vec3 d = track->direction / norm(track->direction);
    const double c[3] = {d.x, d.y, d.z};
    const Vec3 l = s.domain->hi - s.domain->lo;
    const double len[3] = {l.x, l.y, l.z};
    const double covered = norm(track->passed->second - track->passed->first);
    for (std::size_t k = 0; k < 3; ++k)
      if (s.domain->periodic[k] && std::abs(c[k]) > 1.0 - 1e-12 && covered >= len[k])
        track->passed.reset();
  }
  return track;
}

BuiltScenario buildModel(const Scenario& s) {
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
  for (std::size_t k = 0; k < s.walls.size(); ++k) {
    const WallSpec& w = s.walls[k];
    Wall wall{.plane = Plane{.point = w.point, .normal = w.normal},
              .species = speciesId(s, names, w.species),
              .temperature = w.temperature,
              .shape = w.shape,
              .box = Box{w.lo, w.hi}};
    if (w.shape == WallShape::Mesh) wall.mesh = readMesh(s, k, b);
    b.model.walls.push_back(std::move(wall));
  }
  b.model.lorentz.electricMap = readFieldMap(s, s.electricMap, "electric.E_map", b);
  b.model.lorentz.magneticMap = readFieldMap(s, s.magneticMap, "electric.B_map", b);
  // The deposit's height map and footprint are over the substrate plane (docs/substrates.md).
  if (!s.walls.empty()) {
    const std::size_t k = std::min<std::size_t>(s.analysis.substrateWall, s.walls.size() - 1);
    if (s.walls[k].shape != WallShape::Plane)
      throw ScenarioError(s.fileName + ":" + std::to_string(s.walls[k].line) +
                          ": analysis.substrate_wall: walls[" + std::to_string(k) + "] is a " +
                          (s.walls[k].shape == WallShape::Box ? "box" : "mesh") +
                          "; accepted: the index of a wall with shape = \"plane\" (the "
                          "substrate of the height map; docs/substrates.md)");
  }
  b.neighbors = s.neighbors;
  if (s.domain && s.domain->anyPeriodic()) {
    b.neighbors.periodic.axes = s.domain->periodic;
    b.neighbors.periodic.lo = s.domain->lo;
    b.neighbors.periodic.hi = s.domain->hi;
    // Boxes and meshes meet a sphere by its image nearest them (geometry/wall.hpp).
    for (Wall& w : b.model.walls) {
      if (w.shape == WallShape::Plane) continue;
      const Vec3 lo = w.shape == WallShape::Box ? w.box.lo : w.mesh->lo();
      const Vec3 hi = w.shape == WallShape::Box ? w.box.hi : w.mesh->hi();
      w.imageCentre = 0.5 * (lo + hi);
      const Vec3 l = s.domain->hi - s.domain->lo;
      w.period = {s.domain->periodic[0] ? l.x : 0.0, s.domain->periodic[1] ? l.y : 0.0,
                  s.domain->periodic[2] ? l.z : 0.0};
    }
  }
  b.implicit = s.implicit;
  b.implicitParams = s.implicitParams;
  b.verletDt = s.verletDt;
  b.duration = s.duration;
  b.outputInterval = s.outputInterval;
  return b;
}

namespace {

/// [[feed]] as the core's FeedParams (species by id, [charge], the seed + the feed's index),
/// each checked by constructing its Feed.
void buildFeeds(const Scenario& s, BuiltScenario& b) {
  const SpeciesIds names = speciesIds(s);
  for (std::size_t k = 0; k < s.feeds.size(); ++k) {
    const FeedSpec& f = s.feeds[k];
    FeedParams p;
    NozzlePath& path = p.path;
    path.kind = f.path == "fixed"    ? NozzlePath::Kind::Fixed
                : f.path == "line"   ? NozzlePath::Kind::Line
                : f.path == "raster" ? NozzlePath::Kind::Raster
                                     : NozzlePath::Kind::Polyline;
    path.origin = f.path == "fixed" ? f.position : f.origin;
    path.direction = f.direction;
    path.step = f.step;
    path.speed = f.pathSpeed;
    path.width = f.width;
    path.pitch = f.pitch;
    path.passes = f.passes;
    path.points = f.points;
    path.speeds = f.speeds;
    p.exit = f.exit == "disk" ? FeedParams::Exit::Disk : FeedParams::Exit::Rectangle;
    p.exitRadius = f.radius;
    p.exitSizeA = f.sizeA;
    p.exitSizeB = f.sizeB;
    p.axis = f.axis;
    p.speed = f.speed;
    p.speedSpread = f.speedSpread;
    p.coneAngle = f.coneAngle * std::numbers::pi / 180.0;
    p.addNozzleVelocity = f.addNozzleVelocity;
    p.start = f.start;
    p.stop = f.stop;
    p.maxAttempts = f.maxAttempts;
    p.chargeRule = s.chargeRule;
    p.qbar = s.qbar;
    if (hasChargeLaws(s))
      for (std::size_t j = 0; j < s.species.size(); ++j)
        p.speciesCharge.push_back(chargeLawOf(s, j));
    p.temperature = s.particleTemperature;
    p.seed = s.seed + k;
    for (std::size_t mi = 0; mi < f.members.size(); ++mi) {
      const FeedMemberSpec& m = f.members[mi];
      FeedMember fm;
      fm.species = speciesId(s, names, m.species);
      fm.radius = m.radius;
      try { // what the store will check when the feed inserts one (the run would fail there)
        ParticleSpec one;
        one.radius = m.radius;
        one.species = fm.species;
        ParticleStore().add(one, b.species);
      } catch (const InvalidArgument& e) {
        memberMassError(s, f.line,
                        "feed[" + std::to_string(k) + "].members[" + std::to_string(mi) + "]",
                        m.species, b.species[fm.species].density, m.radius, e.what());
      }
      fm.countRate = m.byMass
                         ? countRateOfMassRate(m.massRate, b.species[fm.species].density, m.radius)
                         : m.countRate;
      fm.sign = m.sign;
      p.members.push_back(fm);
    }
    try {
      (void)Feed(p, b.species);
    } catch (const InvalidArgument& e) {
      throw ScenarioError(s.fileName + ":" + std::to_string(f.line) + ": feed[" +
                          std::to_string(k) + "]: " + e.what());
    }
    b.feeds.push_back(std::move(p));
  }
}

} // namespace

BuiltScenario build(const Scenario& s) {
  BuiltScenario b = buildModel(s);
  const SpeciesIds names = speciesIds(s);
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
    checkRsaWork(s, k); // a packing that cannot finish, or not in minutes
  }
  // What the run will allocate, from the counts alone: refused before packing what cannot fit
  // (1e8 particles under a 4 GB limit ended in std::bad_alloc after half a minute).
  checkMemory(s, 0);
  for (std::size_t k = 0; k < s.rsa.size(); ++k) {
    const RsaSource& r = s.rsa[k];
    const std::string where =
        s.fileName + ":" + std::to_string(r.line) + ": particles.rsa[" + std::to_string(k) + "]: ";
    const PackingRegion region = r.region == "cylinder"
                                     ? PackingRegion::cylinderX(r.centre, r.radius, r.length)
                                     : PackingRegion::box(0.5 * (r.lo + r.hi), r.hi - r.lo);
    std::vector<double> radii;
    std::vector<std::uint32_t> ids;
    for (const RsaMember& m : r.members) {
      radii.insert(radii.end(), m.count, m.radius);
      ids.insert(ids.end(), m.count, speciesId(s, names, m.species));
    }
    RsaResult res;
    try {
      res = rsaPack(radii, region,
                    RsaParams{.seed = s.seed + k,
                              .maxAttemptsPerSphere = r.maxAttempts,
                              .maxTotalAttempts = static_cast<std::size_t>(2.0 * kMaxRsaAttempts)});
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
        const RsaMember& mem = r.members[m];
        memberMassError(s, r.line,
                        "particles.rsa[" + std::to_string(k) + "].members[" + std::to_string(m) +
                            "]",
                        mem.species, b.species[p.species].density, mem.radius, e.what());
      }
    }
  }
  if (!s.csvPath.empty()) {
    const std::size_t before = b.particles.size();
    readCsv(s, b);
    sources.push_back({b.particles.size(), "particles.csv"});
    checkMemory(s, b.particles.size() - before);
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
  buildFeeds(s, b);
  if (b.particles.size() == 0 && b.feeds.empty())
    throw ScenarioError(s.fileName + ": particles: the sources give no particle; accepted: at "
                                     "least one particle");
  if (hasChargeLaws(s)) {
    // Per-species laws or a spread (docs/fields.md): each particle's draw from (seed, id).
    std::vector<ChargeLaw> laws;
    for (std::size_t j = 0; j < s.species.size(); ++j) laws.push_back(chargeLawOf(s, j));
    try {
      assignCharges(b.particles, laws, s.seed);
    } catch (const InvalidArgument& e) {
      throw ScenarioError(s.fileName + ": charge (with the [[species]] charge keys): " + e.what() +
                          "; accepted: laws that give every particle a finite charge");
    }
  } else
    try {
      assignCharges(b.particles, s.chargeRule, s.qbar);
    } catch (const InvalidArgument& e) {
      // qbar times a huge mass or area: not a finite charge.
      throw ScenarioError(s.fileName +
                          (s.chargeLine > 0 ? ":" + std::to_string(s.chargeLine) : "") +
                          ": charge: qbar = " + detail::concat(s.qbar) + " (rule \"" +
                          schema::nameOf(kChargeRules, s.chargeRule) + "\"): " + e.what() +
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
