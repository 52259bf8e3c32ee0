// The run loop (electrodem::RunLoop of sim/run.hpp): frames on the schedule's times,
// series rows every N steps, checkpoints due by simulated time, stop requests, the last good
// state restored on a numerical failure, removal at the domain's edge.
#include "electrodem/core/error.hpp"
#include "electrodem/integrate/velocity_verlet.hpp"
#include "electrodem/sim/run.hpp"
#include "electrodem/system/system.hpp"

#include <gtest/gtest.h>

#include <vector>

using namespace electrodem;

namespace {

/// Particle 0 at rest at the origin; particle 1 at z = 0.55 moving at +10 m/s (it passes
/// z = 1 at t = 0.045 s). No gravity, no contacts between them.
System makeSystem() {
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore ps;
  ps.add({{0.0, 0.0, 0.0}, {}, {}, 0.05, 0}, sp);
  ps.add({{0.0, 0.0, 0.55}, {0.0, 0.0, 10.0}, {}, 0.05, 0}, sp);
  return System(std::move(ps), sp, ForceModel{});
}

DomainBox box(OnExit onExit) {
  DomainBox b;
  b.lo = {-1.0, -1.0, -1.0};
  b.hi = {1.0, 1.0, 1.0};
  b.onExit = onExit;
  return b;
}

RunSchedule schedule(double duration, double outputInterval, const DomainBox* domain = nullptr) {
  RunSchedule s;
  s.duration = duration;
  s.outputInterval = outputInterval;
  s.domain = domain;
  return s;
}

} // namespace

TEST(RunLoop, FramesLandOnTheScheduleAndRowsComeEveryNthStep) {
  System sys = makeSystem();
  VelocityVerlet integ(0.004);
  RunSchedule s = schedule(0.1, 0.03);
  s.seriesEvery = 3;
  std::vector<double> frameTimes;
  std::vector<std::size_t> rowSteps, frameIndices;
  RunObservers obs;
  obs.frame = [&](const System& x, std::size_t k) {
    frameTimes.push_back(x.time());
    frameIndices.push_back(k);
  };
  obs.seriesRow = [&](std::size_t step, const StepRecord&, const Observables&, std::uint64_t) {
    rowSteps.push_back(step);
  };
  RunLoop run(sys, integ, s, obs);
  ASSERT_EQ(run.advance(), RunLoop::Outcome::Finished);
  EXPECT_EQ(frameTimes, (std::vector<double>{0.0, 0.03, 2 * 0.03, 3 * 0.03, 0.1}));
  EXPECT_EQ(frameIndices, (std::vector<std::size_t>{0, 1, 2, 3, 4}));
  EXPECT_EQ(sys.time(), 0.1);
  const std::size_t steps = run.counters().steps;
  EXPECT_GE(steps, 25u); // 0.1 s in steps of at most 0.004 s
  ASSERT_EQ(rowSteps.size(), steps / 3);
  for (std::size_t k = 0; k < rowSteps.size(); ++k) EXPECT_EQ(rowSteps[k], 3 * (k + 1));
  EXPECT_EQ(run.counters().seriesRows, rowSteps.size());
  EXPECT_EQ(run.frames(), 5u);
  // A run resumed at its end writes nothing more.
  RunLoop again(sys, integ, s, obs, run.counters(), run.frames(), sys.time());
  EXPECT_EQ(again.advance(), RunLoop::Outcome::Finished);
  EXPECT_EQ(frameTimes.size(), 5u);
}

TEST(RunLoop, CheckpointsAreDueAtMultiplesOfTheInterval) {
  System sys = makeSystem();
  VelocityVerlet integ(0.004);
  RunSchedule s = schedule(0.1, 0.1);
  s.checkpointSimSeconds = 0.025;
  std::vector<double> at;
  RunObservers obs;
  obs.checkpoint = [&](const System& x) { at.push_back(x.time()); };
  RunLoop run(sys, integ, s, obs);
  ASSERT_EQ(run.advance(), RunLoop::Outcome::Finished);
  // The first step at or past each multiple of 0.025 s (the end time is one of them).
  ASSERT_EQ(at.size(), 4u);
  for (std::size_t k = 0; k < at.size(); ++k) {
    EXPECT_GE(at[k], 0.025 * static_cast<double>(k + 1) - 1e-12) << k;
    EXPECT_LT(at[k], 0.025 * static_cast<double>(k + 1) + 0.004) << k;
  }
}

TEST(RunLoop, WallClockCheckpointsComeAfterTheirInterval) {
  System sys = makeSystem();
  VelocityVerlet integ(0.004);
  RunSchedule s = schedule(0.1, 0.05);
  s.checkpointWallSeconds = 3.0;
  double clock = 0.0; // one "second" per step
  std::vector<std::size_t> at;
  RunObservers obs;
  obs.wall = [&] { return clock; };
  obs.step = [&](const System&, const StepRecord&) { clock += 1.0; };
  RunLoop* loop = nullptr;
  obs.checkpoint = [&](const System&) { at.push_back(loop->counters().steps); };
  RunLoop run(sys, integ, s, obs);
  loop = &run;
  ASSERT_EQ(run.advance(), RunLoop::Outcome::Finished);
  ASSERT_EQ(at.size(), run.counters().steps / 3);
  for (std::size_t k = 0; k < at.size(); ++k) EXPECT_EQ(at[k], 3 * (k + 1));
}

TEST(RunLoop, AStopRequestEndsTheRunAfterTheStepsRow) {
  System sys = makeSystem();
  VelocityVerlet integ(0.004);
  RunSchedule s = schedule(0.1, 0.05);
  s.checkpointSimSeconds = 0.002; // due at every step: the stop comes first
  std::size_t rows = 0, checkpoints = 0;
  RunObservers obs;
  obs.seriesRow = [&](std::size_t, const StepRecord&, const Observables&, std::uint64_t) {
    ++rows;
  };
  obs.checkpoint = [&](const System&) { ++checkpoints; };
  obs.stopRequested = [&] { return rows == 5; };
  RunLoop run(sys, integ, s, obs);
  EXPECT_EQ(run.advance(), RunLoop::Outcome::Stopped);
  EXPECT_EQ(run.counters().steps, 5u);
  EXPECT_EQ(rows, 5u);
  EXPECT_EQ(checkpoints, 4u);
  EXPECT_EQ(run.frames(), 1u);
}

TEST(RunLoop, ANumericalFailureRestoresTheLastGoodState) {
  System sys = makeSystem();
  VelocityVerlet integ(0.001);
  const DomainBox b = box(OnExit::Error);
  RunSchedule s = schedule(0.2, 0.04, &b);
  std::size_t rows = 0, rewoundTo = 0;
  RunObservers obs;
  obs.seriesRow = [&](std::size_t, const StepRecord&, const Observables&, std::uint64_t) {
    ++rows;
  };
  obs.mark = [&] { return rows; };
  obs.rewound = [&](std::size_t mark, const RunCounters& n) {
    rewoundTo = mark;
    EXPECT_EQ(n.seriesRows, mark);
  };
  RunLoop run(sys, integ, s, obs);
  ASSERT_EQ(run.advance(), RunLoop::Outcome::Failed);
  ASSERT_TRUE(run.failure());
  EXPECT_EQ(run.failure()->diagnosis.kind, FailureKind::LeftDomain);
  EXPECT_NE(run.failure()->report.find("particle 1 left the domain"), std::string::npos)
      << run.failure()->report;
  EXPECT_TRUE(run.failure()->restoredKept);
  // The kept copy: the frame at t = 0.04 s (the particle leaves before the copy at step 50).
  EXPECT_EQ(sys.time(), 0.04);
  EXPECT_LE(sys.particles().position(1).z, 1.0);
  EXPECT_EQ(run.counters().steps, 40u);
  EXPECT_EQ(rewoundTo, 40u);
  EXPECT_EQ(run.counters().seriesRows, 40u);
}

TEST(RunLoop, ARemovingDomainCountsTheLostParticles) {
  System sys = makeSystem();
  VelocityVerlet integ(0.001);
  const DomainBox b = box(OnExit::Remove);
  RunSchedule s = schedule(0.1, 0.05, &b);
  std::vector<std::uint64_t> removedIds;
  std::uint64_t lostInLastRow = 0;
  RunObservers obs;
  obs.removed = [&](std::span<const std::uint64_t> ids, bool) {
    removedIds.assign(ids.begin(), ids.end());
  };
  obs.seriesRow = [&](std::size_t, const StepRecord&, const Observables&, std::uint64_t lost) {
    lostInLastRow = lost;
  };
  RunLoop run(sys, integ, s, obs);
  ASSERT_EQ(run.advance(), RunLoop::Outcome::Finished);
  EXPECT_EQ(removedIds, (std::vector<std::uint64_t>{1}));
  EXPECT_EQ(run.counters().lost, 1u);
  EXPECT_EQ(run.counters().lostIds, (std::vector<std::uint64_t>{1}));
  EXPECT_EQ(lostInLastRow, 1u);
  ASSERT_EQ(sys.particles().size(), 1u);
  EXPECT_EQ(sys.particles().id(0), 0u);
}

TEST(RunLoop, RefusesAnUnusableSchedule) {
  System sys = makeSystem();
  VelocityVerlet integ(0.001);
  RunSchedule s = schedule(0.1, 0.0);
  EXPECT_THROW(RunLoop(sys, integ, s, {}), InvalidArgument);
  s.outputInterval = 0.05;
  s.seriesEvery = 0;
  EXPECT_THROW(RunLoop(sys, integ, s, {}), InvalidArgument);
}
