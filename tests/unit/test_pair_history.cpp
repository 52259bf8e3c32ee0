// The contact history's rows (pair_history.hpp): rows sorted by partner beside the list's,
// merges that keep them sorted, keys checked on the way in, and the history carried over
// list rebuilds: a run whose lists rebuild often ends with the bits of one that never
// rebuilds (the history is the pairs', not the list's). Velocity Verlet: its contacts do
// not depend on the skin (the implicit sweeps do: a pass ends when a particle crosses it).
#include "electrodem/core/error.hpp"
#include "electrodem/integrate/velocity_verlet.hpp"
#include "electrodem/system/system.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <utility>
#include <vector>

using namespace electrodem;

namespace {

using Entry = std::pair<std::uint64_t, ContactHistory>;

ContactHistory spring(double x) {
  return ContactHistory{.bonded = false, .spring = {x, 0.0, 0.0}};
}

bool sameBits(const Vec3& a, const Vec3& b) {
  return std::bit_cast<std::uint64_t>(a.x) == std::bit_cast<std::uint64_t>(b.x) &&
         std::bit_cast<std::uint64_t>(a.y) == std::bit_cast<std::uint64_t>(b.y) &&
         std::bit_cast<std::uint64_t>(a.z) == std::bit_cast<std::uint64_t>(b.z);
}

TEST(PairHistoryRows, MergesKeepEveryRowSortedAndFindEveryPair) {
  PairHistory h;
  h.store(false, PairHistory::pairKey(5, 2), spring(1.0)); // stored as {2, 5}
  h.storePairs(std::vector<Entry>{{PairHistory::pairKey(0, 3), spring(2.0)},
                                  {PairHistory::pairKey(2, 4), spring(3.0)},
                                  {PairHistory::pairKey(2, 5), spring(4.0)}}); // replaces {2, 5}
  h.pair(0, 1).bonded = true;
  ASSERT_EQ(h.pairCount(), 4u);
  ASSERT_EQ(h.partners(2).size(), 2u);
  EXPECT_EQ(h.partners(2)[0], 4u);
  EXPECT_EQ(h.partners(2)[1], 5u);
  EXPECT_EQ(h.entries(2)[1].spring.x, 4.0);
  EXPECT_EQ(h.partners(0)[0], 1u);
  EXPECT_TRUE(h.entries(0)[0].bonded);
  EXPECT_TRUE(h.partners(7).empty()); // beyond the last row
  EXPECT_EQ(h.findPair(5, 2)->spring.x, 4.0);
  EXPECT_EQ(h.findPair(3, 0)->spring.x, 2.0);
  EXPECT_EQ(h.findPair(1, 2), nullptr);
  EXPECT_EQ(h.bondCount(), 1u);
  // In key order, each key once.
  const auto all = h.pairEntries();
  for (std::size_t k = 1; k < all.size(); ++k) EXPECT_LT(all[k - 1].first, all[k].first);
  h.erasePair(4, 2);
  EXPECT_EQ(h.findPair(2, 4), nullptr);
  EXPECT_EQ(h.findPair(2, 5)->spring.x, 4.0);
  EXPECT_EQ(h.pairCount(), 3u);
  // Removing particle 0 drops its pairs and renumbers the others' rows.
  h.removeParticles(std::vector<std::size_t>{0});
  ASSERT_EQ(h.pairCount(), 1u);
  EXPECT_EQ(h.findPair(1, 4)->spring.x, 4.0);
}

TEST(PairHistoryRows, KeysThatAreNotIncreasingPairsAreRefused) {
  PairHistory h;
  const std::uint64_t backwards = (std::uint64_t{5} << 32) | 2; // a > b: no pair key
  EXPECT_THROW(h.assignPairs(std::vector<Entry>{{backwards, spring(1.0)}}), InvalidArgument);
  const std::uint64_t self = (std::uint64_t{3} << 32) | 3;
  EXPECT_THROW(h.storePairs(std::vector<Entry>{{self, spring(1.0)}}), InvalidArgument);
  EXPECT_THROW(h.assignPairs(std::vector<Entry>{{PairHistory::pairKey(0, 2), spring(1.0)},
                                                {PairHistory::pairKey(0, 1), spring(1.0)}}),
               InvalidArgument);
  EXPECT_EQ(h.pairCount(), 0u); // nothing taken from a refused sequence
}

// Forces read the history as it is now, whatever changed it since the last evaluation.
TEST(PairHistoryRows, ForcesSeeHistoryChangedBetweenEvaluations) {
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore ps;
  for (int k = 0; k < 3; ++k) {
    ParticleSpec p;
    p.position = {0.09 * k, 0.0, 0.0}; // neighbours overlap (R = 0.05)
    p.radius = 0.05;
    ps.add(p, sp);
  }
  ForceModel m;
  m.gravity.g = {}; // none (the core default is the paper's -9.81 m/s^2)
  m.bond.enabled = true;
  System sys(std::move(ps), sp, m);
  sys.history().clear(); // an overlap above eps_crit starts bonded: unbond it here
  sys.updateLists();
  const Vec3 unbonded = sys.forceOn(0, 1e-5, EvalPoint::Trial).force;
  sys.history().pair(0, 1).bonded = true;
  const Vec3 bonded = sys.forceOn(0, 1e-5, EvalPoint::Trial).force;
  EXPECT_NE(bonded.x, unbonded.x);
  std::vector<Vec3> f, mo;
  sys.computeForces(1e-5, EvalPoint::Trial, f, mo); // the half-list path reads it too
  EXPECT_TRUE(sameBits(f[0], bonded));
}

/// A small bed under gravity on the wall z = 0: 4 x 4 columns of 3 spheres, each layer
/// pressed into the one below, every other column sheared sideways, and a pair above the bed
/// pressed together and sliding past each other (springs grow and slip, Mindlin). With
/// `bonds`, overlaps above eps_crit bond (bonds persist and break). The skin decides how
/// often the lists rebuild, nothing else (contacts act only within R_i + R_j).
System bed(double skin, bool bonds) {
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore ps;
  const double r = 0.05;
  for (int ix = 0; ix < 4; ++ix)
    for (int iy = 0; iy < 4; ++iy)
      for (int iz = 0; iz < 3; ++iz) {
        ParticleSpec p;
        p.radius = r;
        p.position = {0.1 * ix + 0.003 * iz, 0.1 * iy, r * 0.99 + 0.097 * iz};
        p.velocity = {(ix + iy) % 2 == 0 ? 0.4 : -0.3, 0.05 * iz, 0.0};
        ps.add(p, sp);
      }
  ParticleSpec a, b;
  a.radius = b.radius = r;
  a.position = {0.15, 0.15, 0.6};
  b.position = {0.15, 0.15 + 0.098, 0.6};
  a.velocity = {0.5, 0.0, 0.0};
  b.velocity = {-0.5, 0.0, 0.0};
  ps.add(a, sp);
  ps.add(b, sp);
  ForceModel m;
  m.friction = MindlinFriction{};
  m.bond.enabled = bonds;
  m.bond.epsCrit = 2e-3; // the layers' overlaps (eps about 5e-3) bond
  m.walls.push_back(Wall{.plane = Plane{.point = {0.0, 0.0, 0.0}, .normal = {0.0, 0.0, 1.0}}});
  return System(std::move(ps), sp, m,
                NeighborSettings{.method = NeighborMethod::CellList, .skin = skin});
}

void expectSameRun(const System& a, const System& b) {
  ASSERT_EQ(a.particles().size(), b.particles().size());
  for (std::size_t i = 0; i < a.particles().size(); ++i) {
    ASSERT_TRUE(sameBits(a.particles().position(i), b.particles().position(i))) << i;
    ASSERT_TRUE(sameBits(a.particles().velocity(i), b.particles().velocity(i))) << i;
    ASSERT_TRUE(sameBits(a.particles().angularVelocity(i), b.particles().angularVelocity(i))) << i;
  }
  const auto pa = a.history().pairEntries(), pb = b.history().pairEntries();
  ASSERT_EQ(pa.size(), pb.size());
  for (std::size_t k = 0; k < pa.size(); ++k) {
    ASSERT_EQ(pa[k].first, pb[k].first);
    EXPECT_EQ(pa[k].second.bonded, pb[k].second.bonded) << pa[k].first;
    EXPECT_TRUE(sameBits(pa[k].second.spring, pb[k].second.spring)) << pa[k].first;
  }
  ASSERT_EQ(a.history().wallCount(), b.history().wallCount());
}

class HistoryOverRebuilds : public ::testing::TestWithParam<bool> {};

TEST_P(HistoryOverRebuilds, EqualsTheHistoryOfARunThatNeverRebuilds) {
  const bool bonds = GetParam();
  // A skin of 1 m: no particle moves half of it in these steps (one build); 2 mm: the
  // sheared columns cross half of it every few steps.
  System never = bed(1.0, bonds), often = bed(0.002, bonds);
  const double dt = 2e-5;
  VelocityVerlet a(dt), b(dt);
  std::size_t springs = 0, bondsSeen = 0;
  for (int k = 0; k < 1500; ++k) {
    a.step(never, 1.0);
    b.step(often, 1.0);
    for (const auto& [key, e] : never.history().pairEntries()) {
      springs += norm(e.spring) > 0.0 ? 1 : 0;
      bondsSeen += e.bonded ? 1 : 0;
    }
  }
  EXPECT_EQ(never.interactions().contacts().stats().builds, 1u);
  EXPECT_GT(often.interactions().contacts().stats().builds, 10u);
  EXPECT_GT(springs, 0u);
  if (bonds) {
    EXPECT_GT(bondsSeen, 0u);
  }
  expectSameRun(never, often);
}

INSTANTIATE_TEST_SUITE_P(SpringsAndBonds, HistoryOverRebuilds, ::testing::Values(false, true));

} // namespace
