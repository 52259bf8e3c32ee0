#include "electrodem/sim/cluster_tracking.hpp"

#include "electrodem/sim/observables.hpp"
#include "electrodem/state/particles.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace electrodem {

const char* toString(ClusterEventKind kind) {
  switch (kind) {
  case ClusterEventKind::Merge:
    return "merge";
  case ClusterEventKind::Split:
    return "split";
  case ClusterEventKind::Appear:
    return "appear";
  case ClusterEventKind::Vanish:
    return "vanish";
  }
  return "?";
}

ClusterTracker::ClusterTracker(ClusterTrackingOptions options) : options_(options) {
  options_.minSize = std::max<std::size_t>(options_.minSize, 1);
}

ClusterTracker::State ClusterTracker::state() const {
  State s;
  s.nextId = nextId_;
  s.members.assign(clusterOf_.begin(), clusterOf_.end());
  std::sort(s.members.begin(), s.members.end());
  return s;
}

void ClusterTracker::restore(const State& state) {
  nextId_ = state.nextId;
  clusterOf_.clear();
  for (const auto& [particle, cluster] : state.members) {
    clusterOf_[particle] = cluster;
    nextId_ = std::max(nextId_, cluster + 1);
  }
}

ClusterFrame ClusterTracker::update(const ParticleStore& s, const ClusterInfo& info,
                                    std::span<const std::uint8_t> deposited) {
  // The tracked clusters of this frame (size >= minSize), ordered by their smallest particle
  // id: every choice below that could tie depends on ids only, never on particle indices.
  const std::size_t nLabels = info.sizes.size();
  std::vector<std::uint64_t> minId(nLabels, std::numeric_limits<std::uint64_t>::max());
  for (std::size_t i = 0; i < s.size(); ++i)
    minId[info.id[i]] = std::min(minId[info.id[i]], s.id(i));
  std::vector<std::uint32_t> labels;
  for (std::uint32_t c = 0; c < nLabels; ++c)
    if (info.sizes[c] >= options_.minSize) labels.push_back(c);
  std::sort(labels.begin(), labels.end(),
            [&](std::uint32_t a, std::uint32_t b) { return minId[a] < minId[b]; });
  std::vector<std::int64_t> slot(nLabels, -1); // label -> index into `labels`
  for (std::size_t k = 0; k < labels.size(); ++k) slot[labels[k]] = static_cast<std::int64_t>(k);
  const std::size_t nNew = labels.size();

  // Overlap masses: overlap[k][old id] = mass of new cluster k's particles that were in the
  // old cluster (docs/analysis.md). std::map: iteration by old id, so ties go to the lower.
  std::vector<std::map<std::uint64_t, double>> overlap(nNew);
  ClusterFrame frame;
  frame.clusters.resize(nNew);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const std::int64_t k = slot[info.id[i]];
    if (k < 0) continue;
    TrackedCluster& c = frame.clusters[static_cast<std::size_t>(k)];
    const double m = s.mass(i);
    c.n += 1;
    c.mass += m;
    c.centroid += m * s.position(i);
    c.velocity += m * s.velocity(i);
    if (!deposited.empty() && deposited[i]) c.deposited = true;
    if (const auto it = clusterOf_.find(s.id(i)); it != clusterOf_.end())
      overlap[static_cast<std::size_t>(k)][it->second] += m;
  }
  for (TrackedCluster& c : frame.clusters) {
    c.centroid = c.centroid / c.mass;
    c.velocity = c.velocity / c.mass;
  }
  for (std::size_t i = 0; i < s.size(); ++i) {
    const std::int64_t k = slot[info.id[i]];
    if (k < 0) continue;
    TrackedCluster& c = frame.clusters[static_cast<std::size_t>(k)];
    const Vec3 d = s.position(i) - c.centroid;
    c.rg += s.mass(i) * dot(d, d);
  }
  for (TrackedCluster& c : frame.clusters) c.rg = std::sqrt(c.rg / c.mass);

  // Each old cluster's main child: the new cluster holding most of its (surviving) mass;
  // each new cluster's main parent: the old cluster giving it the most mass.
  std::map<std::uint64_t, std::pair<double, std::size_t>> mainChild; // old id -> (mass, k)
  std::vector<std::uint64_t> mainParent(nNew);
  std::vector<bool> hasParent(nNew, false);
  for (std::size_t k = 0; k < nNew; ++k) {
    double best = -1.0;
    for (const auto& [old, m] : overlap[k]) {
      auto [it, fresh] = mainChild.try_emplace(old, m, k);
      if (!fresh && m > it->second.first) it->second = {m, k};
      if (m > best) {
        best = m;
        mainParent[k] = old;
        hasParent[k] = true;
      }
    }
  }
  // The old clusters whose main child is k; k keeps the id of the one giving it most mass.
  std::vector<std::vector<std::uint64_t>> parents(nNew);
  for (const auto& [old, child] : mainChild) parents[child.second].push_back(old);
  std::vector<bool> assigned(nNew, false);
  for (std::size_t k = 0; k < nNew; ++k) {
    if (parents[k].empty()) continue;
    std::uint64_t keep = parents[k].front();
    for (std::uint64_t old : parents[k])
      if (overlap[k][old] > overlap[k][keep]) keep = old;
    frame.clusters[k].id = keep;
    assigned[k] = true;
    if (parents[k].size() > 1) {
      ClusterEvent e{.kind = ClusterEventKind::Merge, .id = keep, .others = {}};
      for (std::uint64_t old : parents[k])
        if (old != keep) e.others.push_back(old);
      frame.events.push_back(std::move(e));
    }
  }
  // The others get new ids in order of their smallest particle id: fragments of a split
  // (they hold some of an old cluster's mass) or clusters that appear.
  std::map<std::uint64_t, ClusterEvent> splits; // by parent id
  for (std::size_t k = 0; k < nNew; ++k) {
    if (assigned[k]) continue;
    frame.clusters[k].id = nextId_++;
    if (hasParent[k]) {
      auto [it, fresh] = splits.try_emplace(
          mainParent[k], ClusterEvent{.kind = ClusterEventKind::Split, .id = mainParent[k]});
      it->second.others.push_back(frame.clusters[k].id);
    } else {
      frame.events.push_back({.kind = ClusterEventKind::Appear, .id = frame.clusters[k].id});
    }
  }
  for (auto& [parent, e] : splits) frame.events.push_back(std::move(e));
  // Old clusters with no particle in any tracked cluster now vanish (removed, or broken
  // into clusters below minSize).
  std::vector<std::uint64_t> oldIds;
  for (const auto& [particle, cluster] : clusterOf_) oldIds.push_back(cluster);
  std::sort(oldIds.begin(), oldIds.end());
  oldIds.erase(std::unique(oldIds.begin(), oldIds.end()), oldIds.end());
  for (std::uint64_t old : oldIds)
    if (!mainChild.contains(old))
      frame.events.push_back({.kind = ClusterEventKind::Vanish, .id = old});

  clusterOf_.clear();
  for (std::size_t i = 0; i < s.size(); ++i) {
    const std::int64_t k = slot[info.id[i]];
    if (k >= 0) clusterOf_[s.id(i)] = frame.clusters[static_cast<std::size_t>(k)].id;
  }
  std::sort(frame.clusters.begin(), frame.clusters.end(),
            [](const TrackedCluster& a, const TrackedCluster& b) { return a.id < b.id; });
  return frame;
}

} // namespace electrodem
