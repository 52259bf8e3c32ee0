// The cache of contact-history lookups (HistorySlots) must never hand out a stale entry:
// it follows list rebuilds and history changes, and a copied System does not share it.
#include "electrodem/force/history_slots.hpp"
#include "electrodem/sim/system.hpp"

#include <gtest/gtest.h>

using namespace electrodem;

namespace {

ParticleStore threeInARow(const SpeciesTable& sp) {
  ParticleStore ps;
  for (int k = 0; k < 3; ++k) {
    ParticleSpec p;
    p.position = {0.09 * k, 0.0, 0.0}; // neighbours overlap (R = 0.05)
    p.radius = 0.05;
    ps.add(p, sp);
  }
  return ps;
}

SpeciesTable oneSpecies() {
  SpeciesTable sp;
  Species s;
  s.name = "binder";
  sp.add(s);
  return sp;
}

TEST(HistorySlots, FollowsHistoryChangesAndListBuilds) {
  const SpeciesTable sp = oneSpecies();
  const ParticleStore ps = threeInARow(sp);
  NeighborList list(CutoffRule{.radiusFactor = 1.0, .fixed = 0.0},
                    NeighborSettings{.method = NeighborMethod::BruteForce, .skin = 0.01});
  list.build(ps);
  PairHistory h;
  h.pair(0, 1).bonded = true;
  HistorySlots slots;
  EXPECT_FALSE(slots.current(list, h));
  slots.refresh(list, h, ps.size());
  ASSERT_TRUE(slots.current(list, h));
  // Particle 1 lists 0 and 2 (brute force: index order); only {0, 1} has history.
  const auto of1 = slots.of(list, 1);
  ASSERT_EQ(of1.size(), 2u);
  EXPECT_EQ(of1[0], h.findPair(0, 1));
  EXPECT_EQ(of1[1], nullptr);
  // Storing into an existing entry keeps the cache valid, and it sees the new value.
  h.store(false, PairHistory::pairKey(0, 1),
          ContactHistory{.bonded = false, .spring = Vec3{1.0, 2.0, 3.0}});
  ASSERT_TRUE(slots.current(list, h));
  EXPECT_EQ(slots.of(list, 1)[0]->spring.y, 2.0);
  EXPECT_FALSE(slots.of(list, 1)[0]->bonded);
  // A new entry and a rebuild each make the cache stale.
  h.pair(1, 2).bonded = true;
  EXPECT_FALSE(slots.current(list, h));
  slots.refresh(list, h, ps.size());
  EXPECT_EQ(slots.of(list, 1)[1], h.findPair(1, 2));
  list.build(ps);
  EXPECT_FALSE(slots.current(list, h));
  // A copy points into another map: it starts stale.
  slots.refresh(list, h, ps.size());
  const HistorySlots copy = slots;
  EXPECT_FALSE(copy.current(list, h));
}

TEST(HistorySlots, SystemForcesSeeHistoryAddedAfterTheCacheWasTaken) {
  const SpeciesTable sp = oneSpecies();
  ForceModel m;
  m.gravity.g = {}; // none (the core default is the paper's -9.81 m/s^2)
  m.bond.enabled = true;
  System sys(threeInARow(sp), sp, m);
  sys.history().clear(); // an overlap above eps_crit starts bonded: unbond it here
  sys.updateLists();
  const Vec3 unbonded = sys.forceOn(0, 1e-5, EvalPoint::Trial).force;
  // Bond {0, 1} behind the cache's back (through the history's API): the force changes.
  sys.history().pair(0, 1).bonded = true;
  const Vec3 bonded = sys.forceOn(0, 1e-5, EvalPoint::Trial).force;
  EXPECT_NE(bonded.x, unbonded.x);
  // And the cached path (after the refresh updateLists() makes) gives the same force.
  sys.updateLists();
  const Vec3 cached = sys.forceOn(0, 1e-5, EvalPoint::Trial).force;
  EXPECT_EQ(cached.x, bonded.x);
  EXPECT_EQ(cached.y, bonded.y);
  EXPECT_EQ(cached.z, bonded.z);
}

} // namespace
