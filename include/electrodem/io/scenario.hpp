#pragma once
// Scenario files (TOML): parse, validate, derive, echo (keys in docs/scenario.md).
//
// parseScenario() reads every key into a Scenario with the defaults filled in (the library's C++
// defaults, which are the paper's values, docs/model.md §10). Each key is declared once, in the
// schema (src/io/scenario/, src/io/laws.cpp; io/schema.hpp documents it). Unknown keys at any
// level, wrong types, missing required keys, out-of-range values and bad enum strings throw
// ScenarioError naming the file, the line, the key, the bad value and what is accepted.
// resolvedToml() writes the Scenario back with every parameter as used; parsing that text gives the
// same Scenario. build() makes what a run needs (species, particles, force model, integrator
// settings).
#include "electrodem/core/error.hpp"
#include "electrodem/core/vec3.hpp"
#include "electrodem/force/force_model.hpp"
#include "electrodem/integrate/implicit_staggered.hpp"
#include "electrodem/integrate/integrator.hpp"
#include "electrodem/io/input_file.hpp" // ScenarioError, InputFileDigest
#include "electrodem/io/vtk_xml.hpp"
#include "electrodem/neighbor/neighbor_list.hpp"
#include "electrodem/sim/charging.hpp"
#include "electrodem/sim/conductivity.hpp"
#include "electrodem/sim/deposit.hpp"
#include "electrodem/sim/diagnose.hpp"
#include "electrodem/sim/feed.hpp"
#include "electrodem/sim/line_metrics.hpp"
#include "electrodem/state/particles.hpp"
#include "electrodem/state/species.hpp"

#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace electrodem::io {

/// One entry of [[particles.rsa]].members.
struct RsaMember {
  std::string species;
  std::size_t count = 0;
  double radius = 0.0;
};

/// [[particles.rsa]]: random sequential addition in a cylinder (axis x) or a box.
struct RsaSource {
  std::string region = "cylinder"; ///< "cylinder" or "box"
  Vec3 centre{3.5, 0.0, 0.0};      ///< cylinder
  double radius = 1.0;             ///< cylinder
  double length = 8.0;             ///< cylinder, along x
  Vec3 lo, hi;                     ///< box corners
  std::vector<RsaMember> members;
  std::size_t maxAttempts = 100000; ///< candidate positions per sphere
  Vec3 velocity{-1.0, 0.0, 0.0};
  int line = 0; ///< source line, for build-time errors
};

/// One entry of [[feed]].members: a species with its radius and rate (exactly one of
/// count_rate and mass_rate).
struct FeedMemberSpec {
  std::string species;
  double radius = 0.0;
  double countRate = 0.0; ///< [1/s]
  double massRate = 0.0;  ///< [kg/s]
  bool byMass = false;    ///< mass_rate was given
  int sign = +1;
};

/// [[feed]] (docs/printing.md): a nozzle on a path emitting particles over time.
struct FeedSpec {
  std::string exit = "disk";       ///< "disk" or "rectangle"
  double radius = 0.0;             ///< disk [m]
  double sizeA = 0.0, sizeB = 0.0; ///< rectangle sides [m]
  Vec3 axis{-1.0, 0.0, 0.0};       ///< the exit velocity's direction (the paper's -x)
  double speed = 0.0, speedSpread = 0.0, coneAngle = 0.0; ///< [m/s], [m/s], [deg]
  bool addNozzleVelocity = false;
  double start = 0.0, stop = std::numeric_limits<double>::infinity();
  std::size_t maxAttempts = 100;
  std::string path = "fixed";                         ///< "fixed", "line", "raster", "polyline"
  Vec3 position;                                      ///< fixed
  Vec3 origin;                                        ///< line, raster: the start
  Vec3 direction{0.0, 1.0, 0.0}, step{0.0, 0.0, 1.0}; ///< line and raster; raster
  double pathSpeed = 0.0, width = 0.0, pitch = 0.0;   ///< line, raster; raster; raster
  std::size_t passes = 1;                             ///< raster
  std::vector<Vec3> points;                           ///< polyline
  std::vector<double> speeds;                         ///< polyline
  std::vector<FeedMemberSpec> members;
  int line = 0;
};

/// One entry of [[particles.inline]].
struct InlineParticle {
  Vec3 position, velocity, angularVelocity;
  double radius = 0.0;
  std::string species;
  int sign = +1;
  double temperature = 300.0; ///< default: [thermal].temperature
  int line = 0;
};

/// A field map key group of [electric] (E_map... or B_map..., docs/fields.md): the file is
/// read by build(), its digest recorded (docs/checkpoint.md).
struct FieldMapSpec {
  std::string path;   ///< absolute; empty: no map
  double scale = 1.0; ///< multiplies every value read
  std::string array;  ///< .vti: the PointData array's name; empty: the only 3-component one
  FieldMap::Outside outside = FieldMap::Outside::Zero;
  int line = 0; ///< of [electric] (build-time messages)
};

/// A [[species]] table's charge keys (charge_rule, qbar, charge_spread, charge_spread_kind):
/// each unset one is [charge]'s.
struct SpeciesChargeSpec {
  std::optional<ChargeRule> rule;
  std::optional<double> qbar, spread;
  std::optional<ChargeSpread> kind;
};

struct WallSpec {
  WallShape shape = WallShape::Plane; ///< docs/substrates.md
  Vec3 point{-2.0, 0.0, 0.0};
  Vec3 normal{1.0, 0.0, 0.0};
  Vec3 lo{-1.0, -1.0, -1.0}, hi{0.0, 1.0, 1.0}; ///< box
  std::string meshPath;                         ///< mesh: the STL file, absolute
  double scale = 1.0;                           ///< mesh: vertex = scale * v + translate [m]
  Vec3 translate{};
  std::string species;
  double temperature = 300.0;
  bool grounded = false;
  int line = 0; ///< of the [[walls]] table (messages)
};

/// [[species_pairs]]: explicit parameters of one species pair, replacing the combination
/// rule's values (SpeciesTable::setPair). `params` holds the combined values with the keys
/// the file gives written over them.
struct SpeciesPairSpec {
  std::string a, b;
  PairParams params{};
  int line = 0;
};

/// [analysis]: the measures of the deposit (docs/analysis.md). One struct, so that further
/// analyses add their keys here.
struct AnalysisSettings {
  double cellSize = 0.0;          ///< DepositOptions::cellSize [m] (0: automatic)
  double depositGap = 0.1;        ///< DepositOptions::depositGap [radii]
  std::size_t substrateWall = 0;  ///< DepositOptions::substrateWall, ConductivityOptions's
  bool conductivity = false;      ///< compute sigma* at the end of `run`
  std::size_t dropletMinSize = 2; ///< ClusterTrackingOptions::minSize (clusters.csv)
  /// Axis, electrodes, tolerances (substrateWall and cellSize are copied from above on use:
  /// conductivityOptions()).
  ConductivityOptions conductivityOptions;
  /// Printed-line metrics (docs/printing.md "Printed-line metrics"): auto is on when a
  /// [[feed]] has a line path not normal to the substrate.
  enum class LineMode { Auto, On, Off };
  LineMode line = LineMode::Auto;
  /// The track's direction; zero: the first line feed's direction.
  Vec3 lineDirection{};
  /// A point of the track's centre line; unset: the first line feed's origin.
  std::optional<Vec3> linePoint;
  LineOptions lineOptions; ///< fraction, slice length, trim, bin width
};

/// Everything a scenario file says, defaults filled in.
struct Scenario {
  std::string fileName; ///< as given to parseScenario (messages, relative CSV paths)
  // [scenario]
  std::string name;
  double duration = 1.0;
  double outputInterval = 1.0 / 7.0;
  std::uint64_t seed = 1;
  // [[species]]
  std::vector<Species> species;
  std::vector<SpeciesPairSpec> speciesPairs;
  // [particles]
  std::vector<RsaSource> rsa;
  std::vector<InlineParticle> inlineParticles;
  std::string csvPath; ///< empty: none
  /// particles.allow_overlap: accept initial particle-particle or particle-wall overlaps
  /// (pre-compressed states); false rejects them with the two sources named.
  bool allowOverlap = false;
  // [[feed]]
  std::vector<FeedSpec> feeds;
  // [charge]
  ChargeRule chargeRule = ChargeRule::PerUnitArea;
  double qbar = 100.0;
  double chargeSpread = 0.0; ///< [charge] charge_spread: every species' default
  ChargeSpread chargeSpreadKind = ChargeSpread::Normal;
  int chargeLine = 0; ///< of the [charge] table (build-time messages; 0: none)
  /// Per species (the index of s.species): its overrides of [charge].
  std::vector<SpeciesChargeSpec> speciesCharge;
  /// [electric] E_map..., B_map...
  FieldMapSpec electricMap, magneticMap;
  // [[walls]]
  std::vector<WallSpec> walls;
  // [contact] [bond] [thermal] [near_field] [electric] [coulomb] [drag] [gravity]; walls
  // empty here, and the Coulomb law's grounded plane unset (build() sets it)
  ForceModel model;
  /// [coulomb] images = "grounded_substrate": the [analysis] substrate_wall plane is a
  /// grounded conductor, its images act.
  bool coulombImages = false;
  int coulombLine = 0;                ///< of the [coulomb] table (build-time messages; 0: none)
  ChargingModel charging;             ///< [charging]
  double particleTemperature = 300.0; ///< [thermal].temperature
  // [integrator]
  bool implicit = true;
  ImplicitParams implicitParams;
  double verletDt = 1.0e-5; ///< integrator.dt's default
  // [neighbors]
  NeighborSettings neighbors;
  // [domain]: the box every particle centre must stay in (none: no bound)
  std::optional<DomainBox> domain;
  int domainLine = 0; ///< of the [domain] table (build-time messages)
  // [analysis]
  AnalysisSettings analysis;
  // [output]
  VtkFormat vtkFormat = VtkFormat::Ascii; ///< the VTK files' arrays (frames, nozzle, field)
  /// What the reader dropped and the user should hear of (a --set that switched a law or
  /// an option drops the former choice's keys from the file); the CLI prints each line.
  std::vector<std::string> warnings;
};

/// Parses and validates scenario text. fileName is used in messages (and to resolve a
/// relative particles.csv path at build()). overrides are "key.path=value" strings (the
/// CLI's --set), applied to the TOML before validation and checked like the file: the value
/// is parsed as TOML (a bare word is taken as a string); arrays of tables are indexed as
/// "species[1].density" or "species.1.density".
Scenario parseScenario(std::string_view text, std::string_view fileName,
                       std::span<const std::string> overrides = {});
/// Reads the file and parses it. Throws ScenarioError when it cannot be read.
Scenario loadScenario(const std::string& path, std::span<const std::string> overrides = {});

/// Where a --set key path lands in scenario text, found as the override finds it. `path`
/// spells it canonically (keys joined by '.', indices as [i] without leading zeros, an array
/// of tables of one entry addressed without an index given its [0]), so the spellings of one
/// key (species[0].density, species.0.density, species.density with one species) give one
/// path; `value` is the value there as TOML text, none when the text has no such key. Throws
/// ScenarioError for text that is not TOML or a malformed key path.
struct ScenarioKey {
  std::string path;
  std::optional<std::string> value;
};
ScenarioKey findScenarioKey(std::string_view text, std::string_view fileName,
                            std::string_view keyPath);

/// Every parameter as used, defaults filled in, as TOML; parseScenario() of it gives back
/// the same Scenario (and the same resolvedToml()).
std::string resolvedToml(const Scenario& s);

/// The charge law of species k: its [[species]] charge keys, else [charge]'s.
ChargeLaw chargeLawOf(const Scenario& s, std::size_t k);

/// The conductivity options of [analysis] with its substrate_wall and cell_size filled in.
ConductivityOptions conductivityOptions(const AnalysisSettings& a);
/// The deposit metrics' options of [analysis]: substrate_wall, cell_size, deposit_gap (the
/// nozzle axis is the run's, set by depositSetup()).
DepositOptions depositOptions(const AnalysisSettings& a);

/// The track of the printed-line metrics at time t ([analysis] line_*, the substrate's
/// normal): the keys' direction
/// and point over the first line feed's; nullopt when the metrics are off (line = "off", or
/// "auto" without a line feed whose direction lies partly in the substrate plane). The
/// along-track range is where that feed's nozzle passed by t (none: the deposit's extent).
std::optional<LineTrack> lineTrack(const Scenario& s, const Vec3& substrateNormal, double t);

/// What a run needs.
struct BuiltScenario {
  std::string name;
  SpeciesTable species;
  ParticleStore particles;
  ForceModel model; ///< walls included
  NeighborSettings neighbors;
  bool implicit = true;
  ImplicitParams implicitParams;
  double verletDt = 0.0;
  double duration = 0.0;
  double outputInterval = 0.0;
  std::vector<double> rsaVolumeFractions; ///< one per [[particles.rsa]]
  std::optional<DomainBox> domain;        ///< [domain] (none: no bound)
  ChargingModel charging;                 ///< [charging]
  /// [[feed]]: the particle sources, species and [charge] rule resolved (Feed's parameters).
  std::vector<FeedParams> feeds;
  /// Every file build() read, with a digest of exactly the bytes it used (today only
  /// particles.csv, role "particles.csv"): a resumed run compares them.
  std::vector<InputFileDigest> inputFiles;
  /// What build() found legal but worth saying before a run (a gyration that velocity
  /// Verlet's step does not resolve): printed and logged by `electrodem run`.
  std::vector<std::string> warnings;

  /// ImplicitStaggered or VelocityVerlet as the scenario says.
  std::unique_ptr<Integrator> makeIntegrator() const;
};

/// Packs and assembles the particles (RSA, CSV, inline; in that order), assigns charges.
/// Throws ScenarioError (e.g. RSA could not place every sphere: count placed and packing
/// fraction reached; a bad CSV row: file and line).
BuiltScenario build(const Scenario& s);
/// build() without the particles (no packing, no CSV read): the species, the force model with
/// its walls, the lists' settings and the integrator's, for a state that comes from elsewhere
/// (`electrodem analyze` reads it from a saved frame).
BuiltScenario buildModel(const Scenario& s);

} // namespace electrodem::io
