// Unit tests of the impact recorder: a sphere dropped onto a wall
// hits at the free-fall speed, a particle created touching a wall has no impact, the
// per-species statistics against hand values, and resume / rewind.
#include "electrodem/integrate/velocity_verlet.hpp"
#include "electrodem/sim/impacts.hpp"
#include "electrodem/system/system.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using namespace electrodem;

namespace {

constexpr double kG = 9.81, kR = 0.01, kK = 1.0e4; // gravity, radius, Hooke stiffness [N/m]

/// Spheres of radius kR at the given heights (centres) with vertical velocities, under
/// gravity -g z, no drag, above the wall z = 0; a linear spring without damping, bonds or thermal
/// softening, so the contact force is K delta exactly.
System dropSystem(const std::vector<double>& heights, const std::vector<double>& vz) {
  SpeciesTable sp;
  Species s;
  s.kp0 = kK;
  s.damping = 0.0;
  sp.add(s);
  ParticleStore ps;
  for (std::size_t i = 0; i < heights.size(); ++i)
    ps.add({.position = {0.1 * static_cast<double>(i), 0.0, heights[i]},
            .velocity = {0.0, 0.0, vz[i]},
            .angularVelocity = {},
            .radius = kR},
           sp);
  ForceModel m;
  m.normal = HookeLaw{};
  m.thermal.enabled = false;
  m.bond.enabled = false; // an adhesive bond would hold the one that starts deep in the wall
  m.drag.model = DragModel::None;
  m.gravity.g = {0.0, 0.0, -kG};
  m.walls.push_back(Wall{.plane = Plane{.point = {0.0, 0.0, 0.0}, .normal = {0.0, 0.0, 1.0}}});
  return System(std::move(ps), sp, m);
}

} // namespace

TEST(Impacts, DroppedSphereHitsAtTheFreeFallSpeed) {
  // Dropped from centre height h with v0 downward, it first touches the wall when its centre
  // is at R: v_c = sqrt(v0^2 + 2 g (h - R)). The recorder takes the velocity at the end of
  // the first step with delta > 0. Velocity Verlet is exact for constant acceleration, so up
  // to that step the state is free fall: the recorded speed exceeds v_c by at most g dt (the
  // step ends at most dt after the crossing), less the contact's half kick (dt / 2) K delta / m
  // with delta <= (v_c + g dt) dt.
  const double h = 0.1, v0 = 0.5, dt = 5e-5;
  System sys = dropSystem({h, 0.5 * kR}, {-v0, 0.0}); // the second starts touching the wall
  ImpactRecorder rec(sys);
  VelocityVerlet integ(dt);
  while (sys.time() < 0.2 && rec.impacts().empty()) {
    integ.step(sys, 1.0);
    rec.observe(sys);
  }
  ASSERT_EQ(rec.impacts().size(), 1u);
  const Impact& e = rec.impacts()[0];
  EXPECT_EQ(e.id, 0u);
  const double vc = std::sqrt(v0 * v0 + 2.0 * kG * (h - kR));
  const double m = sys.particles().mass(0);
  const double kick = 0.5 * dt * kK * (vc + kG * dt) * dt / m;
  EXPECT_LE(e.speed, vc + kG * dt + 1e-12);
  EXPECT_GE(e.speed, vc - kick - 1e-12);
  EXPECT_NEAR(e.normalSpeed, e.speed, 1e-12); // straight down
  // t_c = (v_c - v0) / g, and the step ends within dt after it.
  EXPECT_GE(e.t, (vc - v0) / kG - 1e-12);
  EXPECT_LE(e.t, (vc - v0) / kG + dt + 1e-12);
  // More steps: no second impact of the same particle, none of the one that started on it.
  for (int k = 0; k < 1000; ++k) {
    integ.step(sys, 1.0);
    rec.observe(sys);
  }
  EXPECT_EQ(rec.impacts().size(), 1u);
}

TEST(Impacts, StatisticsPerSpeciesAgainstHandValues) {
  std::vector<Impact> v;
  for (double s : {4.0, 1.0, 3.0, 2.0, 5.0})
    v.push_back({.id = 0, .species = 1, .t = 0.0, .speed = s, .normalSpeed = s / 2});
  const std::vector<SpeedStats> st = impactStats(v, 2);
  EXPECT_EQ(st[0].count, 0u);
  EXPECT_EQ(st[0].mean, 0.0);
  EXPECT_EQ(st[1].count, 5u);
  EXPECT_DOUBLE_EQ(st[1].mean, 3.0);
  EXPECT_DOUBLE_EQ(st[1].median, 3.0);
  EXPECT_DOUBLE_EQ(st[1].p10, 1.4); // rank 0.1 * 4 = 0.4 between 1 and 2
  EXPECT_DOUBLE_EQ(st[1].p90, 4.6);
  EXPECT_DOUBLE_EQ(st[1].max, 5.0);
  EXPECT_DOUBLE_EQ(impactStats(v, 2, true)[1].max, 2.5);
}

TEST(Impacts, ResumeAndRewindKeepFirstContactsOnly) {
  System sys = dropSystem({0.5 * kR}, {0.0}); // touching from the start
  ImpactRecorder rec(sys);
  rec.observe(sys);
  EXPECT_TRUE(rec.impacts().empty());
  // A resumed recorder knows the earlier impacts: particle 0 is done.
  System fresh = dropSystem({0.5 * kR, 0.5 * kR}, {0.0, 0.0});
  ImpactRecorder later(dropSystem({1.0, 1.0}, {0.0, 0.0}));
  later.resume({Impact{.id = 0, .species = 0, .t = 0.5, .speed = 1.0, .normalSpeed = 1.0}});
  fresh.setTime(1.0);
  later.observe(fresh);
  ASSERT_EQ(later.impacts().size(), 2u);
  EXPECT_EQ(later.impacts()[1].id, 1u);
  // Back to t = 0.75: the impact at t = 1 is forgotten and can happen again.
  later.rewindTo(0.75);
  ASSERT_EQ(later.impacts().size(), 1u);
  later.observe(fresh);
  EXPECT_EQ(later.impacts().size(), 2u);
}

// A share of the particles (a process's own) records only its own; impacts found elsewhere
// are recorded in the order given, except for particles already done.
TEST(Impacts, ASharedObservationAndRecordGiveTheWholeOnesImpacts) {
  System sys = dropSystem({1.0, 1.0, 1.0}, {0.0, 0.0, 0.0});
  ImpactRecorder whole(sys), left(sys), right(sys), merged(sys);
  for (std::size_t i = 0; i < 3; ++i) sys.particles().position(i).z = 0.5 * kR; // all touch
  sys.setTime(0.25);
  whole.observe(sys);
  const std::vector<std::uint8_t> mine{1, 0, 1}, theirs{0, 1, 0};
  const std::vector<Impact> a = left.observe(sys, mine), b = right.observe(sys, theirs);
  ASSERT_EQ(a.size(), 2u);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(a[0].id, 0u);
  EXPECT_EQ(a[1].id, 2u);
  EXPECT_EQ(b[0].id, 1u);
  EXPECT_TRUE(left.observe(sys, mine).empty()); // reported once
  std::vector<Impact> found{a[0], b[0], a[1]};
  merged.record(found);
  merged.record(found); // again: all done
  ASSERT_EQ(merged.impacts().size(), whole.impacts().size());
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(merged.impacts()[k].id, whole.impacts()[k].id);
    EXPECT_EQ(merged.impacts()[k].speed, whole.impacts()[k].speed);
  }
}
