// The step-size rule (C.5) of docs/model.md §9 in isolation: Lambda_K, the decision after a sweep,
// growth and shrinkage with their guards and options.
#include "electrodem/core/error.hpp"
#include "electrodem/integrate/step_controller.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <tuple>

using namespace electrodem;

namespace {
StepControlParams paper() {
  return StepControlParams{};
} // TOL 1e-5, K_d 10, p 2
} // namespace

TEST(StepController, LambdaMatchesC5) {
  const StepController c(paper());
  // (C.5) with w_0 = w_1 = 1 (§12.2): Lambda_K = TOL^(1/(p K_d)) / w_K^(1/(p K)).
  for (int k : {2, 5, 10}) {
    const double wk = 3e-4;
    const double expected = std::pow(1e-5, 1.0 / 20.0) / std::pow(wk, 1.0 / (2.0 * k));
    // A handful of pow/div operations: a few ulps.
    EXPECT_NEAR(c.lambda(1.0, wk, k), expected, 1e-14 * expected);
  }
  // General w_0: (TOL/w_0)^(1/(p K_d)) / (w_K/w_0)^(1/(p K)).
  const double expected = std::pow(1e-5 / 0.5, 1.0 / 20.0) / std::pow(1e-3 / 0.5, 1.0 / 6.0);
  EXPECT_NEAR(c.lambda(0.5, 1e-3, 3), expected, 1e-14 * expected);
  // Exactly TOL reached in exactly K_d sweeps: Lambda = 1 (the step size is "right").
  EXPECT_NEAR(c.lambda(1.0, 1e-5, 10), 1.0, 1e-14);
  // Nothing left to converge: unbounded growth, capped later by dt_max.
  EXPECT_TRUE(std::isinf(c.lambda(1.0, 0.0, 2)));
}

// The error estimate e of which (C.5) is the integral controller Lambda = e^(-1/(p K_d)), and
// the PI rule on it.
TEST(StepController, PaperRuleIsAnIntegralControllerOnTheErrorEstimate) {
  const StepController c(paper());
  for (auto [w0, wk, k] : {std::tuple{1.0, 3e-4, 4}, {0.2, 1e-6, 2}, {1e-3, 5e-6, 7}}) {
    const double e = c.errorEstimate(w0, wk, k);
    EXPECT_NEAR(e, std::pow(wk / w0, 10.0 / k) * w0 / 1e-5, 1e-13 * e);
    const double lambda = c.lambda(w0, wk, k);
    EXPECT_NEAR(std::pow(e, -1.0 / 20.0), lambda, 1e-13 * lambda);
    EXPECT_EQ(c.acceptFactor(w0, wk, k, 0.7), lambda); // the paper's rule has no memory
  }
}

TEST(StepController, PIRuleUsesThePreviousError) {
  StepControlParams p = paper();
  p.rule = StepRule::PI;
  const StepController c(p);
  const double w0 = 1.0, wk = 3e-4;
  const int k = 4;
  const double e = c.errorEstimate(w0, wk, k);
  // No previous error (first step, after a restart): (C.5).
  EXPECT_EQ(c.acceptFactor(w0, wk, k, 0.0), c.lambda(w0, wk, k));
  // Unchanged error: the integral part alone, e^(-k_I/(p K_d)).
  EXPECT_NEAR(c.acceptFactor(w0, wk, k, e), std::pow(e, -0.3 / 20.0), 1e-14);
  // A growing error brakes more than the integral part, a falling one less.
  EXPECT_LT(c.acceptFactor(w0, wk, k, 0.5 * e), c.acceptFactor(w0, wk, k, e));
  EXPECT_GT(c.acceptFactor(w0, wk, k, 2.0 * e), c.acceptFactor(w0, wk, k, e));
  // k_I = 1, k_P = 0 is (C.5) again.
  p.piIntegral = 1.0;
  p.piProportional = 0.0;
  const StepController i(p);
  EXPECT_NEAR(i.acceptFactor(w0, wk, k, 0.3), c.lambda(w0, wk, k), 1e-14);
}

TEST(StepController, DecisionFollowsZk) {
  const StepController c(paper());
  EXPECT_EQ(c.decide(1e-5, 3), SweepDecision::Accept); // Z_K = 1 is accepted
  EXPECT_EQ(c.decide(2e-5, 3), SweepDecision::Continue);
  EXPECT_EQ(c.decide(2e-5, 10), SweepDecision::Restart);
  EXPECT_EQ(c.decide(1e-6, 10), SweepDecision::Accept);
  EXPECT_EQ(c.decide(1.0, 1), SweepDecision::Continue); // w_1 = 1 always needs a second sweep
}

TEST(StepController, GrowIsCappedByDtMaxAndOptionalCap) {
  StepControlParams p = paper();
  const StepController c(p);
  EXPECT_DOUBLE_EQ(c.grow(1e-5, 3.0), 3e-5);
  EXPECT_DOUBLE_EQ(c.grow(1e-4, 100.0), p.dtMax);
  EXPECT_DOUBLE_EQ(c.grow(1e-5, std::numeric_limits<double>::infinity()), p.dtMax);
  p.growthCap = 2.0;
  const StepController capped(p);
  EXPECT_DOUBLE_EQ(capped.grow(1e-5, 100.0), 2e-5);
}

TEST(StepController, ShrinkUsesC5FallbackAndOptionalFactor) {
  StepControlParams p = paper();
  const StepController c(p);
  EXPECT_DOUBLE_EQ(c.shrink(1e-4, 0.97, 2e-5, 0.0), 0.97e-4);
  // (C.5) gives no reduction (non-finite, >= 1): the fallback halves.
  EXPECT_DOUBLE_EQ(c.shrink(1e-4, std::numeric_limits<double>::infinity(), 1e300, 0.0), 0.5e-4);
  EXPECT_DOUBLE_EQ(c.shrink(1e-4, 1.2, 2e-5, 0.0), 0.5e-4);
  p.maxRestartFactor = 0.5;
  const StepController forced(p);
  EXPECT_DOUBLE_EQ(forced.shrink(1e-4, 0.97, 2e-5, 0.0), 0.5e-4);
  EXPECT_DOUBLE_EQ(forced.shrink(1e-4, 0.1, 2e-5, 0.0), 0.1e-4); // a stronger (C.5) cut wins
}

TEST(StepController, ShrinkBelowFloorNamesTheNumbers) {
  StepControlParams p = paper();
  p.dtMin = 1e-6;
  const StepController c(p);
  try {
    c.shrink(1.5e-6, 0.5, 3e-4, 0.25);
    FAIL() << "expected SolverError";
  } catch (const SolverError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("t = 0.25"), std::string::npos) << m;
    EXPECT_NE(m.find("dt_min = 1e-06"), std::string::npos) << m;
    EXPECT_NE(m.find("3e-04"), std::string::npos) << m;
  }
}

TEST(StepController, RejectsBadParameters) {
  StepControlParams p = paper();
  p.maxRestartFactor = 1.5;
  EXPECT_THROW(StepController{p}, InvalidArgument);
  p = paper();
  p.maxSweeps = 0;
  EXPECT_THROW(StepController{p}, InvalidArgument);
  p = paper();
  p.growthCap = 1.0;
  EXPECT_THROW(StepController{p}, InvalidArgument);
}
