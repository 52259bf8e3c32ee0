// The particle store in cell order: the permutation of the store (ids with their particles),
// the cell order itself, the contact history re-keyed (springs negated where a pair's lower
// index changes sides), the integrators' caches, a run loop that sorts every few steps
// against one that never does, snapshots of a sorted store restored into a fresh System, and
// outputs that list particles by id whatever the store's order.
#include "electrodem/core/error.hpp"
#include "electrodem/integrate/implicit_staggered.hpp"
#include "electrodem/integrate/velocity_verlet.hpp"
#include "electrodem/io/output.hpp"
#include "electrodem/neighbor/cell_order.hpp"
#include "electrodem/sim/observables.hpp"
#include "electrodem/sim/run.hpp"
#include "electrodem/sim/snapshot.hpp"
#include "electrodem/system/system.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <string>
#include <vector>

using namespace electrodem;

namespace {

bool sameBits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}
bool sameBits(const Vec3& a, const Vec3& b) {
  return sameBits(a.x, b.x) && sameBits(a.y, b.y) && sameBits(a.z, b.z);
}

/// The index of the particle with id `id`.
std::size_t indexOf(const ParticleStore& s, std::uint64_t id) {
  const auto ids = s.ids();
  const auto it = std::find(ids.begin(), ids.end(), id);
  EXPECT_NE(it, ids.end()) << id;
  return static_cast<std::size_t>(it - ids.begin());
}

/// A small heap of touching spheres on the wall z = 0 under gravity along -z, in an order
/// that is not spatial (every 7th of the lattice's list): Hertz contacts with Mindlin
/// friction (springs). Each particle has at most a dozen contacts.
System makeHeap() {
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore ps;
  const double R = 0.05;
  std::vector<Vec3> at;
  for (int layer = 0; layer < 3; ++layer)
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 3; ++j)
        at.push_back(
            {(i + 0.5 * layer) * 1.98 * R, (j + 0.5 * layer) * 1.98 * R, R * (0.99 + 1.6 * layer)});
  // Not in spatial order: a fixed shuffle (every 7th, modulo the count).
  for (std::size_t k = 0; k < at.size(); ++k) {
    const std::size_t from = (k * 7) % at.size();
    ps.add({at[from],
            {0.01 * std::sin(1.0 + static_cast<double>(k)), 0.02, -0.01},
            {0.0, 3.0 * std::cos(static_cast<double>(k)), 1.0 / 7.0},
            R,
            0},
           sp);
  }
  ForceModel m;
  m.gravity.g = {0.0, 0.0, -9.81};
  m.friction = MindlinFriction{};
  m.walls.push_back(Wall{.plane = Plane{.point = {0.0, 0.0, 0.0}, .normal = {0.0, 0.0, 1.0}}});
  return System(std::move(ps), sp, m);
}

/// The reversed order: every pair's lower index changes sides.
std::vector<std::size_t> reversed(std::size_t n) {
  std::vector<std::size_t> order(n);
  std::iota(order.rbegin(), order.rend(), std::size_t{0});
  return order;
}

} // namespace

// ------------------------------------------------------------ the store and the order

TEST(ParticleOrder, PermuteMovesEveryArrayAndTheIds) {
  System sys = makeHeap();
  const ParticleStore before = sys.particles();
  ParticleStore s = before;
  const std::vector<std::size_t> order = cellOrder(s, sortCellSize(s));
  ASSERT_FALSE(std::is_sorted(order.begin(), order.end())); // the heap is not in cell order
  s.image(order[3]) = ImageCount{1, -2, 3};
  s.permute(order);
  EXPECT_FALSE(s.idsIncrease());
  EXPECT_FALSE(s.idsAreIndices());
  for (std::size_t k = 0; k < s.size(); ++k) {
    const std::size_t i = order[k];
    EXPECT_EQ(s.id(k), before.id(i));
    EXPECT_TRUE(sameBits(s.position(k), before.position(i)));
    EXPECT_TRUE(sameBits(s.velocity(k), before.velocity(i)));
    EXPECT_TRUE(sameBits(s.angularVelocity(k), before.angularVelocity(i)));
    EXPECT_EQ(s.radius(k), before.radius(i));
    EXPECT_EQ(s.mass(k), before.mass(i));
  }
  EXPECT_EQ(s.image(3), (ImageCount{1, -2, 3}));
  // idOrder lists the indices by id: here the inverse permutation.
  const std::vector<std::size_t> byId = s.idOrder();
  for (std::size_t k = 0; k < byId.size(); ++k) EXPECT_EQ(s.id(byId[k]), k);
  // Back in id order: everything as before, ids equal to indices again.
  s.permute(byId);
  EXPECT_TRUE(s.idsIncrease());
  EXPECT_TRUE(s.idsAreIndices());
  for (std::size_t i = 0; i < s.size(); ++i)
    EXPECT_TRUE(sameBits(s.position(i), before.position(i)));
}

TEST(ParticleOrder, PermuteRefusesWhatIsNotAPermutation) {
  ParticleStore s = makeHeap().particles();
  std::vector<std::size_t> order(s.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  order[2] = order[1]; // repeated
  EXPECT_THROW(s.permute(order), InvalidArgument);
  order[2] = s.size(); // out of range
  EXPECT_THROW(s.permute(order), InvalidArgument);
  order.pop_back(); // too short
  EXPECT_THROW(s.permute(order), InvalidArgument);
  EXPECT_TRUE(s.idsAreIndices()); // nothing changed
}

// Row-major cells: x first, then y, then z; ties and the cell's members in index order; a
// non-finite centre last.
TEST(ParticleOrder, CellOrderIsRowMajorByCell) {
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore s;
  const double inf = std::numeric_limits<double>::infinity();
  for (const Vec3 r : {Vec3{2.5, 0.5, 0.5}, Vec3{0.5, 1.5, 0.5}, Vec3{0.5, 0.5, 1.5},
                       Vec3{0.6, 0.6, 0.6}, Vec3{0.5, 0.5, 0.5}})
    s.add({r, {}, {}, 0.1, 0}, sp);
  s.position(3) = {inf, 0.0, 0.0}; // after add(), which refuses it
  // Cells of 1 m from the smallest corner (0.5, 0.5, 0.5): 4 in (0,0,0), 2 (0,0,1), 1 (0,1,0),
  // 0 (2,0,0), 3 last.
  EXPECT_EQ(cellOrder(s, 1.0), (std::vector<std::size_t>{4, 2, 1, 0, 3}));
  EXPECT_THROW(cellOrder(s, 0.0), InvalidArgument);
  EXPECT_THROW(cellOrder(s, std::nan("")), InvalidArgument);
  EXPECT_DOUBLE_EQ(sortCellSize(s), 0.2);
}

// ------------------------------------------------------------ the history and the forces

// Re-keyed entries keep their bond flag; a spring whose pair's lower index changed sides is
// negated (the tangential displacement of the lower particle relative to the higher one);
// walls follow their particle.
TEST(ParticleOrder, HistoryFollowsItsParticles) {
  PairHistory h;
  h.pair(0, 1) = ContactHistory{.bonded = true, .spring = {1.0, 2.0, 3.0}};
  h.pair(1, 3) = ContactHistory{.bonded = false, .spring = {-1.0, 0.5, 0.0}};
  h.wall(2, 0).spring = {0.0, 0.0, 4.0};
  // Old index order[k] goes to k: 0 -> 1, 1 -> 3, 2 -> 0, 3 -> 2.
  const std::vector<std::size_t> order{2, 0, 3, 1};
  h.permuteParticles(order);
  ASSERT_EQ(h.pairCount(), 2u);
  const ContactHistory* a = h.findPair(1, 3); // old (0, 1): still lower first
  ASSERT_NE(a, nullptr);
  EXPECT_TRUE(a->bonded);
  EXPECT_TRUE(sameBits(a->spring, Vec3{1.0, 2.0, 3.0}));
  const ContactHistory* b = h.findPair(2, 3); // old (1, 3): the lower is now old 3
  ASSERT_NE(b, nullptr);
  EXPECT_FALSE(b->bonded);
  EXPECT_TRUE(sameBits(b->spring, Vec3{1.0, -0.5, -0.0}));
  ASSERT_NE(h.findWall(0, 0), nullptr);
  EXPECT_TRUE(sameBits(h.findWall(0, 0)->spring, Vec3{0.0, 0.0, 4.0}));
  EXPECT_EQ(h.findWall(2, 0), nullptr);
}

// After a few steps (springs and a bonded contact in the history), the reordered System's
// forces are, particle by particle, those of the System in its own order. Each pair's force
// is evaluated with its two particles swapped, and IEEE arithmetic is exactly antisymmetric
// in that swap (a - b = -(b - a), sums and products commute), and each particle's sum then
// adds the same terms in another order. The terms of a sum agree bit for bit, so the sums
// differ by reassociation only: at most (k - 1) eps sum |terms| for k terms (Higham, 2002,
// §4.2); with k <= 12 contacts plus the body forces and terms below 100 times the largest net
// force of the heap, 1e-12 of that force bounds it. A wrong spring sign is O(1).
TEST(ParticleOrder, ForcesAgreeParticleByParticleAfterAReorder) {
  System a = makeHeap();
  VelocityVerlet va(1e-5);
  advanceTo(a, va, 3e-4);
  ASSERT_GT(a.history().pairCount(), 0u);
  System b = a;
  VelocityVerlet vb = va;
  reorderParticles(b, vb, reversed(b.particles().size()));
  std::vector<Vec3> fa, ma, fb, mb;
  a.computeForces(1e-5, EvalPoint::Trial, fa, ma);
  b.computeForces(1e-5, EvalPoint::Trial, fb, mb);
  double scale = 0.0;
  for (const Vec3& f : fa) scale = std::max(scale, norm(f));
  ASSERT_GT(scale, 0.0);
  for (std::size_t i = 0; i < fa.size(); ++i) {
    const std::size_t k = indexOf(b.particles(), a.particles().id(i));
    EXPECT_LE(norm(fa[i] - fb[k]), 1e-12 * scale) << i;
    EXPECT_LE(norm(ma[i] - mb[k]), 1e-12 * scale) << i;
  }
  // The control: the same comparison without the spring negation sees the difference.
  System c = a;
  VelocityVerlet vc = va;
  const std::vector<std::size_t> order = reversed(c.particles().size());
  c.reorderParticles(order);
  vc.particlesReordered(order);
  std::vector<std::pair<std::uint64_t, ContactHistory>> flipped = c.history().pairEntries();
  for (auto& [key, h] : flipped) h.spring = -h.spring;
  c.history().assignPairs(flipped);
  std::vector<Vec3> fc, mc;
  c.computeForces(1e-5, EvalPoint::Trial, fc, mc);
  double worst = 0.0;
  for (std::size_t i = 0; i < fa.size(); ++i)
    worst = std::max(worst, norm(fa[i] - fc[indexOf(c.particles(), a.particles().id(i))]));
  EXPECT_GT(worst, 1e-6 * scale);
}

// ------------------------------------------------------------ the run loop

namespace {

/// Runs the heap for `steps` Verlet steps in a RunLoop that sorts every `sortEvery` steps.
System runHeap(std::size_t steps, std::size_t sortEvery, std::size_t* sorted = nullptr) {
  System sys = makeHeap();
  VelocityVerlet vv(1e-5);
  RunSchedule sched;
  sched.duration = static_cast<double>(steps) * 1e-5;
  sched.outputInterval = sched.duration;
  sched.sortEvery = sortEvery;
  RunLoop loop(sys, vv, sched, RunObservers{}, RunCounters{}, 0, 0.0);
  loop.advance();
  if (sorted) *sorted = sys.particles().idsIncrease() ? 0 : 1;
  return sys;
}

} // namespace

// The same trajectories up to the order of the force sums: after 60 steps (the heap settles
// under gravity and friction) every particle is where the never-sorted run puts it to 1e-12 m.
// Differences start at round-off (1e-17 m on these 0.1 m coordinates) and grow with the
// contact dynamics, at most by e^(omega t) with omega t < 2 here (contact period about 2e-4
// s, t = 6e-4 s): 1e-12 m leaves four orders above that and is a thousandth of the overlaps.
TEST(ParticleOrder, RunLoopSortingGivesTheSameTrajectories) {
  std::size_t sorted = 0;
  const System a = runHeap(60, 0);
  const System b = runHeap(60, 25, &sorted);
  EXPECT_EQ(sorted, 1u); // the store is in cell order, not id order
  ASSERT_EQ(a.particles().size(), b.particles().size());
  for (std::size_t i = 0; i < a.particles().size(); ++i) {
    const std::size_t k = indexOf(b.particles(), a.particles().id(i));
    EXPECT_LE(norm(a.particles().position(i) - b.particles().position(k)), 1e-12) << i;
    EXPECT_LE(norm(a.particles().velocity(i) - b.particles().velocity(k)), 1e-9) << i;
  }
  // Outputs by id: the final state lists the same ids in the same order, the analysis the
  // same clusters.
  const std::string ca = finalCsv(a.particles()), cb = finalCsv(b.particles());
  auto ids = [](const std::string& csv) {
    std::vector<std::string> out;
    for (std::size_t p = csv.find('\n'); p != std::string::npos && p + 1 < csv.size();
         p = csv.find('\n', p + 1))
      out.push_back(csv.substr(p + 1, csv.find(',', p + 1) - p - 1));
    return out;
  };
  EXPECT_EQ(ids(ca), ids(cb));
  const StateAnalysis sa = analyze(a), sb = analyze(b);
  EXPECT_EQ(sa.clusters.sizes, sb.clusters.sizes);
  for (std::size_t i = 0; i < a.particles().size(); ++i)
    EXPECT_EQ(sa.clusters.id[i], sb.clusters.id[indexOf(b.particles(), a.particles().id(i))]);
}

// Without pair forces every particle's force is its own: sorting changes no sum, and the
// run by id is bit for bit the run that never sorted.
TEST(ParticleOrder, WithoutContactsSortingChangesNoBit) {
  auto run = [](std::size_t sortEvery) {
    System sys = makeHeap();
    ForceModel m = sys.forceField().model();
    m.contacts = false;
    m.walls.clear();
    System free(sys.particles(), sys.forceField().species(), m);
    VelocityVerlet vv(1e-5);
    RunSchedule sched;
    sched.duration = 40e-5;
    sched.outputInterval = sched.duration;
    sched.sortEvery = sortEvery;
    RunLoop loop(free, vv, sched, RunObservers{}, RunCounters{}, 0, 0.0);
    loop.advance();
    return free;
  };
  const System a = run(0), b = run(7);
  EXPECT_FALSE(b.particles().idsIncrease());
  EXPECT_EQ(finalCsv(a.particles()), finalCsv(b.particles()));
  EXPECT_EQ(vtpFrame(a), vtpFrame(b));
}

// ------------------------------------------------------------ snapshots

// A snapshot of a sorted store, restored into a System built afresh in id order (a resumed
// run), takes the snapshot's order and continues bit for bit; and a snapshot in id order
// restored into a sorted System (a rewind past a sort) puts the store back in that order.
template <class MakeIntegrator>
void expectResumeAcrossSorts(MakeIntegrator make) {
  System a = makeHeap();
  std::unique_ptr<Integrator> ia = make();
  advanceTo(a, *ia, 2e-4);
  const Snapshot early = capture(a, *ia);
  sortByCell(a, *ia);
  ASSERT_FALSE(a.particles().idsIncrease());
  advanceTo(a, *ia, 3e-4);
  const Snapshot snap = capture(a, *ia);
  System b = makeHeap();
  std::unique_ptr<Integrator> ib = make();
  restore(snap, b, *ib);
  ASSERT_EQ(std::vector<std::uint64_t>(b.particles().ids().begin(), b.particles().ids().end()),
            snap.ids);
  advanceTo(a, *ia, 6e-4);
  advanceTo(b, *ib, 6e-4);
  for (std::size_t i = 0; i < a.particles().size(); ++i) {
    EXPECT_TRUE(sameBits(a.particles().position(i), b.particles().position(i))) << i;
    EXPECT_TRUE(sameBits(a.particles().angularVelocity(i), b.particles().angularVelocity(i)));
  }
  // Rewind the sorted b to the early state in id order: the same as a fresh run from it.
  restore(early, b, *ib);
  EXPECT_TRUE(b.particles().idsAreIndices());
  System c = makeHeap();
  std::unique_ptr<Integrator> ic = make();
  restore(early, c, *ic);
  advanceTo(b, *ib, 4e-4);
  advanceTo(c, *ic, 4e-4);
  for (std::size_t i = 0; i < b.particles().size(); ++i)
    EXPECT_TRUE(sameBits(b.particles().position(i), c.particles().position(i))) << i;
}

TEST(ParticleOrder, VerletResumesAcrossSortsBitForBit) {
  expectResumeAcrossSorts([] { return std::make_unique<VelocityVerlet>(1e-5); });
}

TEST(ParticleOrder, ImplicitResumesAcrossSortsBitForBit) {
  expectResumeAcrossSorts([] {
    ImplicitParams p;
    p.control.dtInitial = 1e-6;
    p.control.dtMax = 2e-5;
    return std::make_unique<ImplicitStaggered>(p);
  });
}

// setNextId refuses an id at or below one held, in increasing order (its O(1) path, the
// last id) and after a permutation (the largest id anywhere).
TEST(ParticleOrder, SetNextIdStaysAboveEveryIdHeld) {
  SpeciesTable species;
  species.add(Species{});
  ParticleStore s;
  ParticleSpec p;
  p.radius = 1e-3;
  for (const std::uint64_t id : {3u, 7u, 20u}) {
    s.setNextId(id);
    s.add(p, species);
  }
  EXPECT_THROW(s.setNextId(20), InvalidArgument);
  EXPECT_NO_THROW(s.setNextId(21));
  const std::vector<std::size_t> order{2, 0, 1};
  s.permute(order);
  ASSERT_FALSE(s.idsIncrease());
  EXPECT_THROW(s.setNextId(20), InvalidArgument);
  EXPECT_THROW(s.setNextId(8), InvalidArgument);
  EXPECT_NO_THROW(s.setNextId(21));
}

// copyRange (a process's share of a scenario): every field of the particles in the range,
// bit for bit, with their ids and image counts, and the whole store's next id, so that the
// shares' union is the store; a range outside it is refused.
TEST(ParticleOrder, CopyRangeKeepsEveryFieldTheIdsAndTheNextId) {
  SpeciesTable species;
  species.add(Species{});
  species.add(Species{.name = "heavy", .density = 5000.0});
  ParticleStore s;
  for (std::uint64_t k = 0; k < 6; ++k) {
    ParticleSpec p;
    p.position = {0.1 * static_cast<double>(k), std::sqrt(2.0 + static_cast<double>(k)), -1.0};
    p.velocity = {1.0 / 3.0, -static_cast<double>(k), 0.5};
    p.angularVelocity = {0.0, 1.0 / 7.0, static_cast<double>(k)};
    p.radius = 1e-3 * (1.0 + static_cast<double>(k % 3));
    p.species = static_cast<std::uint32_t>(k % 2);
    p.charge = -1e-9 * static_cast<double>(k);
    p.sign = k % 2 == 0 ? 1 : -1;
    p.temperature = 300.0 + static_cast<double>(k);
    s.setNextId(10 + 3 * k);
    s.add(p, species);
    s.image(k) = {static_cast<std::int32_t>(k), -1, 2};
  }
  s.setNextId(40);
  for (const auto& [first, last] : {std::pair<std::size_t, std::size_t>{0, 2}, {2, 6}, {3, 3}}) {
    const ParticleStore c = s.copyRange(first, last, species);
    ASSERT_EQ(c.size(), last - first);
    EXPECT_EQ(c.nextId(), 40u);
    for (std::size_t k = 0; k < c.size(); ++k) {
      const std::size_t i = first + k;
      EXPECT_EQ(c.id(k), s.id(i));
      EXPECT_EQ(c.image(k), s.image(i));
      EXPECT_TRUE(sameBits(c.position(k), s.position(i)));
      EXPECT_TRUE(sameBits(c.velocity(k), s.velocity(i)));
      EXPECT_TRUE(sameBits(c.angularVelocity(k), s.angularVelocity(i)));
      EXPECT_TRUE(sameBits(c.radius(k), s.radius(i)));
      EXPECT_TRUE(sameBits(c.mass(k), s.mass(i)));
      EXPECT_TRUE(sameBits(c.inertia(k), s.inertia(i)));
      EXPECT_TRUE(sameBits(c.charge(k), s.charge(i)));
      EXPECT_TRUE(sameBits(c.temperature(k), s.temperature(i)));
      EXPECT_EQ(c.sign(k), s.sign(i));
      EXPECT_EQ(c.species(k), s.species(i));
    }
  }
  EXPECT_THROW((void)s.copyRange(4, 3, species), InvalidArgument);
  EXPECT_THROW((void)s.copyRange(2, 7, species), InvalidArgument);
}
