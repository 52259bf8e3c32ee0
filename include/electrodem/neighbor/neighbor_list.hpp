#pragma once
// Interaction lists (paper Remark 3, MODEL.md §9): full per-particle neighbour lists in CSR
// form, built by cell binning (O(N)) or by the O(N^2) brute-force oracle, with a Verlet skin.
// The list owns its rebuild rule: it rebuilds when any particle has moved more than half the
// skin since the last build, so no pair within range is ever missed.
#include "electrodem/core/vec3.hpp"

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace electrodem {

class ParticleStore;

/// Which pairs a list must contain: those with d < radiusFactor (R_i + R_j) + fixed.
/// Contacts: (1, 0). Near field with centre-distance cut-off r_c: (0, r_c).
struct CutoffRule {
  double radiusFactor = 1.0;
  double fixed = 0.0;
  double range(double ri, double rj) const { return radiusFactor * (ri + rj) + fixed; }
};

enum class NeighborMethod { CellList, BruteForce };

struct NeighborSettings {
  NeighborMethod method = NeighborMethod::CellList;
  /// Verlet skin [m]; <= 0 chooses 0.5 * the smallest radius at the first build.
  double skin = 0.0;
};

struct NeighborListState {
  double skin = 0.0;
  std::vector<Vec3> reference; ///< positions at the last build (empty: never built)
};

struct NeighborStats {
  std::size_t builds = 0;
  std::size_t pairs = 0; ///< directed entries in the current list (each pair twice)
  /// Process-wide unique id of the current build (0: never built): data derived from a list
  /// (a colouring) can tell whether it is still for this build, even across list objects.
  std::uint64_t stamp = 0;
};

class NeighborList {
public:
  NeighborList() = default;
  NeighborList(CutoffRule rule, NeighborSettings settings);

  /// Rebuilds if the list is stale (never built, particle count changed, or some particle
  /// moved more than skin/2 since the last build). Returns true when it rebuilt.
  bool update(const ParticleStore& s);
  /// Rebuilds unconditionally.
  void build(const ParticleStore& s);
  /// What determines the list: the positions and skin of the last build (checkpoints).
  NeighborListState state() const { return {skin_, reference_}; }
  /// Rebuilds as the build that state() describes did: the list, neighbour order included,
  /// is then the same. s gives the radii; its positions are not used. A state with no
  /// positions (never built) leaves the list as it is. Throws InvalidArgument when the
  /// sizes differ or the skin is not finite and > 0.
  void restore(const ParticleStore& s, const NeighborListState& st);
  /// True when particle i, now at r, has moved more than skin/2 since the last build (or the
  /// list was never built for it): the list may then miss a pair of i.
  bool movedTooFar(std::size_t i, const Vec3& r) const {
    return i >= reference_.size() || norm2(r - reference_[i]) > 0.25 * skin_ * skin_;
  }

  std::span<const std::uint32_t> neighbors(std::size_t i) const {
    return {indices_.data() + offsets_[i], indices_.data() + offsets_[i + 1]};
  }
  /// Index of particle i's first entry in the list's flat entry array (entries of i are
  /// entryBegin(i) ... entryBegin(i + 1) - 1), for data kept per entry (HistorySlots).
  std::size_t entryBegin(std::size_t i) const { return offsets_[i]; }
  std::size_t entryCount() const { return indices_.size(); }
  double skin() const { return skin_; }
  const CutoffRule& rule() const { return rule_; }
  const NeighborStats& stats() const { return stats_; }

private:
  void buildBrute(const ParticleStore& s);
  void buildCells(const ParticleStore& s);

  CutoffRule rule_;
  NeighborSettings settings_;
  double skin_ = 0.0;
  std::vector<std::uint32_t> offsets_{0}, indices_;
  std::vector<Vec3> reference_; ///< positions at the last build
  NeighborStats stats_;
  // Scratch of the cell build, kept to avoid reallocation.
  std::vector<std::uint32_t> cellStart_, cellOf_, sorted_;
  std::vector<double> axisScratch_; ///< one coordinate of every particle (outlier trimming)
  std::vector<std::vector<std::uint32_t>> threadBuffers_; ///< per-thread scan output (kept)
};

} // namespace electrodem
