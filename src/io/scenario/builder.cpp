// Scenario files: the builder, a Scenario into the species, walls, particles, feeds and integrator
// of a run (BuiltScenario). Keys: docs/scenario.md.
#include "scenario_internal.hpp"

#include "electrodem/io/field_map.hpp"
#include "electrodem/io/input_file.hpp"
#include "electrodem/io/particle_csv.hpp"
#include "electrodem/io/resources.hpp"
#include "electrodem/io/stl.hpp"

#include "electrodem/integrate/velocity_verlet.hpp"
#include "electrodem/neighbor/neighbor_list.hpp"
#include "electrodem/packing/rsa_packing.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <memory>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

namespace electrodem::io {

using namespace schema;
using namespace internal;

namespace {

std::uint32_t speciesId(const Scenario& s, const SpeciesIds& ids, const std::string& name) {
  const auto it = ids.find(name);
  if (it == ids.end())
    throw ScenarioError(s.fileName + ": unknown species \"" + echoed(name) + "\"");
  return static_cast<std::uint32_t>(it->second);
}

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

/// "file:line: key: ", the line left out when unknown (appended piece by piece: GCC 12's
/// -Wrestrict misfires on ":" + std::to_string(line) here).
std::string whereIn(const std::string& file, int line, std::string_view key) {
  std::string w = file;
  if (line > 0) {
    w += ':';
    w += std::to_string(line);
  }
  w += ": ";
  w += key;
  w += ": ";
  return w;
}

/// A field map's file (E_map or B_map) as a FieldMap, scaled; its digest joins the recorded
/// inputs (docs/checkpoint.md), so a resume after the file changed is refused.
std::shared_ptr<const FieldMap> readFieldMap(const Scenario& s, const FieldMapSpec& spec,
                                             const std::string& key, BuiltScenario& b) {
  if (spec.path.empty()) return nullptr;
  const std::string where = whereIn(s.fileName, spec.line, key);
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
  const std::string where = whereIn(s.fileName, s.domainLine, "domain.periodic");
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

DepositOptions depositOptions(const AnalysisSettings& a) {
  DepositOptions o;
  o.substrateWall = a.substrateWall;
  o.cellSize = a.cellSize;
  o.depositGap = a.depositGap;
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

namespace {

// [coulomb] images = "grounded_substrate": the substrate wall's plane (checked a plane above
// when there are walls). The open-space sum has no periodic images: refused with a periodic
// [domain].
void setGroundedPlane(const Scenario& s, BuiltScenario& b) {
  if (!b.model.coulomb.enabled) return;
  const std::string where = whereIn(s.fileName, s.coulombLine, "coulomb");
  const bool slab = b.model.coulomb.sum == CoulombSum::EwaldSlab;
  const int periodic =
      s.domain
          ? static_cast<int>(std::count(s.domain->periodic.begin(), s.domain->periodic.end(), true))
          : 0;
  if (!slab && periodic > 0)
    throw ScenarioError(where + "enabled = true with a periodic [domain]: the direct and tree sums "
                                "over all charges are of open space, not of a periodic array; "
                                "accepted: sum = \"ewald_slab\" (two periodic axes), a [domain] "
                                "without periodic axes, or [coulomb] enabled = false");
  if (slab && periodic != 2)
    throw ScenarioError(where + "sum = \"ewald_slab\" with " + std::to_string(periodic) +
                        " periodic axes; accepted: a [domain] periodic along exactly two axes "
                        "(the third is the slab's, normal to the substrate)");
  if (slab && !s.coulombImages)
    throw ScenarioError(where + "sum = \"ewald_slab\" with images = \"none\": the slab sum needs "
                                "neutral sources; accepted: images = \"grounded_substrate\"");
  if (!s.coulombImages) return;
  if (s.walls.empty())
    throw ScenarioError(where + "images = \"grounded_substrate\" without a wall; accepted: a "
                                "[[walls]] plane as the substrate ([analysis] substrate_wall), "
                                "or images = \"none\"");
  const Plane& plane = b.model.walls[s.analysis.substrateWall].plane;
  // A plane cannot cut a periodic axis ([[walls]] refuses it): under "ewald_slab" its normal
  // is the non-periodic axis, the slab's.
  b.model.coulomb.groundedPlane = GroundedPlane{.point = plane.point, .normal = plane.normal};
}

} // namespace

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
              .grounded = w.grounded,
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
  setGroundedPlane(s, b);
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

namespace {

// Velocity Verlet turns a gyration by 4 atan(omega dt / 4) per step (docs/model.md §5,
// "Velocity Verlet and B"): stable and speed-keeping at any dt, but 2 % short of omega dt
// at omega dt = 1 and more beyond. Said for the scenario's fastest gyration (|q| |B| / m with
// |B| the uniform field's plus the map's largest value); feeds' particles come later.
void warnUnresolvedGyration(BuiltScenario& b, const std::vector<SourceRange>& sources) {
  const LorentzLaw& l = b.model.lorentz;
  if (b.implicit || !l.magneticActive()) return;
  double bMax = norm(l.magnetic);
  if (l.magneticMap) {
    double most = 0.0;
    for (const Vec3& v : l.magneticMap->values) most = std::max(most, norm(v));
    bMax += most;
  }
  const ParticleStore& ps = b.particles;
  double omega = 0.0;
  std::size_t fastest = 0;
  for (std::size_t i = 0; i < ps.size(); ++i)
    if (const double w = std::abs(ps.charge(i)) * bMax / ps.mass(i); w > omega) {
      omega = w;
      fastest = i;
    }
  const double turn = omega * b.verletDt;
  if (!(turn > 1.0)) return;
  const auto num = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g", v);
    return std::string(buf);
  };
  const double shortfall = 1.0 - 4.0 * std::atan(0.25 * turn) / turn;
  b.warnings.push_back(
      "[integrator] dt = " + num(b.verletDt) +
      " s with a magnetic field: " + sourceOf(sources, fastest) +
      " gyrates at |q| |B| / m = " + num(omega) + " rad/s, omega dt = " + num(turn) +
      "; velocity Verlet's Boris rotation stays stable and keeps |v|, but "
      "turns " +
      num(100.0 * shortfall) + " % less than omega dt per step; a resolved gyration needs dt <= " +
      num(1.0 / omega) + " s (omega dt <= 1: under 2 %) or the implicit scheme");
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
  warnUnresolvedGyration(b, sources);
  b.domain = s.domain;
  b.charging = s.charging;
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
