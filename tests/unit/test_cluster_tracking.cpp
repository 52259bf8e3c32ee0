// Unit tests of the droplet (cluster) tracking: merges, splits,
// appear and vanish, ids that follow particles (not indices) and the per-cluster quantities
// against hand values. Clusters are given by hand (ClusterInfo as analyze() labels them).
#include "electrodem/sim/cluster_tracking.hpp"
#include "electrodem/sim/observables.hpp"
#include "electrodem/state/particles.hpp"
#include "electrodem/state/species.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using namespace electrodem;

namespace {

/// n particles of mass masses[i] (1 kg when not given) at x = i along the x axis, at rest.
ParticleStore makeStore(std::size_t n, const std::vector<double>& masses = {}) {
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore ps;
  for (std::size_t i = 0; i < n; ++i)
    ps.add({.position = {static_cast<double>(i), 0.0, 0.0},
            .velocity = {},
            .angularVelocity = {},
            .radius = 0.1,
            .mass = masses.empty() ? 1.0 : masses[i]},
           sp);
  return ps;
}

/// ClusterInfo from a label per particle index.
ClusterInfo labelled(const std::vector<std::uint32_t>& label) {
  ClusterInfo c;
  c.id = label;
  for (std::uint32_t l : label) {
    if (l >= c.sizes.size()) c.sizes.resize(l + 1, 0);
    c.sizes[l] += 1;
  }
  return c;
}

std::vector<std::uint64_t> ids(const ClusterFrame& f) {
  std::vector<std::uint64_t> out;
  for (const TrackedCluster& c : f.clusters) out.push_back(c.id);
  return out;
}

} // namespace

TEST(ClusterTracking, QuantitiesOfOneClusterAgainstHandValues) {
  // Particles 0, 1, 2 (masses 1, 1, 2 kg at x = 0, 1, 2; velocities (1,0,0), (0,1,0),
  // (0,0,1)) form a cluster; particle 3 is a singleton, not tracked with minSize 2.
  ParticleStore ps = makeStore(4, {1.0, 1.0, 2.0, 5.0});
  ps.velocity(0) = {1, 0, 0};
  ps.velocity(1) = {0, 1, 0};
  ps.velocity(2) = {0, 0, 1};
  ClusterTracker tracker;
  const std::vector<std::uint8_t> deposited{0, 0, 1, 0};
  const ClusterFrame f = tracker.update(ps, labelled({0, 0, 0, 1}), deposited);
  ASSERT_EQ(f.clusters.size(), 1u);
  const TrackedCluster& c = f.clusters[0];
  EXPECT_EQ(c.id, 0u);
  EXPECT_EQ(c.n, 3u);
  EXPECT_DOUBLE_EQ(c.mass, 4.0);
  // Centre of mass (0 + 1 + 4) / 4 = 1.25; velocity = momentum / mass = (1, 1, 2) / 4.
  EXPECT_DOUBLE_EQ(c.centroid.x, 1.25);
  EXPECT_DOUBLE_EQ(c.velocity.x, 0.25);
  EXPECT_DOUBLE_EQ(c.velocity.y, 0.25);
  EXPECT_DOUBLE_EQ(c.velocity.z, 0.5);
  // rg^2 = (1 * 1.25^2 + 1 * 0.25^2 + 2 * 0.75^2) / 4 = 2.75 / 4.
  EXPECT_NEAR(c.rg, std::sqrt(2.75 / 4.0), 1e-15);
  EXPECT_TRUE(c.deposited);
  ASSERT_EQ(f.events.size(), 1u);
  EXPECT_EQ(f.events[0].kind, ClusterEventKind::Appear);
  EXPECT_EQ(f.events[0].id, 0u);
  // minSize 1 tracks the singleton too.
  ClusterTracker all(ClusterTrackingOptions{.minSize = 1});
  EXPECT_EQ(all.update(ps, labelled({0, 0, 0, 1})).clusters.size(), 2u);
}

TEST(ClusterTracking, TwoClustersMergeIntoTheLargerOnesId) {
  const ParticleStore ps = makeStore(5);
  ClusterTracker tracker;
  const ClusterFrame f0 = tracker.update(ps, labelled({0, 0, 1, 1, 1})); // A = {0,1}, B = {2,3,4}
  ASSERT_EQ(ids(f0), (std::vector<std::uint64_t>{0, 1}));
  const ClusterFrame f1 = tracker.update(ps, labelled({0, 0, 0, 0, 0}));
  // B gave the merged cluster 3 kg, A 2 kg: the id of B (1) goes on, A (0) ends.
  ASSERT_EQ(ids(f1), (std::vector<std::uint64_t>{1}));
  EXPECT_EQ(f1.clusters[0].n, 5u);
  ASSERT_EQ(f1.events.size(), 1u);
  EXPECT_EQ(f1.events[0].kind, ClusterEventKind::Merge);
  EXPECT_EQ(f1.events[0].id, 1u);
  EXPECT_EQ(f1.events[0].others, (std::vector<std::uint64_t>{0}));
  // The same again: no event.
  EXPECT_TRUE(tracker.update(ps, labelled({0, 0, 0, 0, 0})).events.empty());
}

TEST(ClusterTracking, OneClusterSplitsAndTheLargestChildKeepsItsId) {
  // Masses 1, 1, 1, 1, 5: the child {3, 4} holds 6 kg of 9, {0, 1, 2} only 3 (more particles,
  // less mass: matching is by mass).
  const ParticleStore ps = makeStore(5, {1, 1, 1, 1, 5});
  ClusterTracker tracker;
  tracker.update(ps, labelled({0, 0, 0, 0, 0}));
  const ClusterFrame f = tracker.update(ps, labelled({0, 0, 0, 1, 1}));
  ASSERT_EQ(f.clusters.size(), 2u);
  EXPECT_EQ(f.clusters[0].id, 0u);
  EXPECT_EQ(f.clusters[0].n, 2u); // {3, 4}
  EXPECT_EQ(f.clusters[1].id, 1u);
  EXPECT_EQ(f.clusters[1].n, 3u);
  ASSERT_EQ(f.events.size(), 1u);
  EXPECT_EQ(f.events[0].kind, ClusterEventKind::Split);
  EXPECT_EQ(f.events[0].id, 0u);
  EXPECT_EQ(f.events[0].others, (std::vector<std::uint64_t>{1}));
  // Broken into singletons (below minSize): the clusters vanish.
  const ClusterFrame gone = tracker.update(ps, labelled({0, 1, 2, 3, 4}));
  EXPECT_TRUE(gone.clusters.empty());
  ASSERT_EQ(gone.events.size(), 2u);
  EXPECT_EQ(gone.events[0].kind, ClusterEventKind::Vanish);
  EXPECT_EQ(gone.events[1].kind, ClusterEventKind::Vanish);
}

TEST(ClusterTracking, IdsFollowParticlesNotIndicesOrLabels) {
  ParticleStore ps = makeStore(6);
  ClusterTracker tracker;
  // {1, 2, 3} and {4, 5}; 0 alone.
  const ClusterFrame f0 = tracker.update(ps, labelled({0, 1, 1, 1, 2, 2}));
  ASSERT_EQ(ids(f0), (std::vector<std::uint64_t>{0, 1}));
  // The same clusters with other labels (analyze() numbers them by lowest index): same ids.
  ClusterTracker relabelled;
  relabelled.update(ps, labelled({2, 0, 0, 0, 1, 1}));
  EXPECT_EQ(relabelled.state().members, tracker.state().members);
  // Particle 0 removed: every index moves down by one, the ids stay; no event.
  const std::vector<std::size_t> gone{0};
  ps.remove(gone);
  const ClusterFrame f1 = tracker.update(ps, labelled({0, 0, 0, 1, 1}));
  EXPECT_EQ(ids(f1), (std::vector<std::uint64_t>{0, 1}));
  EXPECT_EQ(f1.clusters[0].n, 3u);
  EXPECT_DOUBLE_EQ(f1.clusters[0].centroid.x, 2.0); // particles at x = 1, 2, 3
  EXPECT_TRUE(f1.events.empty());
  // Particle id 5 removed: {4} is below minSize, cluster 1 vanishes.
  const std::vector<std::size_t> last{4};
  ps.remove(last);
  const ClusterFrame f2 = tracker.update(ps, labelled({0, 0, 0, 1}));
  EXPECT_EQ(ids(f2), (std::vector<std::uint64_t>{0}));
  ASSERT_EQ(f2.events.size(), 1u);
  EXPECT_EQ(f2.events[0].kind, ClusterEventKind::Vanish);
  EXPECT_EQ(f2.events[0].id, 1u);
}

TEST(ClusterTracking, ARestoredStateContinuesTheIds) {
  const ParticleStore ps = makeStore(5);
  ClusterTracker a;
  a.update(ps, labelled({0, 0, 1, 1, 1}));
  a.update(ps, labelled({0, 0, 1, 2, 2})); // {2} leaves, {3, 4} keeps B's id
  ClusterTracker b;
  b.restore(a.state());
  const ClusterInfo next = labelled({0, 1, 1, 2, 2});
  const ClusterFrame fa = a.update(ps, next), fb = b.update(ps, next);
  EXPECT_EQ(ids(fa), ids(fb));
  ASSERT_EQ(fa.events.size(), fb.events.size());
  for (std::size_t k = 0; k < fa.events.size(); ++k) {
    EXPECT_EQ(fa.events[k].kind, fb.events[k].kind);
    EXPECT_EQ(fa.events[k].id, fb.events[k].id);
    EXPECT_EQ(fa.events[k].others, fb.events[k].others);
  }
}
