#pragma once
// Observables of a state: contacts, bonds, clusters, substrate contacts, largest overlap
// (timeseries.csv and the VTK point data). Pure computation, no I/O.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace electrodem {

class DisjointSets;

class System;

/// Summary of one state.
///
/// A contact is a pair with overlap delta > 0 (docs/model.md §2; a plane for walls, §7). A cluster
/// is a connected group of particles linked by particle-particle contacts or by bonds in the
/// contact history (bonded pairs count even if momentarily apart); an isolated particle is a
/// cluster of one. Walls do not join clusters.
struct Observables {
  std::size_t contacts = 0;          ///< touching particle-particle pairs
  std::size_t wallContacts = 0;      ///< touching particle-wall pairs
  std::size_t bonds = 0;             ///< bonded entries in the history (pairs and walls)
  std::size_t clusters = 0;          ///< connected groups, singletons included
  std::size_t clustersAtLeast20 = 0; ///< clusters with >= kBigCluster particles
  std::size_t largestCluster = 0;    ///< particles in the largest cluster (0 when empty)
  std::size_t substrateContacts = 0; ///< particles touching at least one wall
  double largestEps = 0.0;           ///< max eps (2.4) over touching pairs and walls; 0 if none
  /// max eps over the overlaps a contact law acts on: walls, and pairs only when the model's
  /// particle contacts are on (the "contact law is being overwhelmed" warning)
  double largestActingEps = 0.0;
};

/// Size from which a cluster counts in Observables::clustersAtLeast20 (the calibration,
/// docs/calibration.md).
inline constexpr std::size_t kBigCluster = 20;

/// Cluster labels: id[i] in [0, sizes.size()), numbered in order of the lowest particle
/// index of each cluster (particle 0 is in cluster 0); sizes[c] particles in cluster c.
struct ClusterInfo {
  std::vector<std::uint32_t> id;
  std::vector<std::size_t> sizes;
};

/// Everything the outputs need from one state, computed in one pass.
struct StateAnalysis {
  Observables summary;
  ClusterInfo clusters;
  std::vector<std::uint32_t> contactCount; ///< per particle: touching particles + walls
  std::vector<std::uint32_t> bondCount;    ///< per particle: bonded particles + walls
};

/// Full analysis. Uses the system's contact list when it is current for the present positions
/// and otherwise builds a private one, so it is exact whatever the list state.
StateAnalysis analyze(const System& sys);
/// analyze(sys).summary.
Observables observe(const System& sys);
/// What analyze() counts over a share of the particles (counted[i] != 0): the pairs and pair
/// bonds whose lower-index particle is counted, the wall contacts and wall bonds of the
/// counted particles, and the largest overlaps among them. The clusters are left to the
/// caller: `sets` (sized to the store) gets every edge, contact or bond, with a counted lower
/// end. A distributed run adds the shares up (parallel::Decomposition::observe).
Observables observeShare(const System& sys, std::span<const std::uint8_t> counted,
                         DisjointSets& sets);
/// analyze(sys).clusters.
ClusterInfo clusterIds(const System& sys);

} // namespace electrodem
