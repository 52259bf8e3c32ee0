// Threads must not change results: force evaluation, list builds, Jacobi and
// coloured sweeps give bitwise the same state for 1 and 2 threads, and the Jacobi and coloured
// orderings reach the Gauss-Seidel fixed point within the solver tolerance.
#include "electrodem/core/parallel.hpp"
#include "electrodem/integrate/implicit_staggered.hpp"
#include "electrodem/packing/rsa_packing.hpp"
#include "electrodem/sim/run.hpp"
#include "electrodem/system/system.hpp"

#include <gtest/gtest.h>

#include <omp.h>

#include <limits>
#include <utility>
#include <vector>

using namespace electrodem;

namespace {

/// 400 particles packed by RSA, then squeezed by 10% so that many contacts exist, with the
/// near field (cut-off 0.3 m), the field and gravity on: every force law path runs.
System makeSystem(bool moving = true, double nearFieldCutoff = 0.3,
                  NearFieldSum sum = NearFieldSum::Direct) {
  SpeciesTable sp;
  Species binder;
  binder.name = "binder";
  Species large;
  large.name = "large";
  large.density = 5000.0;
  sp.add(binder);
  sp.add(large);
  std::vector<double> radii(380, 0.05);
  radii.insert(radii.end(), 20, 0.1);
  const RsaResult pack =
      rsaPack(radii, PackingRegion::box({0, 0, 0}, {1.0, 1.0, 1.0}), {7, 100000});
  ParticleStore ps;
  for (std::size_t i = 0; i < radii.size(); ++i) {
    ParticleSpec p;
    p.position = 0.9 * pack.centres[i];
    if (moving) p.velocity = {-1.0, 0.1 * static_cast<double>(i % 3), 0.0};
    p.radius = radii[i];
    p.species = radii[i] > 0.06 ? 1 : 0;
    ps.add(p, sp);
  }
  assignCharges(ps, ChargeRule::PerUnitArea, 100.0);
  ForceModel m;
  m.gravity.g = {-9.81, 0, 0};
  m.lorentz.electric = {-100, 0, 0};
  m.nearField.enabled = true;
  m.nearField.cutoff = nearFieldCutoff; // infinity: all pairs
  m.nearField.taper = 0.1;
  m.nearField.sum = sum;
  return System(std::move(ps), sp, m);
}

struct ThreadCount {
  explicit ThreadCount(int n) : saved(omp_get_max_threads()) { omp_set_num_threads(n); }
  ~ThreadCount() { omp_set_num_threads(saved); }
  int saved;
};

/// The paper's plain sweeps (no mixing, no predictor) in the given ordering.
ImplicitParams plainParams(SweepOrdering ordering) {
  ImplicitParams p;
  p.ordering = ordering;
  p.acceleration = Acceleration::None;
  p.predictor = Predictor::None;
  return p;
}

/// With the library's defaults (Anderson mixing, extrapolated predictor) in the ordering.
std::vector<Vec3> positionsAfterSteps(SweepOrdering ordering, int threads, int steps) {
  ThreadCount tc(threads);
  System sys = makeSystem();
  ImplicitParams p;
  p.ordering = ordering;
  ImplicitStaggered integ(p);
  for (int k = 0; k < steps; ++k) integ.step(sys, 1.0);
  const auto pos = sys.particles().positions();
  return {pos.begin(), pos.end()};
}

/// Positions, velocities and spins after the steps, and the steps' records.
struct RunState {
  std::vector<Vec3> r, v, w;
  std::vector<StepRecord> records;
  std::size_t colourings = 0, rebuildsWithinSweeps = 0;
};

RunState stateAfterSteps(SweepOrdering ordering, int threads, int steps, double nearFieldCutoff,
                         NearFieldSum sum = NearFieldSum::Direct) {
  ThreadCount tc(threads);
  System sys = makeSystem(true, nearFieldCutoff, sum);
  // Plain sweeps: the iterates move far enough within a step to rebuild lists mid-sweep (a
  // predictor starts them so close to the solution that they seldom do).
  ImplicitStaggered integ(plainParams(ordering));
  RunState out;
  for (int k = 0; k < steps; ++k) out.records.push_back(integ.step(sys, 1.0));
  const auto& s = sys.particles();
  out.r.assign(s.positions().begin(), s.positions().end());
  out.v.assign(s.velocities().begin(), s.velocities().end());
  out.w.assign(s.angularVelocities().begin(), s.angularVelocities().end());
  out.colourings = integ.colouring().builds();
  out.rebuildsWithinSweeps = integ.colouredRebuilds();
  return out;
}

void expectBitwiseEqual(const RunState& a, const RunState& b) {
  ASSERT_EQ(a.records.size(), b.records.size());
  for (std::size_t k = 0; k < a.records.size(); ++k) {
    ASSERT_EQ(a.records[k].dt, b.records[k].dt) << "step " << k;
    ASSERT_EQ(a.records[k].sweeps, b.records[k].sweeps) << "step " << k;
    ASSERT_EQ(a.records[k].error, b.records[k].error) << "step " << k;
  }
  for (std::size_t i = 0; i < a.r.size(); ++i) {
    ASSERT_EQ(a.r[i], b.r[i]) << "particle " << i;
    ASSERT_EQ(a.v[i], b.v[i]) << "particle " << i;
    ASSERT_EQ(a.w[i], b.w[i]) << "particle " << i;
  }
}

/// One step from rest with dt = dt_max of the paper's plain Gauss-Seidel and of `other` on
/// the same system; the positions' difference summed over the particles, and the displacement.
std::pair<double, double> fixedPointDifference(ImplicitParams other, double nearFieldCutoff,
                                               double& tol) {
  ThreadCount tc(2);
  System gs = makeSystem(false, nearFieldCutoff), alt = makeSystem(false, nearFieldCutoff);
  const auto start = gs.particles().positions();
  const std::vector<Vec3> r0(start.begin(), start.end());
  ImplicitParams p = plainParams(SweepOrdering::GaussSeidel);
  p.control.dtInitial = p.control.dtMax;
  tol = p.control.tol;
  ImplicitStaggered a(p);
  other.control = p.control;
  ImplicitStaggered b(other);
  const StepRecord ra = a.step(gs, 1.0), rb = b.step(alt, 1.0);
  EXPECT_EQ(ra.dt, rb.dt);
  EXPECT_EQ(rb.restarts, 0);
  double diff = 0.0, moved = 0.0;
  for (std::size_t i = 0; i < r0.size(); ++i) {
    diff += norm(gs.particles().position(i) - alt.particles().position(i));
    moved += norm(gs.particles().position(i) - r0[i]);
  }
  return {diff, moved};
}

} // namespace

TEST(Threading, ForcesAndListsDoNotDependOnThreadCount) {
  std::vector<Vec3> f1, m1, f2, m2;
  std::size_t pairs1 = 0, pairs2 = 0;
  {
    ThreadCount tc(1);
    System sys = makeSystem();
    sys.computeForces(1e-4, EvalPoint::Trial, f1, m1);
    pairs1 = sys.interactions().contacts().stats().pairs;
  }
  {
    ThreadCount tc(2);
    System sys = makeSystem();
    sys.computeForces(1e-4, EvalPoint::Trial, f2, m2);
    pairs2 = sys.interactions().contacts().stats().pairs;
    // The list itself: same neighbours in the same order for every particle.
    ThreadCount one(1);
    NeighborList serial(CutoffRule{.radiusFactor = 1.0, .fixed = 0.0}, NeighborSettings{});
    serial.build(sys.particles());
    for (std::size_t i = 0; i < sys.particles().size(); ++i) {
      const auto a = serial.neighbors(i), b = sys.interactions().contacts().neighbors(i);
      ASSERT_TRUE(std::equal(a.begin(), a.end(), b.begin(), b.end())) << "particle " << i;
    }
  }
  EXPECT_GT(pairs1, 400u); // the squeeze made contacts: the test exercises the contact path
  EXPECT_EQ(pairs1, pairs2);
  for (std::size_t i = 0; i < f1.size(); ++i) {
    ASSERT_EQ(f1[i], f2[i]) << "particle " << i; // bitwise: each sum runs in a fixed order
    ASSERT_EQ(m1[i], m2[i]) << "particle " << i;
  }
}

TEST(Threading, JacobiSweepsDoNotDependOnThreadCount) {
  const auto a = positionsAfterSteps(SweepOrdering::Jacobi, 1, 20);
  const auto b = positionsAfterSteps(SweepOrdering::Jacobi, 2, 20);
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << "particle " << i;
}

TEST(Threading, JacobiReachesTheGaussSeidelFixedPoint) {
  // Both orderings stop when the last sweep changed the positions by at most TOL (1e-5) of the
  // step's displacement (3.5). For a contraction with factor q <= 1/2 the remaining error is at
  // most q/(1-q) <= 1 times the last change, so each solution lies within TOL of the exact
  // fixed point and the two within 2 TOL (relative to the displacement), per step. One step
  // from rest (so that the displacement is the forces' doing, not free flight's) with the
  // same dt = 2.5e-4 s in both.
  ThreadCount tc(2);
  System gs = makeSystem(false), jac = makeSystem(false);
  const auto start = gs.particles().positions();
  const std::vector<Vec3> r0(start.begin(), start.end());
  ImplicitParams p = plainParams(SweepOrdering::GaussSeidel);
  p.control.dtInitial = p.control.dtMax;
  ImplicitStaggered a(p);
  p.ordering = SweepOrdering::Jacobi;
  ImplicitStaggered b(p);
  const StepRecord ra = a.step(gs, 1.0), rb = b.step(jac, 1.0);
  ASSERT_EQ(ra.dt, rb.dt);
  double diff = 0.0, moved = 0.0;
  for (std::size_t i = 0; i < r0.size(); ++i) {
    diff += norm(gs.particles().position(i) - jac.particles().position(i));
    moved += norm(gs.particles().position(i) - r0[i]);
  }
  EXPECT_GT(moved, 0.0);
  EXPECT_LE(diff, 2.0 * p.control.tol * moved) << "diff " << diff << " moved " << moved;
}

TEST(Threading, ColouredSweepsDoNotDependOnThreadCount) {
  // Near-field cut-off list: colours over the union of both lists. Enough steps for the
  // particles (1 m/s) to cross the skin, so lists are rebuilt and recoloured within sweeps.
  const RunState a = stateAfterSteps(SweepOrdering::Coloured, 1, 60, 0.3);
  const RunState b = stateAfterSteps(SweepOrdering::Coloured, 2, 60, 0.3);
  EXPECT_GT(a.rebuildsWithinSweeps, 0u) << "no list rebuild within a sweep: run longer";
  EXPECT_GT(a.colourings, a.rebuildsWithinSweeps);
  expectBitwiseEqual(a, b);
}

TEST(Threading, ColouredAllPairsNearFieldDoesNotDependOnThreadCount) {
  // All-pairs near field (direct and tree): colours over the contacts, near field from the
  // positions copied at the sweep's start.
  const double all = std::numeric_limits<double>::infinity();
  expectBitwiseEqual(stateAfterSteps(SweepOrdering::Coloured, 1, 5, all),
                     stateAfterSteps(SweepOrdering::Coloured, 2, 5, all));
  expectBitwiseEqual(stateAfterSteps(SweepOrdering::Coloured, 1, 5, all, NearFieldSum::Tree),
                     stateAfterSteps(SweepOrdering::Coloured, 2, 5, all, NearFieldSum::Tree));
}

TEST(Threading, ColouredReachesTheGaussSeidelFixedPoint) {
  // As for Jacobi above: each ordering stops once its last sweep changed the positions by at
  // most TOL of the step's displacement (3.5); for a contraction with factor q <= 1/2 the
  // remaining error is at most q/(1-q) <= 1 times that change, so each solution lies within
  // TOL of the exact fixed point and the two within 2 TOL of the displacement. Both the cut-off
  // list (union colouring) and the all-pairs near field (contact colouring) are checked.
  for (const double cutoff : {0.3, std::numeric_limits<double>::infinity()}) {
    double tol = 0.0;
    const auto [diff, moved] =
        fixedPointDifference(plainParams(SweepOrdering::Coloured), cutoff, tol);
    EXPECT_GT(moved, 0.0);
    EXPECT_LE(diff, 2.0 * tol * moved)
        << "cut-off " << cutoff << ": diff " << diff << " moved " << moved;
  }
}

// The accelerated solves (Anderson mixing, extrapolated predictor; the library's
// defaults) reach the plain Gauss-Seidel fixed point in every ordering. The bound is the one
// above: the accepted state is a plain sweep's output whose change was at most TOL of the
// displacement, so it lies within TOL of the exact fixed point (contraction q <= 1/2), and the
// two solutions within 2 TOL.
TEST(Threading, AcceleratedSolvesReachThePlainGaussSeidelFixedPoint) {
  for (const SweepOrdering o :
       {SweepOrdering::GaussSeidel, SweepOrdering::Jacobi, SweepOrdering::Coloured})
    for (const double cutoff : {0.3, std::numeric_limits<double>::infinity()}) {
      ImplicitParams p;
      p.ordering = o;
      ASSERT_EQ(p.acceleration, Acceleration::Anderson);
      ASSERT_EQ(p.predictor, Predictor::Extrapolated);
      double tol = 0.0;
      const auto [diff, moved] = fixedPointDifference(p, cutoff, tol);
      EXPECT_GT(moved, 0.0);
      EXPECT_LE(diff, 2.0 * tol * moved) << "ordering " << static_cast<int>(o) << ", cut-off "
                                         << cutoff << ": diff " << diff << " moved " << moved;
    }
}

TEST(Threading, AcceleratedColouredSweepsDoNotDependOnThreadCount) {
  const auto a = positionsAfterSteps(SweepOrdering::Coloured, 1, 20);
  const auto b = positionsAfterSteps(SweepOrdering::Coloured, 2, 20);
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << "particle " << i;
}

// blockStart: contiguous blocks that cover every item once and split the work evenly, the
// heavy items (a deposit's many entries) in fewer hands.
TEST(Threading, BlocksCoverEveryItemAndShareTheWork) {
  std::vector<std::size_t> before{0}; // work before item i: item i costs 1, or 50 from 600 on
  for (std::size_t i = 0; i < 1000; ++i) before.push_back(before.back() + (i >= 600 ? 50 : 1));
  auto work = [&](std::size_t i) { return before[i]; };
  for (const int blocks : {1, 2, 3, 7}) {
    EXPECT_EQ(blockStart(1000, 0, blocks, work), 0u);
    EXPECT_EQ(blockStart(1000, blocks, blocks, work), 1000u);
    for (int t = 0; t < blocks; ++t) {
      const std::size_t a = blockStart(1000, t, blocks, work),
                        b = blockStart(1000, t + 1, blocks, work);
      ASSERT_LE(a, b);
      // Each block's work is its share within one item's work (50).
      const double share = static_cast<double>(before[1000]) / blocks;
      EXPECT_NEAR(static_cast<double>(before[b] - before[a]), share, 50.0) << t << "/" << blocks;
    }
  }
  EXPECT_EQ(blockStart(0, 1, 2, work), 0u); // no items: empty blocks
}
