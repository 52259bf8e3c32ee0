// Physics test: the error-controlled adaptive step of the implicit phi-scheme (docs/model.md §9,
// Appendix C, (C.5); §12.2, §12.10, §12.13).
//   accept when Z_K = w_K / TOL <= 1, then dt_new = min(Lambda_K dt, dt_max[, cap dt]);
//   restart with dt = Lambda_K dt when K = K_d and Z_K > 1; stop below the floor dt_min.
#include "electrodem/core/error.hpp"
#include "electrodem/integrate/implicit_staggered.hpp"
#include "electrodem/sim/run.hpp"
#include "support/solver_variant.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

using namespace electrodem;
using electrodem::test_support::testImplicitParams;

namespace {

/// Smooth problem: two particles far apart (1 m), gravity, a weak E field, Stokes drag and a
/// weak near field between them, so the force depends (weakly) on position and velocity and
/// the second sweep's error w_2 is small but not zero.
System smoothSystem() {
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore ps;
  ps.add({{0.0, 0.0, 0.0}, {-1.0, 0.2, 0.0}, {0.0, 0.0, 3.0}, 0.05}, sp);
  ps.add({{0.0, 1.0, 0.0}, {-1.0, -0.1, 0.3}, {}, 0.05}, sp);
  assignCharges(ps, ChargeRule::PerUnitArea, 1.0);
  ForceModel m;
  m.gravity.g = {-9.81, 0, 0};
  m.lorentz.electric = {-10.0, 0.0, 0.0};
  m.drag.model = DragModel::Stokes;
  m.nearField.enabled = true;
  m.nearField.cutoff = std::numeric_limits<double>::infinity(); // all pairs, untapered
  m.nearField.taper = 0.0;
  m.nearField.abar1 = 1e-3;
  m.nearField.abar2 = 1e-6;
  return System(std::move(ps), sp, m);
}

/// Stiff impact: a particle flying at 5 m/s onto a wall 0.1 m away with K_p0 = 1e12 (1e5 times
/// the paper's). The peak overlap is ~0.7 mm (13 J = K_p pi delta^4 / (2R)), where the
/// fixed-point map's contraction factor at the paper's dt_max, h^2/(4m) dF/ddelta with
/// F ~ K_p (delta/R)^2 2 pi R delta, is ~5 > 1: the sweeps cannot converge at dt_max.
System impactSystem(double kp0 = 1e12) {
  SpeciesTable sp;
  Species stiff;
  stiff.kp0 = kp0;
  sp.add(stiff);
  ParticleStore ps;
  ps.add({{0.15, 0.0, 0.0}, {-5.0, 0.5, 0.0}, {}, 0.05}, sp);
  ForceModel m;
  m.gravity.g = {}; // none (the core default is the paper's -9.81 m/s^2)
  m.drag.model = DragModel::None;
  m.walls.push_back(Wall{.plane = Plane{.point = {0.0, 0.0, 0.0}, .normal = {1.0, 0.0, 0.0}}});
  return System(std::move(ps), sp, m);
}

/// A particle (R = 0.05) squeezed between two walls 0.09 apart, off centre (overlaps 6 mm and
/// 4 mm): it cannot escape the contacts, so with an enormous stiffness the fixed-point sweeps
/// at dt_0 oscillate between the walls and diverge. (A particle against a single wall is no
/// such test: the first sweep throws it out of contact, F^{L+1} = 0, and the iteration
/// converges at once to a discrete solution that ejects it.)
System squeezedSystem(double kp0) {
  SpeciesTable sp;
  Species stiff;
  stiff.kp0 = kp0;
  sp.add(stiff);
  ParticleStore ps;
  ps.add({{0.044, 0.0, 0.0}, {-5.0, 0.5, 0.0}, {}, 0.05}, sp);
  ForceModel m;
  m.gravity.g = {}; // none (the core default is the paper's -9.81 m/s^2)
  m.drag.model = DragModel::None;
  m.walls.push_back(Wall{.plane = Plane{.point = {0.0, 0.0, 0.0}, .normal = {1.0, 0.0, 0.0}}});
  m.walls.push_back(Wall{.plane = Plane{.point = {0.09, 0.0, 0.0}, .normal = {-1.0, 0.0, 0.0}}});
  return System(std::move(ps), sp, m);
}

std::vector<StepRecord> runRecords(System& sys, ImplicitStaggered& integ, double tEnd) {
  std::vector<StepRecord> recs;
  advanceTo(sys, integ, tEnd, [&](const System&, const StepRecord& r) { recs.push_back(r); });
  return recs;
}

void expectAllAcceptedWithinTolerance(const std::vector<StepRecord>& recs, double tol) {
  for (std::size_t k = 0; k < recs.size(); ++k) {
    // Z_K = w_K / TOL <= 1 is the acceptance rule itself: no slack.
    EXPECT_LE(recs[k].error / tol, 1.0) << "step " << k << " at t = " << recs[k].t;
    EXPECT_GE(recs[k].sweeps, 1);
  }
}

} // namespace

TEST(AdaptiveStep, SmoothProblemGrowsToDtMax) {
  System sys = smoothSystem();
  const ImplicitParams ip =
      testImplicitParams(); // paper values: dt_0 = 2.5e-6, dt_max = 2.5e-4, TOL = 1e-5, K_d = 10
  ImplicitStaggered integ(ip);
  const auto recs = runRecords(sys, integ, 0.05);
  ASSERT_GE(recs.size(), 3u);
  expectAllAcceptedWithinTolerance(recs, ip.control.tol);
  EXPECT_EQ(recs.front().dt, ip.control.dtInitial);
  // With w_1 = 1 (§12.2), acceptance at K = 2 with w_2 <= TOL gives
  // Lambda_2 = TOL^(1/20) / w_2^(1/4) >= 0.56 / 0.056 = 10; on this smooth problem w_2 is tiny
  // and (C.5) takes dt to dt_max in one step (§12.13: the paper has no growth cap). A predictor
  // makes w_1 itself tiny, so (C.5) grows dt by (TOL / w_1)^(1/(p K_d)) per step instead: more
  // steps to dt_max, but never a shrinking one.
  std::size_t grown = 1; // steps until the proposal is dt_max
  while (grown < recs.size() && recs[grown - 1].nextDt < ip.control.dtMax) ++grown;
  if (ip.predictor == Predictor::None) {
    EXPECT_EQ(recs.front().nextDt, ip.control.dtMax);
  }
  ASSERT_LT(grown, recs.size()) << "dt never reached dt_max";
  for (std::size_t k = 1; k < recs.size(); ++k) {
    // The last step may be shortened to land on the end time (§12.10); all others must not
    // shrink on a smooth problem.
    if (k + 1 < recs.size()) {
      EXPECT_GE(recs[k].dt, recs[k - 1].dt) << "dt must not shrink, step " << k;
    }
    EXPECT_LE(recs[k].dt, ip.control.dtMax);
    EXPECT_EQ(recs[k].restarts, 0);
  }
  // Everything after the growth runs at dt_max (the last one may be shortened to land).
  for (std::size_t k = grown; k + 1 < recs.size(); ++k) EXPECT_EQ(recs[k].dt, ip.control.dtMax);
}

TEST(AdaptiveStep, GrowthCapLimitsTheRatio) {
  System sys = smoothSystem();
  ImplicitParams ip = testImplicitParams();
  ip.control.growthCap = 2.0;
  ImplicitStaggered integ(ip);
  const auto recs = runRecords(sys, integ, 0.01);
  expectAllAcceptedWithinTolerance(recs, ip.control.tol);
  int capped = 0;
  for (std::size_t k = 0; k < recs.size(); ++k) {
    // nextDt = min(Lambda dt, cap dt, dt_max): the ratio is at most the cap, up to the rounding
    // of one multiplication (1 ulp).
    EXPECT_LE(recs[k].nextDt / recs[k].dt, 2.0 * (1 + 2e-16)) << "step " << k;
    if (recs[k].nextDt == 2.0 * recs[k].dt) ++capped;
  }
  EXPECT_GT(capped, 0) << "the cap never bound";
  if (ip.predictor != Predictor::None) return; // Lambda >= 10 below needs w_1 = 1
  // The cap binds (Lambda >= 10 here): dt doubles from 2.5e-6 until dt_max = 100 dt_0, i.e.
  // 2.5e-6 * 2^k for k = 0..6, then 2.5e-4 from the 8th step on.
  ASSERT_GE(recs.size(), 9u);
  for (int k = 0; k < 7; ++k) EXPECT_DOUBLE_EQ(recs[k].dt, 2.5e-6 * (1 << k)) << "step " << k;
  EXPECT_EQ(recs[7].dt, ip.control.dtMax);
  EXPECT_EQ(capped, 6);
}

TEST(AdaptiveStep, LandsExactlyOnEndAndOutputTimes) {
  System sys = smoothSystem();
  ImplicitStaggered integ(testImplicitParams());
  // Output times that are not multiples of any step size.
  for (const double t : {0.0012345, 0.0173, 0.0173001, 0.05}) {
    double sum = sys.time();
    const double start = sys.time();
    std::vector<StepRecord> recs;
    advanceTo(sys, integ, t, [&](const System&, const StepRecord& r) {
      recs.push_back(r);
      sum += r.dt;
    });
    // §12.10: the last step is shortened to land exactly (bitwise) on the target.
    EXPECT_EQ(sys.time(), t);
    ASSERT_FALSE(recs.empty());
    EXPECT_EQ(recs.back().t, t);
    // The step sizes add up to the interval (to the rounding of the running sums).
    EXPECT_NEAR(sum, t, 1e-15 * recs.size());
    EXPECT_GE(recs.back().dt, 0.0);
    EXPECT_LE(recs.back().dt, t - start + 1e-18);
  }
  // A step shortened to land on an output time does not shrink the next proposal: dt stays at
  // dt_max on this smooth problem.
  EXPECT_EQ(integ.currentDt(), testImplicitParams().control.dtMax);
}

TEST(AdaptiveStep, StiffImpactForcesRestartsWithSmallerStep) {
  System sys = impactSystem();
  const ImplicitParams ip = testImplicitParams();
  ImplicitStaggered integ(ip);
  double proposal = ip.control.dtInitial; // what the next step tries first
  int restarted = 0, restartsTotal = 0;
  double dtAtImpact = 0.0;
  std::vector<StepRecord> recs;
  advanceTo(sys, integ, 0.1, [&](const System& s, const StepRecord& r) {
    recs.push_back(r);
    if (r.restarts > 0) {
      ++restarted;
      restartsTotal += r.restarts;
      // Each restart multiplies dt by Lambda_{K_d} < 1 (or the fallback): the accepted step is
      // smaller than the one first tried (it may also be shortened to land, still smaller).
      EXPECT_LT(r.dt, proposal) << "restarted step at t = " << r.t;
      if (dtAtImpact == 0.0) dtAtImpact = proposal;
    }
    EXPECT_TRUE(isFinite(s.particles().position(0)));
    proposal = r.nextDt;
  });
  expectAllAcceptedWithinTolerance(recs, ip.control.tol);
  std::printf("impact: %zu steps, %d restarted steps, %d restarts; dt before impact %.3g\n",
              recs.size(), restarted, restartsTotal, dtAtImpact);
  EXPECT_GT(restarted, 0);
  // The approach was smooth: dt had reached dt_max before the first restart.
  EXPECT_EQ(dtAtImpact, ip.control.dtMax);
  // The particle bounced off the wall (it was heading into it at 5 m/s).
  EXPECT_GT(sys.particles().velocity(0).x, 0.0);
  EXPECT_GT(sys.particles().position(0).x, 0.05);
  // Smallest accepted step well below dt_max (the impact needed it).
  double dtMinSeen = ip.control.dtMax;
  for (const auto& r : recs)
    if (r.t < 0.1) dtMinSeen = std::min(dtMinSeen, r.dt);
  EXPECT_LT(dtMinSeen, 0.1 * ip.control.dtMax);
}

class AdaptiveStepFloor : public ::testing::TestWithParam<double> {
protected:
  static constexpr double kProbeEnd = 2.5e-4; ///< 100 dt_0: where a failure must show
  /// The first step's attempt at dt_0 with a floor just under dt_0.
  static ImplicitParams flooredParams() {
    ImplicitParams ip = testImplicitParams();
    ip.control.dtMin = 0.99 * ip.control.dtInitial;
    return ip;
  }
  /// The smallest K_p0 = GetParam() * 10^k (k = 0 ... 6) whose first step this solver cannot
  /// take at dt_0: from 1e13 the paper's plain sweeps stall above TOL, Anderson-accelerated
  /// ones still converge up to about 1e15, and from 1e16 every solver diverges to
  /// overflow. Fails the test when none is found.
  static double unsolvableStiffness(double from) {
    for (double k = from; k <= from * 1.5e6; k *= 10.0) {
      System sys = squeezedSystem(k);
      ImplicitStaggered integ(flooredParams());
      try {
        advanceTo(sys, integ, kProbeEnd);
      } catch (const SolverError&) {
        return k;
      }
    }
    ADD_FAILURE() << "no stiffness from " << from << " up makes the first step fail";
    return from;
  }
};

TEST_P(AdaptiveStepFloor, StopsWithClearMessage) {
  // Enormous stiffness (1e13 and more, 1e6 times the paper's): the sweeps at dt_0 do not
  // converge (they stall above TOL or diverge to overflow), and the first restart would take
  // dt below a floor set just under dt_0.
  const double kp0 = unsolvableStiffness(GetParam());
  System sys = squeezedSystem(kp0);
  // The last accepted state (an accelerated solver may take some steps before it fails).
  double t0 = 0.0;
  Vec3 r0 = sys.particles().position(0), v0 = sys.particles().velocity(0);
  ImplicitStaggered integ(flooredParams());
  try {
    advanceTo(sys, integ, kProbeEnd, [&](const System& s, const StepRecord&) {
      t0 = s.time();
      r0 = s.particles().position(0);
      v0 = s.particles().velocity(0);
    });
    FAIL() << "expected SolverError below the dt floor";
  } catch (const SolverError& e) {
    const std::string msg = e.what();
    std::printf("K_p0 = %g: %s\n", kp0, msg.c_str());
    EXPECT_NE(msg.find("dt_min"), std::string::npos) << msg;
    EXPECT_NE(msg.find("floor"), std::string::npos) << msg;
    EXPECT_NE(msg.find("at t = "), std::string::npos) << msg; // names when it happened
  }
  // The failed attempt was rolled back: the state is the start of the step, time unchanged.
  EXPECT_EQ(sys.time(), t0);
  EXPECT_EQ(sys.particles().position(0), r0);
  EXPECT_EQ(sys.particles().velocity(0), v0);
}

TEST_P(AdaptiveStepFloor, SameProblemIsSolvedByRestartsWithoutTheFloor) {
  // Control for the test above: with the default floor (1e-14) the same problem is solved by
  // restarts with smaller steps, so the error above really came from the floor, and a sweep
  // that diverges (even to overflow) is a failed attempt, not the end of the run.
  System sys = squeezedSystem(unsolvableStiffness(GetParam()));
  const ImplicitParams ip = testImplicitParams();
  ImplicitStaggered integ(ip);
  int restarts = 0;
  // 100 dt_0: past the step at which the floor stopped the run above (an accelerated solver
  // can take steps before the one it cannot), and the first step is not shortened to land.
  const double tEnd = kProbeEnd;
  double dtMinSeen = ip.control.dtInitial;
  const auto n = advanceTo(sys, integ, tEnd, [&](const System& s, const StepRecord& r) {
    restarts += r.restarts;
    if (r.t < tEnd) dtMinSeen = std::min(dtMinSeen, r.dt);
    EXPECT_LE(r.error / ip.control.tol, 1.0);
    EXPECT_TRUE(isFinite(s.particles().position(0)));
    // Never thrown out through a wall: the centre stays between them.
    EXPECT_GT(s.particles().position(0).x, 0.0);
    EXPECT_LT(s.particles().position(0).x, 0.09);
  });
  EXPECT_GT(n, 0u);
  EXPECT_GT(restarts, 0);
  EXPECT_LT(dtMinSeen, ip.control.dtInitial);
  EXPECT_EQ(sys.time(), tEnd);
}

// What Anderson acceleration buys on the stiffest problems: the squeeze at
// K_p0 = 1e13 on which the paper's plain sweeps stall above TOL at dt_0 is solved at dt_0 with
// the same K_d when the sweeps are mixed.
TEST(AdaptiveStepAnderson, SolvesAtDt0ASqueezeThePlainSweepsCannot) {
  ImplicitParams plain;
  plain.acceleration = Acceleration::None;
  plain.predictor = Predictor::None;
  plain.control.dtMin = 0.99 * plain.control.dtInitial;
  ImplicitParams mixed = plain;
  mixed.acceleration = Acceleration::Anderson;
  {
    System sys = squeezedSystem(1e13);
    ImplicitStaggered integ(plain);
    EXPECT_THROW(advanceTo(sys, integ, 2e-5), SolverError);
  }
  System sys = squeezedSystem(1e13);
  ImplicitStaggered integ(mixed);
  int restarts = 0;
  advanceTo(sys, integ, 2e-5, [&](const System&, const StepRecord& r) {
    restarts += r.restarts;
    EXPECT_LE(r.error / mixed.control.tol, 1.0);
  });
  EXPECT_EQ(restarts, 0);
  EXPECT_EQ(sys.time(), 2e-5);
}

INSTANTIATE_TEST_SUITE_P(Stiffness, AdaptiveStepFloor, ::testing::Values(1e13, 1e16));
