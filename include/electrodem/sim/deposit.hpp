#pragma once
// Measures of the deposit on the substrate: what is deposited (on the substrate), attached (in
// a cluster held by it) and in flight per species, the transfer efficiency, the footprint, a height
// map, thickness, roughness, coverage, bonded fraction and largest overlap. Pure computation, no
// I/O; formulas in docs/analysis.md.
#include "electrodem/core/vec3.hpp"

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace electrodem {

class System;
class ParticleStore;
struct StateAnalysis;
struct Wall;

/// What computeDeposit() needs beyond the state.
struct DepositOptions {
  /// The wall whose plane is the substrate plane of the footprint and height map (every wall
  /// is a root of the contact graph). Ignored when the model has no walls.
  std::size_t substrateWall = 0;
  /// A point of the nozzle axis (normal to the substrate); unset: the present centre of mass
  /// of all particles (the driver passes the initial one).
  std::optional<Vec3> axisPoint;
  /// Grid cell edge h [m]; 0: a quarter of the smallest deposited radius. Enlarged when the
  /// grid would exceed kMaxDepositCellsPerSide along an edge.
  double cellSize = 0.0;
  /// A particle rests on a wall (is deposited) when the gap between its surface and the wall
  /// is at most depositGap times its radius (docs/analysis.md "Deposited, attached, in
  /// flight"); 0: only when touching it.
  double depositGap = 0.1;
};

/// Largest number of grid cells along one edge of the height map (memory bound).
inline constexpr std::size_t kMaxDepositCellsPerSide = 1024;

/// The height map: cells of edge h over the rectangle [u0, u0 + nu h] x [v0, v0 + nv h] of
/// the substrate plane's coordinates (u, v) (docs/analysis.md); height[iu + nu iv] is the
/// largest height above the plane of a deposited sphere's surface over the cell centre, 0 for
/// an uncovered cell.
struct HeightMap {
  double u0 = 0.0, v0 = 0.0, h = 0.0;
  std::size_t nu = 0, nv = 0;
  std::vector<double> height;
  std::vector<std::uint8_t> covered; ///< 1 where some deposited disk covers the cell centre
};

/// The measures of one state (docs/analysis.md defines each).
struct DepositMetrics {
  bool hasSubstrate = false; ///< false without walls: nothing can deposit
  double depositGap = 0.0;   ///< DepositOptions::depositGap of the measurement
  // Per species (index of the species table), docs/analysis.md "Deposited, attached, in flight":
  // deposited (resting on or bonded to a wall) is a subset of attached (in a cluster that holds
  // a deposited particle); in flight is the rest.
  std::vector<std::size_t> depositedCount, attachedCount, inFlightCount;
  std::vector<double> depositedMass, attachedMass, inFlightMass; ///< [kg]
  /// Particles lost from the domain: set by the caller (the run's counter, with [domain]
  /// on_exit = "remove" only).
  std::optional<std::uint64_t> lost;
  // Footprint on the substrate plane.
  Vec3 planeOrigin, planeU, planeV, planeNormal; ///< the plane's frame
  double footprintArea = 0.0;                    ///< [m^2], grid estimate
  double footprintAreaBound = 0.0;               ///< bound of its discretisation error [m^2]
  double radiusOfGyration = 0.0;                 ///< [m] of the covered cells
  double centroidU = 0.0, centroidV = 0.0;       ///< footprint centroid in (u, v) [m]
  double axisU = 0.0, axisV = 0.0;               ///< the axis point in (u, v) [m]
  double centroidOffset = 0.0;                   ///< |centroid - axis| [m]
  // Thickness from the height map.
  double meanThickness = 0.0, maxThickness = 0.0, roughness = 0.0; ///< [m]
  double coverage = 0.0; ///< covered cells / cells of the grid rectangle
  // Packing (docs/analysis.md "Packing fraction").
  /// Volume of the union of the deposited spheres above the plane, by the height map's grid
  /// (overlaps counted once) [m^3]
  double solidVolume = 0.0;
  /// Sum of the deposited spheres' volumes above the plane (overlaps counted twice) [m^3];
  /// sphereVolume / solidVolume - 1 measures the interpenetration.
  double sphereVolume = 0.0;
  double envelopeVolume = 0.0; ///< volume under the height map, sum_c H_c h^2 [m^3]
  /// Bound of envelopeVolume's error from the covered cells: footprintAreaBound * H_max [m^3]
  double envelopeVolumeBound = 0.0;
  double packingFraction = 0.0; ///< solidVolume / envelopeVolume (0 when nothing deposited)
  // Composition per species (docs/analysis.md "Mass fractions").
  /// The feed per species [kg]: the present deposited + in-flight masses unless setFeed()
  std::vector<double> feedMass;
  /// M_att(s) / F(s): the share of the feed that ended in the deposit (NaN for no feed)
  std::vector<double> transferEfficiency;
  double totalTransferEfficiency = 0.0;    ///< sum M_att / sum F (NaN for no feed)
  std::vector<double> depositMassFraction; ///< M_att(s) / sum M_att (0 when nothing attached)
  std::vector<double> feedMassFraction;    ///< feed(s) / sum feed
  /// depositMassFraction / feedMassFraction (NaN where a fraction is 0 in the feed or
  /// nothing is deposited)
  std::vector<double> enrichment;
  /// M_att(s) / M_att(0) and feed(s) / feed(0): every species against the first one (the
  /// scenario's first species, e.g. the binder of a binder + functional mix); NaN for 0 / 0
  std::vector<double> depositRatioToFirst, feedRatioToFirst;
  // Contacts.
  double largestOverlap = 0.0;         ///< max eps over touching pairs and walls (Observables)
  double bondedFraction = 0.0;         ///< particles with at least one bond / all particles
  HeightMap map;                       ///< of the attached particles (the deposit's body)
  std::vector<std::uint8_t> deposited; ///< per particle: 1 when deposited (on a wall)
  std::vector<std::uint8_t> attached;  ///< per particle: 1 when attached (deposited included)

  std::size_t depositedTotal() const;
  std::size_t attachedTotal() const;
  std::size_t inFlightTotal() const;
  double depositedMassTotal() const;
  double attachedMassTotal() const;
  /// N_dep / (N_att + N_fly + lost) and N_att / (...), by count (NaN with no particles)
  double depositedFraction() const;
  double attachedFraction() const;
};

/// Per particle, whether it is deposited and attached (docs/analysis.md "Deposited, attached,
/// in flight"): deposited when its surface is within gap * R_i of a wall or it is bonded to
/// one; attached when its cluster of analysis (contacts and bonds) holds a deposited particle.
/// No walls: none.
struct DepositFlags {
  std::vector<std::uint8_t> deposited, attached;
};
DepositFlags depositFlags(const System& sys, const StateAnalysis& analysis, double gap);
/// depositFlags()'s deposited flags alone, of the particles with counted[i] != 0 (all when
/// empty; the others 0): what a process of a distributed run knows of its own particles.
std::vector<std::uint8_t> depositedFlags(const System& sys, double gap,
                                         std::span<const std::uint8_t> counted = {});

/// The metrics of the state, from analyze(sys) (contacts and bonds) already computed.
DepositMetrics computeDeposit(const System& sys, const StateAnalysis& analysis,
                              const DepositOptions& options = {});
/// computeDeposit(sys, analyze(sys), options).
DepositMetrics computeDeposit(const System& sys, const DepositOptions& options = {});
/// Sets the feed (per species the mass in the run's initial state, lost particles included)
/// and the mass fractions, enrichments and ratios that follow from it; a feed of another
/// size than the species count leaves m as it is.
void setFeed(DepositMetrics& m, const std::vector<double>& feedMass);

/// What a run's deposit measurements keep from its initial state (docs/analysis.md): the
/// options with the nozzle axis through the initial centre of mass (unset when the state
/// has no mass), and the initial mass per species, the feed before any [[feed]] inserts
/// (fedMass() of feed.hpp adds those). The run, `electrodem analyze` and the Python module
/// build it the same way.
struct DepositSetup {
  DepositOptions options;
  std::vector<double> initialFeed;
};
/// The setup from the initial particles (speciesCount species) and the options of [analysis]
/// (substrate wall, grid cell edge, deposit gap; the axis point is set here).
DepositSetup depositSetup(const ParticleStore& initial, std::size_t speciesCount,
                          DepositOptions options);
/// The wall the deposit and line metrics measure on: walls[substrateWall], the last wall when
/// the index is beyond them, null without walls.
const Wall* substrateWallOf(const std::vector<Wall>& walls, std::size_t substrateWall);

} // namespace electrodem
