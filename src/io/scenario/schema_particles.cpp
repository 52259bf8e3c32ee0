// The scenario schema, the particle sections: [scenario], the [[species]] name, [particles] and its
// sources, [charge], [[feed]], [[walls]]. Keys: docs/scenario.md.
#include "scenario_internal.hpp"

#include "electrodem/io/stl.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

namespace electrodem::io {

using namespace schema;
using namespace internal;

namespace internal {

const Names<ChargeRule> kChargeRules{{"per_particle", ChargeRule::PerParticle},
                                     {"per_unit_mass", ChargeRule::PerUnitMass},
                                     {"per_unit_area", ChargeRule::PerUnitArea}};

} // namespace internal

namespace {

const Names<ChargeSpread> kChargeSpreads{{"normal", ChargeSpread::Normal},
                                         {"uniform", ChargeSpread::Uniform}};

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

} // namespace

namespace internal {

std::optional<Vec3> safeDirection(const Vec3& v) {
  const double big = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
  if (!(big > 0.0) || !std::isfinite(big)) return std::nullopt;
  if (big >= 1e-150 && big <= 1e150) return v;
  // Component by component: Vec3's operator/ multiplies by 1 / big, inf for big = 5e-324.
  const Vec3 scaled{v.x / big, v.y / big, v.z / big};
  const double length = norm(scaled); // in [1, sqrt(3)]
  return Vec3{scaled.x / length, scaled.y / length, scaled.z / length};
}

} // namespace internal

namespace {

const std::string kNameRule = "1 to " + std::to_string(kMaxNameChars) +
                              " characters from A-Z a-z 0-9 _ - ., the first a letter or a "
                              "digit (the name is the output folder out/<name>)";

} // namespace

namespace internal {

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
                         "finite and > 0 [s] (default duration / 7: the paper's 8 frames)", "s");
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

} // namespace internal

namespace {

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

} // namespace

namespace internal {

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

} // namespace internal

namespace {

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

} // namespace

namespace internal {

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
                  r.number("count_rate", std::nullopt, nonNegative, "finite and >= 0 [1/s]", "1/s");
            else
              m.massRate = r.number("mass_rate", std::nullopt, nonNegative,
                                    "finite and >= 0 [kg/s]", "kg/s");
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

} // namespace internal

namespace {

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

} // namespace

namespace internal {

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

} // namespace internal

namespace {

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

} // namespace

namespace internal {

const std::vector<Field<WallSpec>>& wallFields() {
  static const std::vector<Option<WallSpec>> shapes = wallShapes();
  static const std::vector<Field<WallSpec>> f{
      shapeField(shapes),
      string<WallSpec>("species", mem(&WallSpec::species),
                       {"-", "the wall's species (its stiffness, friction, ...)"}, true),
      number<WallSpec>("temperature", mem(&WallSpec::temperature), positive, "finite and > 0 [K]",
                       {"K", "wall temperature (thermal softening)"}),
      boolean<WallSpec>("grounded", mem(&WallSpec::grounded),
                        {"-", "a grounded conductor: a touching particle's charge decays with its "
                              "species' `charge_relaxation_time` ([charging], docs/model.md §5)"}),
  };
  return f;
}

} // namespace internal

namespace {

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

} // namespace

} // namespace electrodem::io
