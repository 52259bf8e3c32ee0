// Physics test: conservation of linear and angular momentum by the internal forces
// (docs/model.md §3: pair forces equal and opposite; §12.12: the staggered Gauss-Seidel solver
// conserves momentum only to its tolerance, explicit velocity Verlet to round-off).
//
// 200 polydisperse particles (R = 0.05 and 0.2, size ratio 4) in a box centred at the origin,
// random velocities and spins, every internal force on (contacts, contact-point dissipation,
// stick/slip friction, bonding, near field with a finite cut-off) and no external force
// (gravity 0, no field, no drag, no walls). The run is checked to contain collisions and bonds.
//
// THE SOLVER BOUND (implicit phi-scheme, Gauss-Seidel sweeps). Let S0 = (r0, v0, w0) be the
// state at the start of a step of size h, S1 = (r1, v1, w1) the accepted state, F0 = F(S0) and
// F1 = F(S1) the forces evaluated at those two consistent states (same history, same h). The
// exact discrete solution satisfies (3.1) with F1; one more Jacobi update from S1,
//     vJ = v0 + h/m (phi F1 + (1-phi) F0),   rJ = r0 + h (phi vJ + (1-phi) v0),
// measures how far S1 is from it. Because the internal forces sum to zero at any one state
// (Newton's third law; checked below to round-off), sum m vJ = sum m v0, hence exactly
//     P1 - P0 = sum m (v1 - v0) = - sum m_i (vJ_i - v1_i),  |P1 - P0| <= sum_i m_i |vJ_i - v1_i|.
// The solver makes this residual small: after sweep K the last increment is
// w_K sum|r1 - r0| <= TOL sum|r1 - r0|, and for a contracting iteration the next increment
// (which the Jacobi update approximates) is smaller still, so
//     sum_i |rJ_i - r1_i| = phi h sum_i |vJ_i - v1_i| <= TOL sum_i |r1_i - r0_i|          (R)
// and therefore the TOL-derived bound per step
//     |P1 - P0| <= m_max TOL sum_i |r1_i - r0_i| / (phi h).                              (P)
// Angular momentum (phi = 1/2): with torque balance at S0 and S1 (sum r x F + M = 0, contact
// moments (L_i n) x F_t and (L_j n) x F_t, §3), the scheme's update equations give exactly
//     L1 - L0 = (h^2/4) (G0 - G1) - sum_i [ l_i x m_i (vJ_i - v1_i) + I_i (wJ_i - w1_i) ]
// with l_i = r1_i - h v1_i / 2 and G = sum_i v_i x F_i: the exact trapezoidal scheme conserves
// L + (h^2/4) G, not L (its truncation term, O(h^3) per step, telescoping), and the solver adds
// the moment of the same residual. Round-off: a sum of n terms is exact to n eps sum|terms|;
// every bound adds (N + 8) eps sum|m v| (resp. sum |r x m v| + I |w|) for the sums and the
// updates of one step.
#include "electrodem/integrate/implicit_staggered.hpp"
#include "electrodem/integrate/velocity_verlet.hpp"
#include "electrodem/sim/run.hpp"
#include "support/random.hpp"
#include "support/solver_variant.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <vector>

using namespace electrodem;
using electrodem::test_support::testImplicitParams;

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

using electrodem::test_support::Rng;

struct Scene {
  SpeciesTable species;
  ParticleStore particles;
  ForceModel model;
  NeighborSettings neighbors;
};

Scene makeScene() {
  Scene s;
  Species binder, func;
  binder.name = "binder";
  binder.density = 2000.0;
  func.name = "functionalizing";
  func.density = 5000.0;
  s.species.add(binder);
  s.species.add(func);

  // Random sequential addition, large first, in the box [-h, h]^3, then random velocities
  // converging on the centre (so the particles meet) and random spins.
  const double h = 0.8;
  Rng rng{12345};
  std::vector<std::pair<Vec3, double>> placed;
  auto place = [&](double r, std::uint32_t sp, int count) {
    for (int k = 0; k < count;) {
      const Vec3 p = rng.inBox(h - r);
      bool free = true;
      for (const auto& [q, rq] : placed) free = free && norm(p - q) > r + rq;
      if (!free) continue;
      placed.push_back({p, r});
      ParticleSpec spec;
      spec.position = p;
      spec.velocity = -2.0 * p + rng.inBox(1.0);
      spec.angularVelocity = rng.inBox(20.0);
      spec.radius = r;
      spec.species = sp;
      spec.sign = rng.uniform() < 0.5 ? -1 : +1;
      s.particles.add(spec, s.species);
      ++k;
    }
  };
  place(0.2, 1, 20);
  place(0.05, 0, 180);

  ForceModel& m = s.model;
  m.gravity.g = {};
  m.drag.model = DragModel::None;
  m.lorentz = {};
  m.walls.clear();
  m.contacts = true;
  m.bond.enabled = true;
  m.bond.epsCrit = 0.1; // the default; bonds do form in this run (checked)
  m.nearField.enabled = true;
  m.nearField.basis = NearFieldBasis::Mass;
  // Mass-based with the paper's abar1 = 0.5 would dominate everything at these masses
  // (docs/model.md §5); a weaker coefficient keeps the near field a small, but non-zero,
  // internal force.
  m.nearField.abar1 = 1e-3;
  m.nearField.abar2 = 1e-5;
  m.nearField.cutoff = 0.6;
  return s;
}

double sumAbsMomentum(const ParticleStore& s) {
  double a = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) a += s.mass(i) * norm(s.velocity(i));
  return a;
}

double sumAbsAngular(const ParticleStore& s) {
  double a = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i)
    a += norm(cross(s.position(i), s.mass(i) * s.velocity(i))) +
         s.inertia(i) * norm(s.angularVelocity(i));
  return a;
}

std::size_t touchingPairs(const ParticleStore& s) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j)
      n += pairGeometry(s.position(i), s.radius(i), s.position(j), s.radius(j)).touching ? 1 : 0;
  return n;
}

struct ImplicitRun {
  std::size_t steps = 0, restarts = 0, maxTouching = 0, maxBonds = 0;
  double dP = 0, dL = 0;                  // |P(T) - P(0)|, |L(T) - L(0)|
  double sumBoundP = 0, sumBoundTolP = 0; // sums over steps of the residual and (P) bounds
  double sumBoundL = 0, sumTrunc = 0;     // of the angular residual bound and |(h^2/4)(G0-G1)|
  double impulse = 0;                     // sum over steps of h sum_i |F_i|
  double worstP = 0, worstTolP = 0, worstL = 0, worstResidual = 0, worstIdent = 0, maxN3 = 0;
};

ImplicitRun runImplicit(double tol, double tEnd,
                        SweepOrdering ordering = SweepOrdering::GaussSeidel) {
  Scene su = makeScene();
  ImplicitParams ip = testImplicitParams();
  ip.ordering = ordering;
  ip.phi = 0.5; // the identity for L above is written for phi = 1/2 (the paper's value)
  ip.control.tol = tol;
  const double phi = ip.phi;
  System sys(su.particles, su.species, su.model, su.neighbors);
  ImplicitStaggered integ(ip);

  // Independent evaluator of the forces at any state (same laws, its own lists).
  ForceField ff(su.model, su.species);
  ff.prepare(su.particles);
  Interactions evalLists(nearFieldRange(su.model), su.neighbors);

  ImplicitRun out;
  const std::size_t n = su.particles.size();
  const auto masses = su.particles.masses();
  const double mMax = *std::max_element(masses.begin(), masses.end());
  const Vec3 p0 = linearMomentum(sys.particles());
  const Vec3 l0 = angularMomentum(sys.particles());
  std::vector<Vec3> f0(n), m0(n), f1(n), m1(n);
  while (sys.time() < tEnd) {
    const ParticleStore before = sys.particles();
    const PairHistory h0 = sys.history(); // frozen during the step (§12.4)
    const StepRecord rec = integ.step(sys, tEnd);
    ++out.steps;
    out.restarts += static_cast<std::size_t>(rec.restarts);
    const ParticleStore& after = sys.particles();
    const double h = rec.dt;
    evalLists.update(before);
    for (std::size_t i = 0; i < n; ++i) {
      const ParticleForce f = ff.forceOn(i, before, evalLists, h0, h, EvalPoint::Start);
      f0[i] = f.force;
      m0[i] = f.moment;
    }
    evalLists.update(after);
    for (std::size_t i = 0; i < n; ++i) {
      const ParticleForce f = ff.forceOn(i, after, evalLists, h0, h, EvalPoint::Trial);
      f1[i] = f.force;
      m1[i] = f.moment;
    }
    double moved = 0, residual = 0, boundP = 0, boundL = 0, absF = 0, absT = 0;
    Vec3 sumF, sumT, g0, g1, identity;
    for (std::size_t i = 0; i < n; ++i) {
      const double mi = after.mass(i), ii = after.inertia(i);
      const Vec3 &r0 = before.position(i), &v0 = before.velocity(i);
      const Vec3& w0 = before.angularVelocity(i);
      const Vec3 &r1 = after.position(i), &v1 = after.velocity(i), &w1 = after.angularVelocity(i);
      const Vec3 vJ = v0 + (h / mi) * (phi * f1[i] + (1 - phi) * f0[i]);
      const Vec3 wJ = w0 + (h / ii) * (phi * m1[i] + (1 - phi) * m0[i]);
      const Vec3 rJ = r0 + h * (phi * vJ + (1 - phi) * v0);
      moved += norm(r1 - r0);
      residual += norm(rJ - r1);
      boundP += mi * norm(vJ - v1);
      const Vec3 lever = r1 - (0.5 * h) * v1;
      boundL += norm(lever) * mi * norm(vJ - v1) + ii * norm(wJ - w1);
      identity += cross(lever, mi * (vJ - v1)) + ii * (wJ - w1);
      sumF += f1[i];
      sumT += cross(r1, f1[i]) + m1[i];
      absF += norm(f1[i]);
      absT += norm(cross(r1, f1[i])) + norm(m1[i]);
      g0 += cross(v0, f0[i]);
      g1 += cross(v1, f1[i]);
    }
    out.impulse += h * absF;
    if (absF > 0) out.maxN3 = std::max({out.maxN3, norm(sumF) / absF, norm(sumT) / absT});
    const double roundP = (n + 8) * kEps * (sumAbsMomentum(before) + sumAbsMomentum(after));
    const double roundL = (n + 8) * kEps * (sumAbsAngular(before) + sumAbsAngular(after));
    const double boundTolP = mMax * tol * moved / (phi * h) + roundP; // (P)
    const Vec3 dp = linearMomentum(after) - linearMomentum(before);
    const Vec3 dl = angularMomentum(after) - angularMomentum(before);
    const Vec3 trunc = (0.25 * h * h) * (g0 - g1);
    out.worstResidual = std::max(out.worstResidual, residual / (tol * moved)); // (R)
    out.worstP = std::max(out.worstP, norm(dp) / (boundP + roundP));
    out.worstTolP = std::max(out.worstTolP, norm(dp) / boundTolP);
    out.worstL = std::max(out.worstL, norm(dl - trunc) / (boundL + roundL));
    out.worstIdent = std::max(out.worstIdent, norm(dl - trunc + identity) / roundL);
    out.sumBoundP += boundP + roundP;
    out.sumBoundTolP += boundTolP;
    out.sumBoundL += boundL + roundL;
    out.sumTrunc += norm(trunc);
    if (out.steps % 10 == 0) out.maxTouching = std::max(out.maxTouching, touchingPairs(after));
    out.maxBonds = std::max(out.maxBonds, sys.history().bondCount());
  }
  out.dP = norm(linearMomentum(sys.particles()) - p0);
  out.dL = norm(angularMomentum(sys.particles()) - l0);
  std::printf("TOL = %.0e: %zu steps, %zu restarts, <= %zu touching pairs, <= %zu bonds\n"
              "  |dP| = %.3g, sum of residual bounds %.3g, of (P) bounds %.3g, impulse %.3g\n"
              "  worst per step: |dP|/residual bound %.3g, |dP|/(P) %.3g, (R) ratio %.3g\n"
              "  |dL| = %.3g, sum |trunc| %.3g, sum of residual bounds %.3g, worst ratio %.3g,"
              " identity/round-off %.3g, Newton-3 %.3g\n",
              tol, out.steps, out.restarts, out.maxTouching, out.maxBonds, out.dP, out.sumBoundP,
              out.sumBoundTolP, out.impulse, out.worstP, out.worstTolP, out.worstResidual, out.dL,
              out.sumTrunc, out.sumBoundL, out.worstL, out.worstIdent, out.maxN3);
  return out;
}

void expectMeaningful(std::size_t maxTouching, std::size_t maxBonds) {
  // Without collisions the test would be trivial: require many simultaneous contacts and
  // bonds made during the run (observed: ~128 touching pairs, ~20 bonds).
  EXPECT_GE(maxTouching, 20u);
  EXPECT_GE(maxBonds, 1u);
}

} // namespace

TEST(Conservation, ImplicitStaggeredToSolverTolerance) {
  const double tol = 1e-5; // the paper's TOL
  const ImplicitRun r = runImplicit(tol, 0.1);
  expectMeaningful(r.maxTouching, r.maxBonds);
  // Newton's third law and torque balance at every accepted state, to round-off: each of the
  // <~100 partners of a particle adds one rounding of its pair force, so ~1e-14 of sum|F_i|;
  // 1e-12 leaves room for cancellation in sum|F_i|. A broken pair law gives O(1).
  EXPECT_LT(r.maxN3, 1e-12);
  // (R): the accepted state satisfies the discrete equations to TOL.
  EXPECT_LE(r.worstResidual, 1.0);
  // Per step: |dP| within the residual bound and within the TOL bound (P); |dL| minus the
  // scheme's truncation term within the moment of the residual; the identity to round-off.
  EXPECT_LE(r.worstP, 1.0);
  EXPECT_LE(r.worstTolP, 1.0);
  EXPECT_LE(r.worstL, 1.0);
  EXPECT_LE(r.worstIdent, 1.0);
  // Over the run: the drifts are bounded by the sums of the per-step bounds.
  EXPECT_LE(r.dP, r.sumBoundP);
  EXPECT_LE(r.dL, r.sumTrunc + r.sumBoundL);
  // The residual bound is meaningful: far below the momentum the particles exchange, so a pair
  // force applied to one side only (or any error in a fraction > 1e-3 of the exchanges) would
  // break it. (P) itself is not that sharp: m_max (the heavy particles) times the unweighted
  // sum of displacements of all particles, most of which fly freely and carry no residual,
  // puts it at ~10% of the impulse here; it is checked above as the TOL-level statement.
  EXPECT_LT(r.sumBoundP, 1e-3 * r.impulse);
}

TEST(Conservation, ImplicitMomentumErrorScalesWithTolerance) {
  // The momentum error is the solver's, not the scheme's: it is proportional to the residual,
  // which is O(TOL). Lowering TOL by 1e3 must lower the drift by about 1e3; asserting 1e2
  // leaves a factor 10 for the changed number of sweeps and trajectory.
  const ImplicitRun loose = runImplicit(1e-5, 0.1);
  const ImplicitRun tight = runImplicit(1e-8, 0.1);
  expectMeaningful(tight.maxTouching, tight.maxBonds);
  EXPECT_LE(tight.worstResidual, 1.0);
  EXPECT_LE(tight.worstP, 1.0);
  EXPECT_LE(tight.worstL, 1.0);
  EXPECT_GT(loose.dP, 0.0);
  EXPECT_LT(tight.dP, 1e-2 * loose.dP);
}

TEST(Conservation, JacobiSweepsConserveMomentumToRoundOff) {
  // With the Jacobi ordering every sweep evaluates all forces at one state, so the pair forces
  // cancel exactly (canonical pair order: bitwise opposite) and sum_i m_i (v^{K} - v^L) =
  // dt (phi sum F^K + (1 - phi) sum F^L) is the external impulse whatever the residual:
  // momentum changes by round-off only, at any TOL (unlike Gauss-Seidel, whose drift is the
  // residual's, the test above). Round-off per step: each m v and force sum rounds by ~eps of
  // its magnitude, so over the run |dP| <= ~(steps + N) eps (impulse + sum m|v|); 1e-10 of
  // the impulse is far above that (~1e-13) and far below the TOL-level drift (~1e-5).
  const ImplicitRun r = runImplicit(1e-5, 0.1, SweepOrdering::Jacobi);
  expectMeaningful(r.maxTouching, r.maxBonds);
  EXPECT_GT(r.impulse, 0.0);
  EXPECT_LT(r.dP, 1e-10 * r.impulse) << "dP " << r.dP << ", impulse " << r.impulse;
}

TEST(Conservation, VelocityVerletToRoundOff) {
  // Explicit velocity Verlet: kick, drift, kick with forces of consistent states (the velocity-
  // dependent laws see the half-step velocity of every particle), so momentum and angular
  // momentum change only by round-off (the drift r += h v changes r x m v by h v x m v = 0).
  // Per step each of the two kicks rounds every m v once (<= eps |m v_i| per component, 2 eps
  // in norm), the forces' pair sums add ~eps h sum|F| << eps sum|m v|; summed over the run
  // (worst case: linear accumulation) and the final momentum sum (N eps):
  //   |P(t) - P(0)| <= (6 n_steps + N) eps max_t sum_i m_i |v_i|,  likewise for L with
  //   sum_i (|r_i| m_i |v_i| + I_i |w_i|) (the drift rounds r_i by eps |r_i|).
  // Over 5000 steps this is ~7e-12 relative: conservation to round-off (docs/model.md §12.12).
  Scene su = makeScene();
  System sys(su.particles, su.species, su.model, su.neighbors);
  // dt = 2e-5: well below the contact time and 2 m / (c A) of the smallest particles.
  VelocityVerlet integ(2e-5);
  const Vec3 p0 = linearMomentum(sys.particles());
  const Vec3 l0 = angularMomentum(sys.particles());
  auto scaleL = [](const ParticleStore& s) {
    double a = 0.0;
    for (std::size_t i = 0; i < s.size(); ++i)
      a += norm(s.position(i)) * s.mass(i) * norm(s.velocity(i)) +
           s.inertia(i) * norm(s.angularVelocity(i));
    return a;
  };
  double scaleP = sumAbsMomentum(sys.particles()), scaleA = scaleL(sys.particles());
  std::size_t maxTouching = 0, maxBonds = 0, steps = 0;
  double worstP = 0, worstL = 0;
  const std::size_t nPart = sys.particles().size();
  advanceTo(sys, integ, 0.1, [&](const System& s, const StepRecord&) {
    ++steps;
    scaleP = std::max(scaleP, sumAbsMomentum(s.particles()));
    scaleA = std::max(scaleA, scaleL(s.particles()));
    const double k = static_cast<double>(6 * steps + nPart) * kEps;
    worstP = std::max(worstP, norm(linearMomentum(s.particles()) - p0) / (k * scaleP));
    worstL = std::max(worstL, norm(angularMomentum(s.particles()) - l0) / (k * scaleA));
    if (steps % 10 == 0) maxTouching = std::max(maxTouching, touchingPairs(s.particles()));
    maxBonds = std::max(maxBonds, s.history().bondCount());
  });
  std::printf("Verlet: %zu steps, <= %zu touching pairs, <= %zu bonds; worst |dP|/bound %.3g,"
              " |dL|/bound %.3g; final relative |dP| %.3g, |dL| %.3g\n",
              steps, maxTouching, maxBonds, worstP, worstL,
              norm(linearMomentum(sys.particles()) - p0) / scaleP,
              norm(angularMomentum(sys.particles()) - l0) / scaleA);
  expectMeaningful(maxTouching, maxBonds);
  EXPECT_LE(worstP, 1.0);
  EXPECT_LE(worstL, 1.0);
}
