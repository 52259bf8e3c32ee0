// Particle feeds: counts (rate x duration within one), exit positions and the
// velocity cone, no overlaps, the shortfall of a blocked exit, reproducible and resumable
// draws; inserting into a System: the lists take the particles in without a rebuild and
// equal a build at their reference positions, and a feed at t = 0 gives the bits of a run
// whose particles were all there from the start.
#include "electrodem/core/error.hpp"
#include "electrodem/integrate/implicit_staggered.hpp"
#include "electrodem/integrate/velocity_verlet.hpp"
#include "electrodem/sim/feed.hpp"
#include "electrodem/sim/run.hpp"
#include "electrodem/sim/snapshot.hpp"
#include "electrodem/system/system.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

using namespace electrodem;

namespace {

bool sameBits(const Vec3& a, const Vec3& b) {
  return std::bit_cast<std::uint64_t>(a.x) == std::bit_cast<std::uint64_t>(b.x) &&
         std::bit_cast<std::uint64_t>(a.y) == std::bit_cast<std::uint64_t>(b.y) &&
         std::bit_cast<std::uint64_t>(a.z) == std::bit_cast<std::uint64_t>(b.z);
}

SpeciesTable twoSpecies() {
  SpeciesTable sp;
  sp.add(Species{});
  Species b;
  b.density = 4000.0;
  sp.add(b);
  return sp;
}

/// A nozzle at z = 1 pointing down, a disk exit of radius 0.2, two members.
FeedParams baseParams() {
  FeedParams p;
  p.path.origin = {0.0, 0.0, 1.0};
  p.exitRadius = 0.2;
  p.axis = {0.0, 0.0, -1.0};
  p.speed = 2.0;
  p.speedSpread = 0.5;
  p.coneAngle = 10.0 * std::numbers::pi / 180.0;
  p.start = 0.0;
  p.stop = 1.0;
  p.qbar = 3.0;
  p.seed = 7;
  p.members = {{.species = 0, .radius = 0.01, .countRate = 1000.0, .sign = 1},
               {.species = 1, .radius = 0.015, .countRate = 300.0, .sign = -1}};
  return p;
}

/// Step k's size: irregular, so that the carried remainder sees varied fractions.
double stepSize(std::size_t k) {
  return 1e-3 * (1.0 + 0.37 * static_cast<double>(k % 5));
}

/// Steps k0 ... k1 - 1 from time t: the feed's batches, each added to `store` and all of it
/// moved by v dt (free flight) before the next draw; t is advanced.
std::vector<FeedBatch> runSteps(Feed& feed, ParticleStore& store, const SpeciesTable& sp,
                                std::size_t k0, std::size_t k1, double& t,
                                std::span<const Wall> walls = {}) {
  std::vector<FeedBatch> out;
  for (std::size_t k = k0; k < k1; ++k) {
    const double dt = stepSize(k);
    out.push_back(feed.draw(t, t + dt, store, walls));
    for (const ParticleSpec& s : out.back().particles) store.add(s, sp);
    for (std::size_t i = 0; i < store.size(); ++i) store.position(i) += dt * store.velocity(i);
    t += dt;
  }
  return out;
}

/// Steps from 0 until t >= tEnd.
std::vector<FeedBatch> runFeed(Feed& feed, ParticleStore& store, const SpeciesTable& sp,
                               double tEnd, std::span<const Wall> walls = {}) {
  std::vector<FeedBatch> out;
  double t = 0.0;
  for (std::size_t k = 0; t < tEnd; ++k) {
    auto b = runSteps(feed, store, sp, k, k + 1, t, walls);
    out.push_back(std::move(b.front()));
  }
  return out;
}

} // namespace

TEST(Feed, CountsFollowTheRateWithinOne) {
  const SpeciesTable sp = twoSpecies();
  FeedParams p = baseParams();
  p.start = 0.0123;
  p.stop = 0.0871;
  Feed feed(p, sp);
  ParticleStore store;
  const auto batches = runFeed(feed, store, sp, 0.1);
  std::uint64_t requested = 0, inserted = 0;
  for (const FeedBatch& b : batches) {
    requested += b.requested;
    inserted += b.particles.size();
  }
  // The carried remainder loses nothing but the last fraction: floor(rate x open time) per
  // member, up to the rounding of the summed step sizes.
  const double open = p.stop - p.start;
  EXPECT_NEAR(static_cast<double>(requested), (1000.0 + 300.0) * open, 2.0);
  EXPECT_GE(static_cast<double>(requested), 1300.0 * open - 2.0);
  EXPECT_EQ(feed.state().requested, requested);
  EXPECT_EQ(feed.state().inserted, inserted);
  EXPECT_EQ(feed.state().shortfall, requested - inserted);
  EXPECT_EQ(inserted, requested); // the exit is wide open at these rates
  std::size_t big = 0;
  for (std::size_t i = 0; i < store.size(); ++i) big += store.species(i) == 1;
  EXPECT_NEAR(static_cast<double>(big), 300.0 * open, 1.0);
  EXPECT_EQ(feed.state().insertedBy[1], big);
  EXPECT_EQ(feed.state().insertedBy[0] + big, inserted);
}

TEST(Feed, MassRateGivesTheCountRate) {
  const double m = 2500.0 * (4.0 / 3.0) * std::numbers::pi * 1e-6; // R = 0.01
  EXPECT_NEAR(countRateOfMassRate(250.0 * m, 2500.0, 0.01), 250.0, 1e-12);
}

TEST(Feed, PositionsOnTheExitVelocitiesInTheCone) {
  const SpeciesTable sp = twoSpecies();
  for (const FeedParams::Exit exit : {FeedParams::Exit::Disk, FeedParams::Exit::Rectangle}) {
    FeedParams p = baseParams();
    p.exit = exit;
    p.exitSizeA = 0.4;
    p.exitSizeB = 0.1;
    p.axis = {1.0, 0.0, -1.0}; // tilted: the basis is not the coordinate axes
    Feed feed(p, sp);
    Vec3 e1, e2;
    exitBasis(p.axis, e1, e2);
    const Vec3 a = (1.0 / std::sqrt(2.0)) * p.axis;
    ParticleStore store;
    std::size_t n = 0;
    for (const FeedBatch& b : runFeed(feed, store, sp, 0.05))
      for (const ParticleSpec& s : b.particles) {
        ++n;
        const Vec3 d = s.position - p.path.origin;
        EXPECT_NEAR(dot(d, a), 0.0, 1e-15); // on the exit plane
        if (exit == FeedParams::Exit::Disk)
          EXPECT_LE(norm(d), p.exitRadius * (1 + 1e-15));
        else {
          EXPECT_LE(std::abs(dot(d, e1)), 0.5 * p.exitSizeA * (1 + 1e-15));
          EXPECT_LE(std::abs(dot(d, e2)), 0.5 * p.exitSizeB * (1 + 1e-15));
        }
        const double speed = norm(s.velocity);
        EXPECT_GE(speed, p.speed - p.speedSpread - 1e-14);
        EXPECT_LE(speed, p.speed + p.speedSpread + 1e-14);
        // Within the cone: the angle to the axis at most theta (1e-12: the rounding of the
        // direction built from cos and sin).
        EXPECT_LE(std::acos(std::min(1.0, dot(s.velocity, a) / speed)), p.coneAngle + 1e-12);
        const double q = s.species == 0 ? 3.0 * 4.0 * std::numbers::pi * 1e-4
                                        : 3.0 * 4.0 * std::numbers::pi * 0.015 * 0.015;
        EXPECT_DOUBLE_EQ(s.charge, q); // [charge] per unit area
        EXPECT_EQ(s.sign, s.species == 0 ? 1 : -1);
      }
    EXPECT_GT(n, 50u);
  }
}

TEST(Feed, InsertedParticlesNeverOverlap) {
  const SpeciesTable sp = twoSpecies();
  FeedParams p = baseParams();
  p.exitRadius = 0.06; // crowded: many candidates are drawn again
  p.speed = 0.5;
  p.speedSpread = 0.0;
  p.members[0].countRate = 20000.0;
  Feed feed(p, sp);
  ParticleStore store;
  // A wall just below the exit plane's reach of the larger particles.
  const std::vector<Wall> walls{
      Wall{.plane = Plane{.point = {0.0, 0.0, 0.0}, .normal = {0.0, 0.0, 1.0}}}};
  const auto batches = runFeed(feed, store, sp, 0.02, walls);
  ASSERT_GT(store.size(), 20u);
  // At each insertion the batch is clear of everything present then (the particles move
  // afterwards, and free flight lets them pass through each other): redo the run and check.
  Feed again(p, sp);
  ParticleStore s2;
  double t = 0.0;
  std::uint64_t shortfall = 0;
  for (std::size_t k = 0; k < batches.size(); ++k) {
    const double dt = stepSize(k);
    const FeedBatch b = again.draw(t, t + dt, s2, walls);
    shortfall += b.shortfall;
    for (std::size_t x = 0; x < b.particles.size(); ++x) {
      const ParticleSpec& a = b.particles[x];
      EXPECT_GE(a.position.z, a.radius); // clear of the wall
      for (std::size_t y = x + 1; y < b.particles.size(); ++y)
        EXPECT_GE(norm(a.position - b.particles[y].position), a.radius + b.particles[y].radius);
      for (std::size_t j = 0; j < s2.size(); ++j)
        EXPECT_GE(norm(a.position - s2.position(j)), a.radius + s2.radius(j));
    }
    for (const ParticleSpec& s : b.particles) s2.add(s, sp);
    for (std::size_t i = 0; i < s2.size(); ++i) s2.position(i) += dt * s2.velocity(i);
    t += dt;
  }
  EXPECT_EQ(shortfall, again.state().shortfall);
}

TEST(Feed, BlockedExitReportsTheShortfall) {
  const SpeciesTable sp = twoSpecies();
  FeedParams p = baseParams();
  p.maxAttempts = 20;
  Feed feed(p, sp);
  // A layer of particles on the exit plane, spaced closer than any new particle fits.
  ParticleStore wallOfParticles;
  for (int x = -15; x <= 15; ++x)
    for (int y = -15; y <= 15; ++y)
      wallOfParticles.add({{0.015 * x, 0.015 * y, 1.0}, {}, {}, 0.01, 0}, sp);
  const FeedBatch b = feed.draw(0.0, 0.01, wallOfParticles, {});
  EXPECT_EQ(b.requested, 13u); // 10 + 3: the rates times 0.01 s
  EXPECT_TRUE(b.particles.empty());
  EXPECT_EQ(b.shortfall, b.requested);
  EXPECT_EQ(b.attempts, b.requested * p.maxAttempts);
  EXPECT_EQ(feed.state().shortfall, 13u);
}

TEST(Feed, ReproducibleAndResumable) {
  const SpeciesTable sp = twoSpecies();
  Feed a(baseParams(), sp), b(baseParams(), sp);
  ParticleStore sa, sb;
  double ta = 0.0, tb = 0.0;
  runSteps(a, sa, sp, 0, 20, ta);
  runSteps(b, sb, sp, 0, 9, tb);
  // A fresh feed restored from b's state goes on as a did.
  Feed c(baseParams(), sp);
  c.restore(b.state());
  runSteps(c, sb, sp, 9, 20, tb);
  ASSERT_EQ(sa.size(), sb.size());
  for (std::size_t i = 0; i < sa.size(); ++i) {
    EXPECT_TRUE(sameBits(sa.position(i), sb.position(i))) << i;
    EXPECT_TRUE(sameBits(sa.velocity(i), sb.velocity(i))) << i;
  }
  EXPECT_EQ(a.state().rng, c.state().rng);
  FeedParams other = baseParams();
  other.seed = 8;
  Feed d(other, sp);
  ParticleStore sd;
  runFeed(d, sd, sp, 0.03);
  ASSERT_GT(sd.size(), 0u);
  EXPECT_FALSE(sameBits(sd.position(0), sa.position(0))); // another seed, another stream
  FeedState bad = a.state();
  bad.remainder.pop_back();
  EXPECT_THROW(c.restore(bad), InvalidArgument);
}

// drawsNothing (a distributed run skips the draw's exchanges then) is true exactly where a
// draw requests nothing and leaves the state as it was, bit for bit: steps before start,
// across no part of [start, stop), and after stop, with fractions carried from the steps
// that drew. A draw over a step that overlaps [start, stop) by a sliver is not skipped.
TEST(Feed, DrawsNothingOutsideItsIntervalAndOnlyThere) {
  const SpeciesTable sp = twoSpecies();
  FeedParams p = baseParams();
  p.start = 0.01;
  p.stop = 0.02;
  Feed feed(p, sp);
  ParticleStore store;
  std::size_t skipped = 0, drawn = 0;
  double t = 0.0;
  for (std::size_t k = 0; t < 0.03; ++k) {
    const double dt = stepSize(k);
    const bool nothing = feed.drawsNothing(t, t + dt);
    const FeedState before = feed.state();
    const FeedBatch b = feed.draw(t, t + dt, store, {});
    for (const ParticleSpec& q : b.particles) store.add(q, sp);
    if (nothing) {
      ++skipped;
      EXPECT_EQ(b.requested, 0u) << k;
      EXPECT_EQ(feed.state().rng, before.rng) << k;
      for (std::size_t m = 0; m < before.remainder.size(); ++m)
        EXPECT_EQ(std::bit_cast<std::uint64_t>(feed.state().remainder[m]),
                  std::bit_cast<std::uint64_t>(before.remainder[m]))
            << k;
      EXPECT_EQ(feed.state().requested, before.requested) << k;
    } else {
      ++drawn;
      EXPECT_TRUE(std::min(t + dt, p.stop) > std::max(t, p.start)) << k;
    }
    t += dt;
  }
  EXPECT_GT(skipped, 5u);
  EXPECT_GT(drawn, 3u);
  EXPECT_GT(store.size(), 0u);
  EXPECT_FALSE(feed.drawsNothing(0.0199999, 0.5)); // a sliver of the interval
  EXPECT_FALSE(feed.drawsNothing(0.0, 0.0100001));
  EXPECT_TRUE(feed.drawsNothing(0.0, 0.01));
  EXPECT_TRUE(feed.drawsNothing(0.02, 0.5));
  // The fractions carried are below 1 between steps: a state that says otherwise is refused.
  FeedState bad = feed.state();
  bad.remainder.front() = 1.0;
  EXPECT_THROW(feed.restore(bad), InvalidArgument);
  bad.remainder.front() = -0.5;
  EXPECT_THROW(feed.restore(bad), InvalidArgument);
}

TEST(Feed, BadParametersAreRejected) {
  const SpeciesTable sp = twoSpecies();
  FeedParams p = baseParams();
  p.speedSpread = 3.0; // above the speed
  EXPECT_THROW(Feed(p, sp), InvalidArgument);
  p = baseParams();
  p.coneAngle = 2.0;
  EXPECT_THROW(Feed(p, sp), InvalidArgument);
  p = baseParams();
  p.stop = -1.0;
  EXPECT_THROW(Feed(p, sp), InvalidArgument);
  p = baseParams();
  p.members[1].species = 5;
  EXPECT_THROW(Feed(p, sp), InvalidArgument);
}

// ------------------------------------------------------------ into a System

namespace {

ForceModel feedModel() {
  ForceModel m;
  m.nearField.enabled = true;
  m.nearField.cutoff = 0.2;
  m.walls.push_back(Wall{.plane = Plane{.point = {0.0, 0.0, 0.0}, .normal = {0.0, 0.0, 1.0}}});
  return m;
}

/// Some particles resting and falling near the wall, all of radius 0.01.
ParticleStore basePile(const SpeciesTable& sp) {
  ParticleStore s;
  for (int k = 0; k < 30; ++k)
    s.add({{0.021 * (k % 6) - 0.05, 0.023 * (k / 6) - 0.05, 0.0105 + 0.03 * (k % 3)},
           {0.0, 0.0, -0.1 * (k % 4)},
           {},
           0.01,
           static_cast<std::uint32_t>(k % 2)},
          sp);
  return s;
}

FeedParams systemFeed() {
  FeedParams p = baseParams();
  p.path.origin = {0.0, 0.0, 0.3};
  p.exitRadius = 0.1;
  p.members = {{.species = 0, .radius = 0.01, .countRate = 3000.0, .sign = 1},
               {.species = 1, .radius = 0.01, .countRate = 1000.0, .sign = 1}};
  return p;
}

void expectListsEqual(const NeighborList& a, const NeighborList& b, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    const auto ra = a.neighbors(i), rb = b.neighbors(i);
    ASSERT_EQ(std::vector<std::uint32_t>(ra.begin(), ra.end()),
              std::vector<std::uint32_t>(rb.begin(), rb.end()))
        << "row " << i;
  }
}

} // namespace

TEST(FeedIntoSystem, ListsInsertWithoutARebuild) {
  const SpeciesTable sp = twoSpecies();
  System sys(basePile(sp), sp, feedModel());
  VelocityVerlet vv(1e-5);
  advanceTo(sys, vv, 3e-4); // positions moved off the lists' references
  Feed feed(systemFeed(), sp);
  const std::size_t buildsBefore = sys.interactions().contacts().stats().builds;
  const std::size_t nfBefore = sys.interactions().nearField().stats().builds;
  const FeedBatch b = feed.draw(sys.time(), sys.time() + 1e-2, sys.particles(), {});
  ASSERT_GT(b.particles.size(), 10u);
  const std::size_t first = addParticles(sys, vv, b.particles);
  EXPECT_EQ(first, 30u);
  EXPECT_EQ(sys.particles().id(first), 30u); // new ids after the largest
  EXPECT_EQ(sys.interactions().contacts().stats().builds, buildsBefore); // no rebuild
  EXPECT_EQ(sys.interactions().nearField().stats().builds, nfBefore);
  EXPECT_EQ(sys.interactions().contacts().stats().inserted, b.particles.size());
  // Entry for entry what a build at the references gives (the checkpoint's restore).
  for (const NeighborList* l : {&sys.interactions().contacts(), &sys.interactions().nearField()}) {
    NeighborList fresh(l->rule(), NeighborSettings{});
    fresh.restore(sys.particles(), l->state());
    expectListsEqual(*l, fresh, sys.particles().size());
  }
  // And it goes on: the new particles fall and feel the old ones through the near field.
  advanceTo(sys, vv, 2e-3);
  EXPECT_EQ(sys.particles().size(), 30u + b.particles.size());
  for (std::size_t i = first; i < sys.particles().size(); ++i)
    EXPECT_LT(sys.particles().position(i).z, 0.3);
}

// A feed's batch inserted at t = 0 (before any step) is a System that had those particles
// from the start: the same lists, the same steps, the same bits.
TEST(FeedIntoSystem, InsertionAtStartEqualsParticlesPresentFromTheStart) {
  const SpeciesTable sp = twoSpecies();
  Feed feed(systemFeed(), sp);
  const ParticleStore pile = basePile(sp);
  const FeedBatch b = feed.draw(0.0, 1e-2, pile, {});
  ASSERT_GT(b.particles.size(), 10u);
  ParticleStore all = pile;
  for (const ParticleSpec& s : b.particles) all.add(s, sp);
  for (const bool implicit : {false, true}) {
    System fed(pile, sp, feedModel()), whole(all, sp, feedModel());
    std::unique_ptr<Integrator> ia, ib;
    if (implicit) {
      ImplicitParams ip;
      ip.control.dtInitial = 1e-5;
      ia = std::make_unique<ImplicitStaggered>(ip);
      ib = std::make_unique<ImplicitStaggered>(ip);
    } else {
      ia = std::make_unique<VelocityVerlet>(1e-5);
      ib = std::make_unique<VelocityVerlet>(1e-5);
    }
    addParticles(fed, *ia, b.particles);
    advanceTo(fed, *ia, 1e-3);
    advanceTo(whole, *ib, 1e-3);
    ASSERT_EQ(fed.particles().size(), whole.particles().size());
    for (std::size_t i = 0; i < all.size(); ++i) {
      EXPECT_TRUE(sameBits(fed.particles().position(i), whole.particles().position(i)))
          << (implicit ? "implicit " : "verlet ") << i;
      EXPECT_TRUE(sameBits(fed.particles().velocity(i), whole.particles().velocity(i))) << i;
    }
  }
}

TEST(FeedIntoSystem, ABadSpecAddsNothing) {
  const SpeciesTable sp = twoSpecies();
  System sys(basePile(sp), sp, feedModel());
  std::vector<ParticleSpec> specs(2);
  specs[0].radius = 0.01;
  specs[0].position = {1.0, 1.0, 1.0};
  specs[1].radius = -1.0;
  EXPECT_THROW(sys.addParticles(specs), InvalidArgument);
  EXPECT_EQ(sys.particles().size(), 30u);
}

// The run loop draws from its feeds after every step; a snapshot with the feeds' states,
// restored into a System built afresh from the scenario's particles, continues bit for bit
// (what --resume does with a checkpoint).
TEST(FeedIntoSystem, RunLoopFeedsAndResumesBitForBit) {
  const SpeciesTable sp = twoSpecies();
  const auto run = [&](System& sys, Integrator& integ, std::vector<Feed>& feeds, double until,
                       std::size_t frames, double lastFrame) {
    RunSchedule sched{.duration = until, .outputInterval = 5e-4, .feeds = &feeds};
    RunLoop loop(sys, integ, sched, {}, {}, frames, lastFrame);
    EXPECT_EQ(loop.advance(), RunLoop::Outcome::Finished);
    return loop.frames();
  };
  System a(basePile(sp), sp, feedModel());
  VelocityVerlet va(1e-5);
  std::vector<Feed> fa{Feed(systemFeed(), sp)};
  run(a, va, fa, 2e-3, 0, 0.0);
  EXPECT_GT(fa[0].state().inserted, 5u);
  EXPECT_EQ(a.particles().size(), 30u + fa[0].state().inserted);

  System b(basePile(sp), sp, feedModel());
  VelocityVerlet vb(1e-5);
  std::vector<Feed> fb{Feed(systemFeed(), sp)};
  const std::size_t frames = run(b, vb, fb, 1e-3, 0, 0.0);
  const Snapshot snap = capture(b, vb);
  ASSERT_FALSE(snap.added.empty());
  System c(basePile(sp), sp, feedModel());
  VelocityVerlet vc(1e-5);
  std::vector<Feed> fc{Feed(systemFeed(), sp)};
  restore(snap, c, vc);
  fc[0].restore(fb[0].state());
  run(c, vc, fc, 2e-3, frames, 1e-3);
  ASSERT_EQ(c.particles().size(), a.particles().size());
  for (std::size_t i = 0; i < a.particles().size(); ++i) {
    EXPECT_EQ(c.particles().id(i), a.particles().id(i));
    EXPECT_TRUE(sameBits(c.particles().position(i), a.particles().position(i))) << i;
    EXPECT_TRUE(sameBits(c.particles().velocity(i), a.particles().velocity(i))) << i;
  }
  EXPECT_EQ(c.particles().nextId(), a.particles().nextId());
  EXPECT_EQ(fc[0].state().inserted, fa[0].state().inserted);
}

// A print starts with no particle: its first kept state (and its first checkpoint) holds
// none. Restored after the feed added some, it must remove them all, not take the empty id
// list for a checkpoint of a format without ids (which holds every scenario particle); a run
// failing after the first insertion went back to it and failed on the particle count.
TEST(FeedIntoSystem, ASnapshotOfNoParticleRestoresAfterAFeed) {
  const SpeciesTable sp = twoSpecies();
  const auto run = [&](System& sys, Integrator& integ, std::vector<Feed>& feeds) {
    RunSchedule sched{.duration = 4e-3, .outputInterval = 1e-3, .feeds = &feeds};
    RunLoop loop(sys, integ, sched, {}, {}, 0, 0.0);
    EXPECT_EQ(loop.advance(), RunLoop::Outcome::Finished);
  };
  System a(ParticleStore{}, sp, feedModel());
  VelocityVerlet va(1e-5);
  std::vector<Feed> fa{Feed(systemFeed(), sp)};
  const Snapshot empty = capture(a, va);
  const FeedState start = fa[0].state();
  run(a, va, fa);
  const std::size_t fed = a.particles().size();
  ASSERT_GT(fed, 3u);
  const std::vector<Vec3> endPositions(a.particles().positions().begin(),
                                       a.particles().positions().end());
  restore(empty, a, va);
  fa[0].restore(start);
  EXPECT_EQ(a.particles().size(), 0u);
  EXPECT_EQ(a.time(), 0.0);
  // And the run from there is the first one again, bit for bit.
  run(a, va, fa);
  ASSERT_EQ(a.particles().size(), fed);
  for (std::size_t i = 0; i < fed; ++i) {
    EXPECT_EQ(a.particles().id(i), i); // the ids the feed gave the first time
    EXPECT_TRUE(sameBits(a.particles().position(i), endPositions[i])) << i;
  }
}

// ------------------------------------------------------------ long prints

TEST(LongPrint, FarFromEveryNozzleByTheMinimumImage) {
  const SpeciesTable sp = twoSpecies();
  ParticleStore s;
  for (const double x : {0.0, 0.9, 1.1, 3.0, -2.9}) s.add({{x, 0.0, 0.0}, {}, {}, 0.01, 0}, sp);
  const std::vector<Vec3> one{{0.0, 0.0, 0.0}};
  // Distances 0, 0.9, 1.1, 3, 2.9 from the origin: beyond 1 are the last three.
  EXPECT_EQ(allFarFrom(s, one, 1.0), (std::vector<std::size_t>{2, 3, 4}));
  // A second nozzle at x = 3 covers the fourth.
  const std::vector<Vec3> two{{0.0, 0.0, 0.0}, {3.0, 0.0, 0.0}};
  EXPECT_EQ(allFarFrom(s, two, 1.0), (std::vector<std::size_t>{2, 4}));
  // From a nozzle at x = 2.5 the particle at x = -2.9 is 5.4 away; periodic along x with
  // period 6 ([-3, 3]) its image at 3.1 is 0.6 away, across the face.
  PeriodicBox box;
  box.axes = {true, false, false};
  box.lo = {-3.0, -1.0, -1.0};
  box.hi = {3.0, 1.0, 1.0};
  const std::vector<Vec3> edge{{2.5, 0.0, 0.0}};
  EXPECT_EQ(allFarFrom(s, edge, 1.0), (std::vector<std::size_t>{0, 1, 2, 4}));
  EXPECT_EQ(allFarFrom(s, edge, 1.0, &box), (std::vector<std::size_t>{0, 1, 2}));
  EXPECT_TRUE(allFarFrom(s, {}, 1.0).size() == s.size()); // no nozzle: everything is far
}

namespace {

/// The cube [-1, 1]^3, periodic along x.
PeriodicBox periodicAlongX() {
  PeriodicBox box;
  box.axes = {true, false, false};
  box.lo = {-1.0, -1.0, -1.0};
  box.hi = {1.0, 1.0, 1.0};
  return box;
}

} // namespace

TEST(LongPrint, APeriodicFeedWrapsAndSeesImages) {
  const SpeciesTable sp = twoSpecies();
  const PeriodicBox box = periodicAlongX();
  // The nozzle 0.5 periods beyond hi (x = 1.1): its particles land wrapped near x = -0.9.
  FeedParams p = baseParams();
  p.path.origin = {1.1, 0.0, 0.5};
  Feed feed(p, sp);
  const FeedBatch b = feed.draw(0.0, 0.01, ParticleStore{}, {}, &box);
  ASSERT_EQ(b.particles.size(), b.requested);
  for (const ParticleSpec& q : b.particles) {
    EXPECT_GE(q.position.x, -1.0);
    EXPECT_LT(q.position.x, 1.0);
    // The exit disk of radius 0.2 about x = 1.1, wrapped: x - 1.1 + 2 in [-0.2, 0.2] or x -
    // 1.1 in [-0.2, 0.2] (the part still inside the box).
    const double dx = q.position.x < 0.0 ? q.position.x + 2.0 - 1.1 : q.position.x - 1.1;
    EXPECT_LE(std::abs(dx), 0.2 + 1e-12);
  }
  // Inserted particles never overlap, by the nearest image too.
  for (std::size_t a = 0; a < b.particles.size(); ++a)
    for (std::size_t c = a + 1; c < b.particles.size(); ++c) {
      Vec3 d = b.particles[a].position - b.particles[c].position;
      d.x -= 2.0 * std::round(d.x / 2.0);
      EXPECT_GE(norm(d), b.particles[a].radius + b.particles[c].radius);
    }
  // A layer blocking the exit only by its image (particles at x ~ -0.9 block a nozzle at x =
  // 1.1): every candidate overlaps, all is shortfall; without the box none is blocked.
  ParticleStore layer;
  for (int x = -20; x <= 20; ++x)
    for (int y = -20; y <= 20; ++y)
      layer.add({{-0.9 + 0.015 * x, 0.015 * y, 0.5}, {}, {}, 0.01, 0}, sp);
  FeedParams q = baseParams();
  q.path.origin = {1.1, 0.0, 0.5};
  q.maxAttempts = 5;
  Feed blocked(q, sp), open(q, sp);
  const FeedBatch bb = blocked.draw(0.0, 0.01, layer, {}, &box);
  EXPECT_TRUE(bb.particles.empty());
  EXPECT_EQ(bb.shortfall, bb.requested);
  const FeedBatch ob = open.draw(0.0, 0.01, layer, {});
  EXPECT_EQ(ob.shortfall, 0u);
}

// A draw reads only the particles that may block its exit (ExitReach::mayBlock): against those
// alone, in another order, it gives the bits of a draw against every particle (what a run
// spread over processes gathers), by the nearest image too, step after step as the exit moves.
TEST(LongPrint, ADrawAgainstTheParticlesThatMayBlockIsTheDrawAgainstAll) {
  const SpeciesTable sp = twoSpecies();
  const PeriodicBox box = periodicAlongX();
  FeedParams p = baseParams();
  p.path.origin = {0.9, 0.0, 0.5}; // the exit straddles the periodic face x = 1
  p.path.kind = NozzlePath::Kind::Line;
  p.path.direction = {0.0, 1.0, 0.0};
  p.path.speed = 5.0;
  p.maxAttempts = 3; // some candidates blocked, some shortfall
  // A layer of mixed radii under the exit's path and beyond the face.
  ParticleStore layer;
  for (int x = -25; x < 25; ++x)
    for (int y = -12; y <= 12; ++y)
      layer.add({{0.04 * x, 0.04 * y, 0.5 + 0.004 * ((x + y) % 3)},
                 {},
                 {},
                 (x + y) % 2 ? 0.006 : 0.009,
                 0},
                sp);
  Feed all(p, sp), some(p, sp);
  std::size_t kept = 0, blockedSome = 0, placed = 0;
  double t = 0.0;
  for (std::size_t k = 0; k < 8; ++k) {
    const double dt = stepSize(k);
    std::vector<Vec3> centres;
    std::vector<double> radii;
    const ExitReach exit = some.exitReach(t + dt);
    for (std::size_t i = layer.size(); i-- > 0;) // reversed: the order does not matter
      if (exit.mayBlock(layer.position(i), layer.radius(i), &box)) {
        centres.push_back(layer.position(i));
        radii.push_back(layer.radius(i));
      }
    kept += centres.size();
    const FeedBatch a = all.draw(t, t + dt, layer, {}, &box);
    const FeedBatch b = some.draw(t, t + dt, centres, radii, {}, &box);
    ASSERT_EQ(a.particles.size(), b.particles.size());
    EXPECT_EQ(a.attempts, b.attempts);
    EXPECT_EQ(a.shortfall, b.shortfall);
    blockedSome += a.attempts > a.particles.size() ? 1 : 0;
    placed += a.particles.size();
    for (std::size_t i = 0; i < a.particles.size(); ++i) {
      EXPECT_TRUE(sameBits(a.particles[i].position, b.particles[i].position));
      EXPECT_TRUE(sameBits(a.particles[i].velocity, b.particles[i].velocity));
    }
    EXPECT_EQ(all.state().rng, some.state().rng);
    t += dt;
  }
  // The case is tested: the exit was blocked at some steps and open at others, and far fewer
  // particles than the layer's were kept.
  EXPECT_GT(blockedSome, 0u);
  EXPECT_GT(placed, 0u);
  EXPECT_LT(kept, layer.size());
  EXPECT_GT(kept, 0u);
  EXPECT_THROW(some.draw(t, t + 1e-3, std::vector<Vec3>(2), std::vector<double>(1), {}, &box),
               InvalidArgument);
}

namespace {

/// Particles: one resting on the wall (deposited) and one falling (in flight), both far from
/// the nozzle at (0, 0, 1); one resting and one in flight near it. The feed is closed (its
/// rates are zero), so only the far rule changes the particle count.
struct FarRun {
  SpeciesTable sp = twoSpecies();
  System sys;
  std::vector<Feed> feeds;
  DomainBox domain;
  explicit FarRun(FarRemoval which)
      : sys(
            [&] {
              ParticleStore s;
              s.add({{3.0, 0.0, 0.0099}, {}, {}, 0.01, 0}, sp);           // far, on the wall
              s.add({{0.0, 3.0, 0.5}, {0.0, 0.0, 1.0}, {}, 0.01, 0}, sp); // far, flying up
              s.add({{0.1, 0.0, 0.0099}, {}, {}, 0.01, 1}, sp);           // near, on the wall
              s.add({{0.0, 0.1, 0.5}, {}, {}, 0.01, 1}, sp);              // near, in flight
              return s;
            }(),
            sp, feedModel()) {
    FeedParams p = systemFeed();
    p.path.origin = {0.0, 0.0, 1.0};
    p.stop = 0.0;
    feeds.emplace_back(p, sp);
    domain.lo = {-10.0, -10.0, -10.0};
    domain.hi = {10.0, 10.0, 10.0};
    domain.farDistance = 2.0;
    domain.farRemoves = which;
    domain.farEvery = 3;
  }
  RunCounters run() {
    // Three steps: the far test runs once, at the last (farEvery = 3), while the resting
    // particles still touch the wall.
    RunSchedule sched{.duration = 3e-4, .outputInterval = 3e-4, .domain = &domain, .feeds = &feeds};
    VelocityVerlet integ(1e-4);
    RunLoop loop(sys, integ, sched, {});
    EXPECT_EQ(loop.advance(), RunLoop::Outcome::Finished);
    return loop.counters();
  }
};

} // namespace

TEST(LongPrint, FarRemovalKeepsTheDepositOrTakesAll) {
  // in_flight: only the far particle that is not deposited goes; all: both far ones.
  FarRun inFlight(FarRemoval::InFlight);
  const RunCounters a = inFlight.run();
  EXPECT_EQ(a.lost, 1u);
  EXPECT_EQ(a.lostFar, 1u);
  ASSERT_EQ(a.lostIds.size(), 1u);
  EXPECT_EQ(a.lostIds[0], 1u);
  EXPECT_EQ(inFlight.sys.particles().size(), 3u);
  FarRun all(FarRemoval::All);
  const RunCounters b = all.run();
  EXPECT_EQ(b.lost, 2u);
  EXPECT_EQ(b.lostFar, 2u);
  EXPECT_EQ(b.lostIds, (std::vector<std::uint64_t>{0, 1}));
  ASSERT_EQ(all.sys.particles().size(), 2u);
  EXPECT_EQ(all.sys.particles().id(0), 2u);
  EXPECT_EQ(all.sys.particles().id(1), 3u);
}

TEST(LongPrint, FarRemovalNeedsAFeed) {
  FarRun r(FarRemoval::All);
  std::vector<Feed> none;
  RunSchedule sched{.duration = 1e-3, .outputInterval = 1e-3, .domain = &r.domain, .feeds = &none};
  VelocityVerlet integ(1e-4);
  EXPECT_THROW(RunLoop(r.sys, integ, sched, {}), InvalidArgument);
}

// A box crossing a periodic face acts on both sides of it (geometry/wall.hpp wallImage): a
// sphere near y = lo meets the part of a pad beyond y = hi through its image one period up,
// with exactly the geometry of that image (a translation by the period changes no bit of the
// relative position here: 4 is a power of two and the coordinates are exact binary fractions).
TEST(LongPrint, ABoxAcrossAPeriodicFaceActsOnBothSides) {
  Wall w;
  w.shape = WallShape::Box;
  w.box = Box{{-1.0, 1.5, -1.0}, {0.0, 2.5, 1.0}}; // a pad whose top is x = 0, over y in [1.5, 2.5]
  const Vec3 near{0.0625, -1.875, 0.25}, image = near + Vec3{0.0, 4.0, 0.0};
  const double R = 0.125;
  EXPECT_FALSE(touchesWall(near, R, w)); // no period: the pad is 3.375 m away along y
  w.period = {0.0, 4.0, 0.0};            // the domain y in [-2, 2]
  w.imageCentre = 0.5 * (w.box.lo + w.box.hi);
  std::vector<ContactGeometry> got, want;
  forEachWallContact(near, R, w, [&](const WallContact& c) { got.push_back(c.g); });
  Wall plain = w;
  plain.period = {};
  forEachWallContact(image, R, plain, [&](const WallContact& c) { want.push_back(c.g); });
  ASSERT_EQ(got.size(), 1u);
  ASSERT_EQ(want.size(), 1u);
  EXPECT_EQ(got[0].delta, want[0].delta);
  EXPECT_EQ(got[0].delta, R - 0.0625); // on the pad's top face
  EXPECT_TRUE(sameBits(got[0].n, want[0].n));
  // A sphere in the middle of the period is far from every image.
  EXPECT_FALSE(touchesWall({0.0625, 0.0, 0.25}, R, w));
  // A plane ignores the period (it may not cut a periodic axis).
  Wall plane;
  plane.plane = Plane{.point = {0.0, 0.0, 0.0}, .normal = {1.0, 0.0, 0.0}};
  plane.period = {0.0, 4.0, 0.0};
  EXPECT_TRUE(sameBits(wallImage(near, plane), near));
}

// A rate x dt beyond any integer (1e25 per second) was cast to an integer count that wrapped
// to nothing; 1e12 per second drew for every one of 1e9 particles. Now the count is kept in
// double, the counters saturate, and only what the exit can hold at once is drawn for.
TEST(Feed, HugeRatesAreCountedAndTheirDrawsBounded) {
  const SpeciesTable sp = twoSpecies();
  for (const double rate : {1e12, 1e25, 1e300}) {
    FeedParams p = baseParams();
    p.members = {{.species = 0, .radius = 0.01, .countRate = rate, .sign = 1}};
    Feed feed(p, sp);
    const double capacity = feed.exitCapacity(0);
    EXPECT_NEAR(capacity, 441.0, 1.0); // ((R + r) / r)^2, rounded down
    ParticleStore none;
    const FeedBatch b = feed.draw(0.0, 1e-3, none, {});
    const double want = rate * 1e-3;
    const double got = static_cast<double>(b.requested);
    if (want < 1.8e19)
      EXPECT_EQ(got, want) << rate;
    else
      EXPECT_EQ(b.requested, std::numeric_limits<std::uint64_t>::max()) << rate;
    EXPECT_GT(b.particles.size(), 0u) << rate;
    EXPECT_LE(static_cast<double>(b.particles.size()), capacity) << rate;
    EXPECT_LE(static_cast<double>(b.attempts), capacity * static_cast<double>(p.maxAttempts))
        << rate;
    if (want < 1.8e19)
      EXPECT_EQ(b.shortfall, b.requested - b.particles.size()) << rate;
    else
      EXPECT_EQ(b.shortfall, std::numeric_limits<std::uint64_t>::max()) << rate;
    // A second step saturates the run's counters instead of wrapping them.
    (void)feed.draw(1e-3, 2e-3, none, {});
    EXPECT_GE(feed.state().requested, b.requested) << rate;
    EXPECT_GE(feed.state().shortfall, b.shortfall) << rate;
  }
}

TEST(Feed, ExitCapacityOfARectangleAndOfAPoint) {
  const SpeciesTable sp = twoSpecies();
  FeedParams p = baseParams();
  p.exit = FeedParams::Exit::Rectangle;
  p.exitSizeA = 0.4;
  p.exitSizeB = 0.1;
  const Feed rect(p, sp);
  EXPECT_NEAR(rect.exitCapacity(0), std::floor(0.42 * 0.12 / (std::numbers::pi * 1e-4)), 1.0);
  p = baseParams();
  p.exitRadius = 0.0;
  EXPECT_EQ(Feed(p, sp).exitCapacity(1), 1.0); // every centre at one point: one sphere
}
