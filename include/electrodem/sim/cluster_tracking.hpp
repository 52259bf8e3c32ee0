#pragma once
// Droplet (cluster) tracking from frame to frame: clusters keep
// persistent ids by largest-overlap matching, with merge, split, appear and vanish events,
// and per cluster its mass, centroid, velocity and radius of gyration. Pure computation, no
// I/O; the rules and formulas are in docs/analysis.md ("Cluster tracking").
#include "electrodem/core/vec3.hpp"

#include <cstddef>
#include <cstdint>
#include <span>
#include <unordered_map>
#include <utility>
#include <vector>

namespace electrodem {

class ParticleStore;
struct ClusterInfo;

/// What ClusterTracker tracks.
struct ClusterTrackingOptions {
  /// Clusters of fewer particles are not tracked (nor written): a run of the paper's Example 4
  /// has thousands of singletons per frame. 1 (or 0) tracks every particle.
  std::size_t minSize = 2;
};

/// One tracked cluster in one frame (mass-weighted quantities, docs/analysis.md).
struct TrackedCluster {
  std::uint64_t id = 0;   ///< persistent id
  std::size_t n = 0;      ///< particles
  double mass = 0.0;      ///< [kg]
  Vec3 centroid;          ///< centre of mass [m] (positions as stored: wrapped on periodic axes)
  Vec3 velocity;          ///< momentum / mass [m/s]
  double rg = 0.0;        ///< radius of gyration sqrt(sum m |r - c|^2 / M) [m]
  bool deposited = false; ///< some particle deposited (DepositMetrics::deposited)
};

enum class ClusterEventKind { Appear, Vanish, Merge, Split };

/// What happened to the tracked clusters between two frames.
/// Merge: `id` keeps going, `others` are the merged clusters that end. Split: `id` is the
/// parent (it keeps going as its largest child), `others` the fragments' new ids. Appear and
/// vanish: `others` is empty.
struct ClusterEvent {
  ClusterEventKind kind = ClusterEventKind::Appear;
  std::uint64_t id = 0;
  std::vector<std::uint64_t> others{};
};

/// The tracked clusters of one frame, by increasing id, and the events since the last one.
struct ClusterFrame {
  std::vector<TrackedCluster> clusters;
  std::vector<ClusterEvent> events;
};

/// "merge", "split", "appear", "vanish".
const char* toString(ClusterEventKind kind);

/// Keeps cluster ids from frame to frame (largest-overlap matching by particle mass).
class ClusterTracker {
public:
  /// What the tracker remembers of the last frame: the tracked cluster of each particle id
  /// in it, and the next id to give. Plain data, so a resumed run can re-seed the tracker.
  struct State {
    std::uint64_t nextId = 0;
    std::vector<std::pair<std::uint64_t, std::uint64_t>> members; ///< (particle id, cluster id)
  };

  explicit ClusterTracker(ClusterTrackingOptions options = {});

  /// Tracks the clusters of analyze() (`clusters`, per particle index of `particles`);
  /// `deposited` is per particle index (empty: nothing deposited).
  ClusterFrame update(const ParticleStore& particles, const ClusterInfo& clusters,
                      std::span<const std::uint8_t> deposited = {});

  State state() const;
  /// Continues from a state() (the last frame's clusters of an interrupted run).
  void restore(const State& state);
  const ClusterTrackingOptions& options() const { return options_; }

private:
  ClusterTrackingOptions options_;
  std::uint64_t nextId_ = 0;
  std::unordered_map<std::uint64_t, std::uint64_t> clusterOf_; ///< particle id -> cluster id
};

} // namespace electrodem
