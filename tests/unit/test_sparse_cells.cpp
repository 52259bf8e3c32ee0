// The sparse multi-size cell lists (2, 4, 7): the cell build
// must give the brute-force oracle's list entry for entry (partner and periodic image, in
// the same order), whatever the spread of the particles (clustered, spread over kilometres,
// ejecta at 1e300 m), the size ratio, the periodic axes (particles exactly on the faces, a
// little outside, several periods outside) and the thread count. Lists are integer data:
// the comparison is exact, no tolerance.
#include "electrodem/core/error.hpp"
#include "electrodem/neighbor/mirror_entries.hpp"
#include "electrodem/neighbor/neighbor_list.hpp"
#include "electrodem/state/particles.hpp"
#include "electrodem/state/species.hpp"
#include "support/random.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <omp.h>

using namespace electrodem;
using electrodem::test_support::Rng;

namespace {

enum class Spread { Clustered, Wide, Ejecta };

struct Case {
  std::string name;
  double rSmall, rLarge;
  Spread spread;
  std::array<bool, 3> periodic;
  std::uint64_t seed;
};

SpeciesTable oneSpecies() {
  SpeciesTable t;
  t.add(Species{});
  return t;
}

/// n particles: log-uniform radii in [rSmall, rLarge]; clustered (a dense lump with a few
/// stragglers), spread over a wide region, or a lump plus ejecta at absurd distances. With
/// periodic axes, the box is [-1, 1]^3 and particles sit anywhere in it, some exactly on the
/// faces, some a little outside and a few periods away.
ParticleStore makeParticles(const Case& c, std::size_t n = 400) {
  const SpeciesTable species = oneSpecies();
  ParticleStore s;
  Rng rng{c.seed};
  for (std::size_t k = 0; k < n; ++k) {
    ParticleSpec p;
    p.radius = c.rSmall * std::pow(c.rLarge / c.rSmall, rng.uniform());
    if (c.periodic[0] || c.periodic[1] || c.periodic[2]) {
      p.position = rng.inBox(1.0);
      double* axis[3] = {&p.position.x, &p.position.y, &p.position.z};
      const int a = static_cast<int>(k % 3);
      if (k % 11 == 0) *axis[a] = -1.0;                // exactly on the low face
      if (k % 13 == 0) *axis[a] = 1.0;                 // exactly on the high face
      if (k % 17 == 0) *axis[a] += 0.01;               // a little outside, maybe
      if (k % 29 == 0 && c.periodic[a]) *axis[a] += 4; // two periods away
    } else if (c.spread == Spread::Clustered) {
      p.position = k % 50 == 0 ? rng.inBox(30.0) : rng.inBox(0.4);
    } else if (c.spread == Spread::Wide) {
      p.position = rng.inBox(50.0) * (k % 2 == 0 ? 1.0 : 0.02);
    } else {
      p.position = rng.inBox(0.4);
      if (k % 40 == 0) p.position = Vec3{1e300, -1e300, 5e299} * rng.uniform();
      if (k % 41 == 0) p.position = Vec3{1e6, 3e5, -2e5};
    }
    s.add(p, species);
  }
  return s;
}

NeighborSettings settingsFor(const Case& c, NeighborMethod method) {
  NeighborSettings st;
  st.method = method;
  st.skin = 0.01;
  st.periodic.axes = c.periodic;
  st.periodic.lo = {-1.0, -1.0, -1.0};
  st.periodic.hi = {1.0, 1.0, 1.0};
  return st;
}

void expectSameList(const NeighborList& a, const NeighborList& b, std::size_t n) {
  ASSERT_EQ(a.entryCount(), b.entryCount());
  for (std::size_t i = 0; i < n; ++i) {
    const auto na = a.neighbors(i), nb = b.neighbors(i);
    ASSERT_EQ(na.size(), nb.size()) << "particle " << i;
    for (std::size_t k = 0; k < na.size(); ++k) ASSERT_EQ(na[k], nb[k]) << "particle " << i;
    const auto ia = a.images(i), ib = b.images(i);
    ASSERT_EQ(ia.size(), ib.size());
    for (std::size_t k = 0; k < ia.size(); ++k)
      ASSERT_TRUE(ia[k] == ib[k]) << "particle " << i << " partner " << na[k];
  }
}

class SparseCells : public ::testing::TestWithParam<Case> {};

TEST_P(SparseCells, CellListIsTheBruteForceListEntryForEntry) {
  const Case& c = GetParam();
  const ParticleStore s = makeParticles(c);
  for (const CutoffRule rule : {CutoffRule{.radiusFactor = 1.0, .fixed = 0.0},
                                CutoffRule{.radiusFactor = 0.0, .fixed = 0.3}}) {
    NeighborList cells(rule, settingsFor(c, NeighborMethod::CellList));
    NeighborList brute(rule, settingsFor(c, NeighborMethod::BruteForce));
    cells.build(s);
    brute.build(s);
    expectSameList(cells, brute, s.size());
    // The mirrors the cell build records are those found by bisection in the same list.
    ASSERT_EQ(cells.mirrors().size(), cells.entryCount());
    EXPECT_TRUE(brute.mirrors().empty());
    MirrorEntries bisected;
    bisected.build(brute, s.size());
    for (std::size_t e = 0; e < cells.entryCount(); ++e)
      ASSERT_EQ(cells.mirrors()[e], bisected[e]) << "entry " << e;
    // The test must see pairs (and, when periodic, pairs across the faces): with the 0.3 m
    // cut-off every set has several partners per particle.
    if (rule.fixed == 0.0) continue;
    EXPECT_GT(cells.entryCount(), s.size());
    if (cells.periodic()) {
      std::size_t across = 0;
      for (std::size_t i = 0; i < s.size(); ++i)
        for (const PeriodicImage& m : cells.images(i)) across += m.zero() ? 0 : 1;
      EXPECT_GT(across, 0u);
    }
  }
}

TEST_P(SparseCells, ListDoesNotDependOnTheThreadCount) {
  const Case& c = GetParam();
  const ParticleStore s = makeParticles(c);
  NeighborList one({1.0, 0.0}, settingsFor(c, NeighborMethod::CellList));
  omp_set_num_threads(1);
  one.build(s);
  for (int t : {2, 3, 4}) {
    omp_set_num_threads(t);
    NeighborList many({1.0, 0.0}, settingsFor(c, NeighborMethod::CellList));
    many.build(s);
    expectSameList(one, many, s.size());
  }
  omp_set_num_threads(1);
}

std::vector<Case> cases() {
  const std::array<bool, 3> none{false, false, false};
  return {
      {"mono_clustered", 0.03, 0.0300001, Spread::Clustered, none, 1},
      {"ratio2_clustered", 0.02, 0.04, Spread::Clustered, none, 2},
      {"ratio10_clustered", 0.01, 0.1, Spread::Clustered, none, 3},
      {"ratio5_wide", 0.02, 0.1, Spread::Wide, none, 4},
      {"ratio5_ejecta", 0.02, 0.1, Spread::Ejecta, none, 5},
      {"periodic_yz", 0.02, 0.08, Spread::Clustered, {false, true, true}, 6},
      {"periodic_xyz", 0.02, 0.08, Spread::Clustered, {true, true, true}, 7},
      {"periodic_x", 0.05, 0.05, Spread::Clustered, {true, false, false}, 8},
  };
}

INSTANTIATE_TEST_SUITE_P(Sets, SparseCells, ::testing::ValuesIn(cases()),
                         [](const auto& info) { return info.param.name; });

TEST(SparseCellsClasses, SizeClassesFollowThePowersOfTwoOfTheRadii) {
  // Radii 0.01 and 0.1 (ratio 10): classes [0.01, 0.02) and [0.08, 0.16), i.e. two.
  const SpeciesTable species = oneSpecies();
  ParticleStore s;
  Rng rng{9};
  for (int k = 0; k < 200; ++k) {
    ParticleSpec p;
    p.radius = k % 10 == 0 ? 0.1 : 0.01;
    p.position = rng.inBox(1.0);
    s.add(p, species);
  }
  NeighborList multi({1.0, 0.0}, NeighborSettings{});
  multi.build(s);
  EXPECT_EQ(multi.stats().sizeClasses, 2u);
  NeighborSettings single;
  single.maxSizeClasses = 1;
  NeighborList one({1.0, 0.0}, single);
  one.build(s);
  EXPECT_EQ(one.stats().sizeClasses, 1u);
  expectSameList(multi, one, s.size());
  NeighborList cut({0.0, 0.3}, NeighborSettings{}); // a fixed range: one class
  cut.build(s);
  EXPECT_EQ(cut.stats().sizeClasses, 1u);
}

TEST(SparseCellsClasses, AHugeSphereAmongSmallOnesScansOnlyOccupiedCells) {
  // The fuzzer's find (CI): a sphere of radius 5.5e58 m beside small ones.
  // Its stencil in the small class spans the whole 2^21-per-axis grid; the build must clip it
  // to the occupied cells instead of visiting 2^42 rows (hours). Small spheres spread over
  // 100 m give the small class many occupied cells. The list must still be the brute-force
  // one, and the build must take well under a second (it takes milliseconds; the unclipped
  // stencil took more than the fuzzer's 10 s on two spheres).
  const SpeciesTable species = oneSpecies();
  ParticleStore s;
  Rng rng{21};
  for (int k = 0; k < 300; ++k) {
    ParticleSpec p;
    p.radius = k == 7 ? 5.5e58 : 0.05;
    p.position = k == 7 ? Vec3{5.0, 0.0, 0.0} : rng.inBox(100.0);
    s.add(p, species);
  }
  NeighborSettings brute;
  brute.method = NeighborMethod::BruteForce;
  NeighborList cells({1.0, 0.0}, NeighborSettings{}), oracle({1.0, 0.0}, brute);
  const auto t0 = std::chrono::steady_clock::now();
  cells.build(s);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  oracle.build(s);
  expectSameList(cells, oracle, s.size());
  EXPECT_EQ(cells.neighbors(7).size(), s.size() - 1); // the huge sphere touches everyone
  EXPECT_LT(seconds, 1.0);
}

TEST(SparseCellsPeriodic, GhostsOnlyNearTheFaces) {
  // One particle in the middle, one near the low y face: only the second gets a ghost.
  const SpeciesTable species = oneSpecies();
  ParticleStore s;
  ParticleSpec p;
  p.radius = 0.05;
  p.position = {0, 0, 0};
  s.add(p, species);
  p.position = {0, -0.97, 0};
  s.add(p, species);
  p.position = {0, 0.97, 0}; // 0.06 from the first across the face: in contact range
  s.add(p, species);
  NeighborSettings st;
  st.skin = 0.01;
  st.periodic.axes = {false, true, false};
  st.periodic.lo = {-1, -1, -1};
  st.periodic.hi = {1, 1, 1};
  NeighborList list({1.0, 0.0}, st);
  list.build(s);
  EXPECT_EQ(list.stats().ghosts, 2u);
  ASSERT_EQ(list.neighbors(1).size(), 1u);
  EXPECT_EQ(list.neighbors(1)[0], 2u);
  EXPECT_EQ(list.images(1)[0].y, -1); // particle 2 seen from 1 sits one period below
  EXPECT_EQ(list.images(2)[0].y, 1);
  EXPECT_TRUE(list.neighbors(0).empty());
}

TEST(SparseCellsPeriodic, RangeAboveHalfThePeriodIsRefused) {
  const SpeciesTable species = oneSpecies();
  ParticleStore s;
  ParticleSpec p;
  p.radius = 0.05;
  s.add(p, species);
  NeighborSettings st;
  st.periodic.axes = {false, false, true};
  st.periodic.lo = {-1, -1, -1};
  st.periodic.hi = {1, 1, 1};
  for (NeighborMethod m : {NeighborMethod::CellList, NeighborMethod::BruteForce}) {
    st.method = m;
    NeighborList list({0.0, 0.99}, st); // 0.99 + skin 0.025 > 1 = half the period
    EXPECT_THROW(list.build(s), InvalidArgument);
  }
  st.periodic.hi.z = -1; // an empty period
  EXPECT_THROW(NeighborList({1.0, 0.0}, st), InvalidArgument);
}

} // namespace
