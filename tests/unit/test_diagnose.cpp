// Unit tests of the failure diagnosis: it names non-finite particles, the deepest
// overlaps (checked against a brute-force oracle), the fastest particle and particles
// outside the domain; and a failed implicit step leaves the last accepted state in place.
#include "electrodem/integrate/implicit_staggered.hpp"
#include "electrodem/io/scenario.hpp"
#include "electrodem/sim/diagnose.hpp"
#include "electrodem/sim/run.hpp"
#include "electrodem/system/system.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

using namespace electrodem;

namespace {

/// The default model without gravity (the core default is the paper's -9.81 m/s^2).
ForceModel noGravity() {
  ForceModel m;
  m.gravity.g = {};
  return m;
}

System systemOf(const std::vector<std::pair<Vec3, double>>& spheres, ForceModel m = noGravity()) {
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore ps;
  for (const auto& [r, R] : spheres) ps.add({r, {}, {}, R, 0}, sp);
  return System(std::move(ps), sp, m);
}

bool has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

} // namespace

TEST(Diagnose, NamesEveryNonFiniteParticleAndWhichQuantity) {
  System sys = systemOf({{{0, 0, 0}, 0.1}, {{1, 0, 0}, 0.1}, {{2, 0, 0}, 0.1}, {{3, 0, 0}, 0.1}});
  sys.setTime(0.0123);
  // Injected after the lists were built: what a step that went wrong leaves behind.
  sys.particles().velocity(1).y = std::numeric_limits<double>::quiet_NaN();
  sys.particles().position(3).x = std::numeric_limits<double>::infinity();
  sys.particles().angularVelocity(3).z = std::numeric_limits<double>::quiet_NaN();
  const Diagnosis d = diagnose(sys, FailureKind::Unspecified);
  EXPECT_EQ(d.kind, FailureKind::NonFinite); // classified from the state
  ASSERT_EQ(d.nonFinite.size(), 2u);
  EXPECT_EQ(d.nonFinite[0].id, 1u);
  EXPECT_EQ(d.nonFinite[0].quantities, "velocity");
  EXPECT_EQ(d.nonFinite[1].id, 3u);
  EXPECT_EQ(d.nonFinite[1].quantities, "position, angular velocity");
  EXPECT_TRUE(has(d.findings, "particles 1 (velocity) and 3 (position, angular velocity) are "
                              "not finite"))
      << d.findings;
  EXPECT_TRUE(has(d.cause, "NaN or infinite")) << d.cause;
  const std::string report = failureReport(d, "solver said so");
  EXPECT_TRUE(has(report, "t = 0.0123 s")) << report;
  EXPECT_TRUE(report.starts_with("solver said so. ")) << report;
}

TEST(Diagnose, DeepestOverlapAsFractionOfTheSmallerRadius) {
  // Radii 0.1 and 0.05 at centre distance 0.12: overlap 0.03, 60% of the smaller radius; a
  // second pair overlaps by 10% of 0.1.
  System sys =
      systemOf({{{0, 0, 0}, 0.1}, {{0.12, 0, 0}, 0.05}, {{5, 0, 0}, 0.1}, {{5.19, 0, 0}, 0.1}});
  const Diagnosis d = diagnose(sys, FailureKind::StepFloor);
  ASSERT_EQ(d.overlaps.size(), 2u);
  EXPECT_EQ(d.overlaps[0].i, 0u);
  EXPECT_EQ(d.overlaps[0].j, 1u);
  EXPECT_NEAR(d.overlaps[0].fraction, (0.15 - 0.12) / 0.05, 1e-12);
  EXPECT_EQ(d.overlaps[1].i, 2u);
  EXPECT_EQ(d.overlaps[1].j, 3u);
  EXPECT_NEAR(d.overlaps[1].fraction, (0.2 - 0.19) / 0.1, 1e-12);
  EXPECT_TRUE(has(d.findings, "particles 0 and 1 overlap by 60% of the smaller radius"))
      << d.findings;
  // A deep overlap at a step collapse: the stiffness or the field.
  EXPECT_TRUE(has(d.cause, "particles 0 and 1")) << d.cause;
  EXPECT_TRUE(has(d.cause, "contact stiffness or the field strength may be too high")) << d.cause;
}

TEST(Diagnose, OverlapsMatchABruteForceOracle) {
  // Polydisperse spheres packed densely at random: the binned search must find the same three
  // deepest pairs as the O(N^2) loop.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> pos(0.0, 2.0), rad(0.02, 0.12);
  std::vector<std::pair<Vec3, double>> spheres;
  for (int k = 0; k < 400; ++k) spheres.push_back({{pos(rng), pos(rng), pos(rng)}, rad(rng)});
  System sys = systemOf(spheres);
  std::vector<Overlap> oracle;
  const ParticleStore& s = sys.particles();
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j) {
      const double ov = s.radius(i) + s.radius(j) - norm(s.position(i) - s.position(j));
      if (ov > 0.0) oracle.push_back({i, j, 0, ov / std::min(s.radius(i), s.radius(j))});
    }
  std::sort(oracle.begin(), oracle.end(),
            [](const Overlap& a, const Overlap& b) { return a.fraction > b.fraction; });
  ASSERT_GE(oracle.size(), 3u);
  const Diagnosis d = diagnose(sys, FailureKind::StepFloor);
  ASSERT_EQ(d.overlaps.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(d.overlaps[k].i, oracle[k].i) << k;
    EXPECT_EQ(d.overlaps[k].j, oracle[k].j) << k;
    EXPECT_EQ(d.overlaps[k].fraction, oracle[k].fraction) << k;
  }
}

TEST(Diagnose, WallPenetrationAndFastestParticle) {
  ForceModel m;
  m.gravity.g = {}; // none (the core default is the paper's -9.81 m/s^2)
  m.walls.push_back(Wall{.plane = Plane{.point = {0, 0, 0}, .normal = {0, 0, 1}}});
  System sys = systemOf({{{0, 0, 0.08}, 0.1}, {{1, 0, 1}, 0.1}, {{2, 0, 1}, 0.1}}, m);
  sys.particles().velocity(2) = {3.0, 4.0, 0.0};
  sys.particles().velocity(1) = {0.0, -4.5, 0.0};
  const Diagnosis d = diagnose(sys, FailureKind::StepFloor);
  ASSERT_EQ(d.overlaps.size(), 1u);
  EXPECT_TRUE(d.overlaps[0].isWall());
  EXPECT_EQ(d.overlaps[0].i, 0u);
  EXPECT_NEAR(d.overlaps[0].fraction, 0.2, 1e-12);
  ASSERT_TRUE(d.fastest);
  EXPECT_EQ(*d.fastest, 2u);
  EXPECT_DOUBLE_EQ(d.fastestSpeed, 5.0);
  EXPECT_TRUE(has(d.findings, "particle 0 penetrates wall 0 by 20% of its radius")) << d.findings;
  EXPECT_TRUE(has(d.findings, "the fastest particle, 2, moves at 5 m/s")) << d.findings;
}

TEST(Diagnose, NoContactAtAStepCollapsePointsAtTheFields) {
  System sys = systemOf({{{0, 0, 0}, 0.1}, {{1, 0, 0}, 0.1}});
  const Diagnosis d = diagnose(sys, FailureKind::Diverged);
  EXPECT_TRUE(d.overlaps.empty());
  EXPECT_TRUE(has(d.findings, "no particle touches another or a wall")) << d.findings;
  EXPECT_TRUE(has(d.cause, "field")) << d.cause;
}

TEST(Diagnose, DomainNamesTheParticleItsPositionVelocityAndTime) {
  System sys = systemOf({{{0, 0, 0}, 0.1}, {{0.5, 0, 0}, 0.1}, {{0, 0, 0.9}, 0.1}});
  const DomainBox box{{-1, -1, -1}, {1, 1, 1}};
  EXPECT_FALSE(firstOutside(sys.particles(), box));
  EXPECT_NO_THROW(checkDomain(sys, box));
  sys.particles().position(2).z = 1.25; // on the boundary counts as inside; past it does not
  sys.particles().velocity(2) = {0, 0, 10};
  sys.particles().position(1).x = 1.0;
  sys.setTime(0.05025);
  ASSERT_TRUE(firstOutside(sys.particles(), box));
  EXPECT_EQ(*firstOutside(sys.particles(), box), 2u);
  try {
    checkDomain(sys, box);
    FAIL() << "no SolverError";
  } catch (const SolverError& e) {
    EXPECT_EQ(e.kind(), FailureKind::LeftDomain);
    const std::string msg = e.what();
    EXPECT_TRUE(has(msg, "particle 2 left the domain")) << msg;
    EXPECT_TRUE(has(msg, "t = 0.05025 s")) << msg;
    EXPECT_TRUE(has(msg, "position (0, 0, 1.25) m")) << msg;
    EXPECT_TRUE(has(msg, "velocity (0, 0, 10) m/s")) << msg;
  }
  const Diagnosis d = diagnose(sys, FailureKind::Unspecified, &box);
  EXPECT_EQ(d.kind, FailureKind::LeftDomain);
  ASSERT_TRUE(d.outside);
  EXPECT_EQ(*d.outside, 2u);
}

TEST(Diagnose, AFailedImplicitStepLeavesTheLastAcceptedState) {
  // Two very stiff spheres driven into each other with the step floor at dt0: the first
  // restart throws. The state must then be the one after the last accepted step, bit for bit.
  const io::Scenario sc = io::parseScenario(R"(
[scenario]
name = "stiff"
duration = 1.0
[[species]]
name = "a"
kp0 = 1e13
[[particles.inline]]
position = [0.0, 0.0, 0.0]
velocity = [5.0, 0.0, 0.0]
radius = 0.05
species = "a"
[[particles.inline]]
position = [0.2, 0.0, 0.0]
velocity = [-5.0, 0.0, 0.0]
radius = 0.05
species = "a"
[integrator]
dt0 = 2.5e-4
dt_min = 2.5e-4
)",
                                            "stiff.toml");
  io::BuiltScenario b = io::build(sc);
  System sys(std::move(b.particles), b.species, b.model, b.neighbors);
  auto integ = b.makeIntegrator();
  ASSERT_TRUE(integ->keepsStateOnFailure());
  std::vector<Vec3> r, v, w;
  double t = 0.0, dt = 0.0;
  bool failed = false;
  for (int k = 0; k < 1000 && !failed; ++k) {
    const ParticleStore& s = sys.particles();
    r.assign(s.positions().begin(), s.positions().end());
    v.assign(s.velocities().begin(), s.velocities().end());
    w.assign(s.angularVelocities().begin(), s.angularVelocities().end());
    t = sys.time();
    dt = integ->currentDt();
    try {
      integ->step(sys, 1.0);
    } catch (const SolverError& e) {
      failed = true;
      EXPECT_EQ(e.kind(), FailureKind::StepFloor) << e.what();
      EXPECT_TRUE(has(e.what(), "at t = ")) << e.what();
    }
  }
  ASSERT_TRUE(failed) << "the stiff contact never drove dt below its floor";
  EXPECT_GT(t, 0.0); // some steps were accepted before the contact
  EXPECT_EQ(sys.time(), t);
  EXPECT_EQ(integ->currentDt(), dt);
  const ParticleStore& s = sys.particles();
  for (std::size_t i = 0; i < s.size(); ++i) {
    EXPECT_EQ(s.position(i).x, r[i].x) << i;
    EXPECT_EQ(s.velocity(i).x, v[i].x) << i;
    EXPECT_EQ(s.angularVelocity(i).y, w[i].y) << i;
  }
  // The failure came at the contact: touching already, or touching within the failed step
  // (whose trial positions were undone).
  const Diagnosis d = diagnose(sys, FailureKind::StepFloor);
  if (d.overlaps.empty()) {
    ASSERT_TRUE(d.nextContact);
    EXPECT_EQ(d.nextContact->i, 0u);
    EXPECT_EQ(d.nextContact->j, 1u);
    EXPECT_LE(d.nextContact->timeToContact, dt);
    const Vec3 dr = s.position(1) - s.position(0);
    const double closing = -dot(s.velocity(1) - s.velocity(0), dr) / norm(dr);
    EXPECT_DOUBLE_EQ(d.nextContact->closingSpeed, closing);
    EXPECT_DOUBLE_EQ(d.nextContact->timeToContact, (norm(dr) - 0.1) / closing);
    EXPECT_TRUE(has(d.cause, "the contact about to form (particles 0 and 1 would touch in"))
        << d.cause;
  } else {
    EXPECT_EQ(d.overlaps[0].i, 0u);
    EXPECT_EQ(d.overlaps[0].j, 1u);
  }
}
