// Unit tests of the state observables: contacts, bonds, clusters, wall contacts,
// largest overlap, on hand-built configurations.
#include "electrodem/core/disjoint_sets.hpp"
#include "electrodem/sim/observables.hpp"
#include "electrodem/system/system.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

using namespace electrodem;

namespace {

constexpr double kR = 0.05;

/// Particles of radius kR at the given positions; optional wall z = 0 with normal +z.
System makeSystem(const std::vector<Vec3>& positions, bool wall = false) {
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore ps;
  for (const Vec3& r : positions) ps.add({r, {}, {}, kR}, sp);
  ForceModel m;
  m.gravity.g = {}; // none (the core default is the paper's -9.81 m/s^2)
  if (wall)
    m.walls.push_back(Wall{.plane = Plane{.point = {0.0, 0.0, 0.0}, .normal = {0.0, 0.0, 1.0}}});
  return System(std::move(ps), sp, m);
}

TEST(Observables, EmptySystem) {
  SpeciesTable sp;
  sp.add(Species{});
  System sys(ParticleStore{}, sp, ForceModel{});
  const Observables o = observe(sys);
  EXPECT_EQ(o.contacts, 0u);
  EXPECT_EQ(o.clusters, 0u);
  EXPECT_EQ(o.largestCluster, 0u);
  EXPECT_EQ(o.largestEps, 0.0);
  EXPECT_TRUE(clusterIds(sys).id.empty());
}

TEST(Observables, IsolatedParticlesAreSingletonClusters) {
  System sys = makeSystem({{0, 0, 1}, {1, 0, 1}, {0, 1, 1}});
  const Observables o = observe(sys);
  EXPECT_EQ(o.contacts, 0u);
  EXPECT_EQ(o.bonds, 0u);
  EXPECT_EQ(o.clusters, 3u);
  EXPECT_EQ(o.largestCluster, 1u);
  EXPECT_EQ(o.substrateContacts, 0u);
  EXPECT_EQ(o.largestEps, 0.0);
  const ClusterInfo c = clusterIds(sys);
  EXPECT_EQ(c.id, (std::vector<std::uint32_t>{0, 1, 2}));
  EXPECT_EQ(c.sizes, (std::vector<std::size_t>{1, 1, 1}));
}

TEST(Observables, OverlapsWithoutAContactLawAreNotActing) {
  // eps = 0.6 between two particles: geometric overlap either way; it counts for the
  // "contact law overwhelmed" warning only when particle contacts are on.
  const std::vector<Vec3> r{{0, 0, 1}, {0.04, 0, 1}};
  EXPECT_NEAR(analyze(makeSystem(r)).summary.largestActingEps, 0.6, 1e-12);
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore ps;
  for (const Vec3& x : r) ps.add({x, {}, {}, kR}, sp);
  ForceModel off;
  off.gravity.g = {}; // none (the core default is the paper's -9.81 m/s^2)
  off.contacts = false;
  off.walls.push_back(Wall{.plane = Plane{.point = {0.0, 0.0, 0.0}, .normal = {0.0, 0.0, 1.0}}});
  const System sys(std::move(ps), sp, off);
  const Observables o = analyze(sys).summary;
  EXPECT_NEAR(o.largestEps, 0.6, 1e-12);
  EXPECT_EQ(o.largestActingEps, 0.0); // the wall is 1 m away
}

TEST(Observables, TwoTouchingOneCluster) {
  // Centre distance 0.09 < 2R = 0.1: delta = 0.01, eps = 0.1.
  System sys = makeSystem({{0, 0, 1}, {0.09, 0, 1}, {5, 5, 5}});
  const StateAnalysis a = analyze(sys);
  EXPECT_EQ(a.summary.contacts, 1u);
  EXPECT_EQ(a.summary.clusters, 2u);
  EXPECT_EQ(a.summary.largestCluster, 2u);
  EXPECT_NEAR(a.summary.largestEps, 0.1, 1e-12);
  EXPECT_EQ(a.clusters.id, (std::vector<std::uint32_t>{0, 0, 1}));
  EXPECT_EQ(a.contactCount, (std::vector<std::uint32_t>{1, 1, 0}));
}

TEST(Observables, JustApartIsNoContact) {
  System sys = makeSystem({{0, 0, 1}, {0.1000001, 0, 1}});
  const Observables o = observe(sys);
  EXPECT_EQ(o.contacts, 0u);
  EXPECT_EQ(o.clusters, 2u);
}

TEST(Observables, ChainOfThreeIsOneCluster) {
  // 0-1 and 1-2 touch, 0-2 do not (distance 0.18): one cluster through particle 1.
  System sys = makeSystem({{0, 0, 1}, {0.09, 0, 1}, {0.18, 0, 1}, {3, 0, 1}});
  const StateAnalysis a = analyze(sys);
  EXPECT_EQ(a.summary.contacts, 2u);
  EXPECT_EQ(a.summary.clusters, 2u);
  EXPECT_EQ(a.summary.largestCluster, 3u);
  EXPECT_EQ(a.clusters.id, (std::vector<std::uint32_t>{0, 0, 0, 1}));
  EXPECT_EQ(a.clusters.sizes, (std::vector<std::size_t>{3, 1}));
  EXPECT_EQ(a.contactCount, (std::vector<std::uint32_t>{1, 2, 1, 0}));
}

TEST(Observables, ClusterIdsFollowLowestIndex) {
  // Particle 0 and 2 touch, 1 is alone: ids 0, 1, 0.
  System sys = makeSystem({{0, 0, 1}, {2, 0, 1}, {0.09, 0, 1}});
  EXPECT_EQ(clusterIds(sys).id, (std::vector<std::uint32_t>{0, 1, 0}));
}

TEST(Observables, BondJoinsSeparatedParticles) {
  System sys = makeSystem({{0, 0, 1}, {1, 0, 1}, {2, 0, 1}});
  sys.history().pair(0, 1).bonded = true;
  sys.history().pair(1, 2).bonded = false; // history without a bond does not join
  const StateAnalysis a = analyze(sys);
  EXPECT_EQ(a.summary.contacts, 0u);
  EXPECT_EQ(a.summary.bonds, 1u);
  EXPECT_EQ(a.summary.clusters, 2u);
  EXPECT_EQ(a.clusters.id, (std::vector<std::uint32_t>{0, 0, 1}));
  EXPECT_EQ(a.bondCount, (std::vector<std::uint32_t>{1, 1, 0}));
}

TEST(Observables, WallContactAndEps) {
  // Particle 0 at height 0.04 (delta 0.01, eps 0.2), particle 1 at 0.049 (eps 0.02),
  // particle 2 well above. Walls do not merge clusters.
  System sys = makeSystem({{0, 0, 0.04}, {1, 0, 0.049}, {2, 0, 1}}, true);
  sys.history().clear(); // eps 0.2 starts bonded; this test sets the bonds itself
  sys.history().wall(1, 0).bonded = true;
  const StateAnalysis a = analyze(sys);
  EXPECT_EQ(a.summary.substrateContacts, 2u);
  EXPECT_EQ(a.summary.wallContacts, 2u);
  EXPECT_EQ(a.summary.contacts, 0u);
  EXPECT_EQ(a.summary.clusters, 3u);
  EXPECT_EQ(a.summary.bonds, 1u);
  EXPECT_NEAR(a.summary.largestEps, 0.2, 1e-12);
  EXPECT_EQ(a.contactCount, (std::vector<std::uint32_t>{1, 1, 0}));
  EXPECT_EQ(a.bondCount, (std::vector<std::uint32_t>{0, 1, 0}));
}

TEST(Observables, BigClusterCount) {
  // A straight chain of 25 touching particles and a chain of 19: one cluster of >= 20.
  std::vector<Vec3> r;
  for (int k = 0; k < 25; ++k) r.push_back({0.09 * k, 0, 1});
  for (int k = 0; k < 19; ++k) r.push_back({0.09 * k, 3, 1});
  System sys = makeSystem(r);
  const Observables o = observe(sys);
  EXPECT_EQ(o.clusters, 2u);
  EXPECT_EQ(o.clustersAtLeast20, 1u);
  EXPECT_EQ(o.largestCluster, 25u);
  EXPECT_EQ(o.contacts, 24u + 18u);
}

TEST(Observables, StaleListIsNotTrusted) {
  // Move a particle into contact without updating the lists: the analysis must see it.
  System sys = makeSystem({{0, 0, 1}, {2, 0, 1}});
  sys.particles().position(1) = {0.09, 0, 1};
  const Observables o = observe(sys);
  EXPECT_EQ(o.contacts, 1u);
  EXPECT_EQ(o.clusters, 1u);
}

} // namespace

// A share of the particles counts the pairs whose lower particle it holds, the wall contacts
// of its own, and gives every such edge to the caller's sets: two complementary shares add
// up to the whole, each pair counted once.
TEST(Observables, TwoSharesAddUpToTheWhole) {
  // Particles 0-1 and 1-2 touch; 3 is alone; 4 touches the wall.
  System sys = makeSystem({{0, 0, 1}, {0.09, 0, 1}, {0.18, 0, 1}, {3, 0, 1}, {5, 0, 0.04}}, true);
  const Observables whole = observe(sys);
  const std::vector<std::uint8_t> first{1, 0, 0, 1, 0}, second{0, 1, 1, 0, 1};
  DisjointSets a(5), b(5);
  const Observables oa = observeShare(sys, first, a), ob = observeShare(sys, second, b);
  EXPECT_EQ(oa.contacts, 1u); // 0-1, from particle 0
  EXPECT_EQ(ob.contacts, 1u); // 1-2, from particle 1
  EXPECT_EQ(oa.contacts + ob.contacts, whole.contacts);
  EXPECT_EQ(oa.wallContacts + ob.wallContacts, whole.wallContacts);
  EXPECT_EQ(ob.substrateContacts, 1u);
  EXPECT_EQ(std::max(oa.largestEps, ob.largestEps), whole.largestEps);
  EXPECT_EQ(a.find(0), a.find(1)); // each share's edges
  EXPECT_NE(a.find(1), a.find(2));
  EXPECT_EQ(b.find(1), b.find(2));
  EXPECT_EQ(oa.clusters, 0u); // left to the caller
  DisjointSets all(5);
  const Observables oall = observeShare(sys, {}, all);
  EXPECT_EQ(oall.contacts, whole.contacts);
  EXPECT_EQ(all.find(0), all.find(2));
}
