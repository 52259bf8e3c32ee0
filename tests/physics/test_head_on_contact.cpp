// Physics test: head-on collision of two equal spheres under the paper's
// contact law (2.3) with area (A.1), dissipation (2.7), integrated by the phi = 0.5 scheme.
#include "electrodem/integrate/implicit_staggered.hpp"
#include "electrodem/sim/run.hpp"
#include "support/solver_variant.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

using namespace electrodem;
using electrodem::test_support::testImplicitParams;

namespace {

constexpr double kR = 0.05;    // radius [m] (the paper's binder particle)
constexpr double kSpeed = 1.0; // each particle approaches at 1 m/s
constexpr double kGap = 0.005; // initial surface gap on each side [m]
constexpr double kTEnd = 0.04; // contact begins at 5 ms and lasts under 10 ms

struct Collision {
  double keBefore, keAfter;
  double vRelBefore, vRelAfter; // approach / separation speeds along x
  double maxEps;                // largest strain-like overlap reached
  double dFinal;                // centre distance at the end
  double maxEnergyDrift;        // max |KE + V - E0| / E0 over the run (V: elastic energy)
};

// Elastic energy of the contact: V(delta) = int_0^delta K (s/2R)^2 pi (R s - s^2/4) ds.
double elasticEnergy(double kp, double delta) {
  if (delta <= 0.0) return 0.0;
  const double d4 = delta * delta * delta * delta;
  return kp * std::numbers::pi / (4.0 * kR * kR) * (kR * d4 / 4.0 - d4 * delta / 20.0);
}

Collision collide(double damping, double dt) {
  SpeciesTable sp;
  Species s; // paper's binder: rho = 2000, K_p0 = 1e7 (stiffened to 1e7 e^0.4 at 300 K)
  s.damping = damping;
  sp.add(s);
  ParticleStore ps;
  ParticleSpec a;
  a.radius = kR;
  a.position = {-(kR + kGap), 0.0, 0.0};
  a.velocity = {kSpeed, 0.0, 0.0};
  ParticleSpec b = a;
  b.position = {kR + kGap, 0.0, 0.0};
  b.velocity = {-kSpeed, 0.0, 0.0};
  ps.add(a, sp);
  ps.add(b, sp);

  ForceModel m;
  m.gravity.g = {}; // none (the core default is the paper's -9.81 m/s^2)
  m.drag.model = DragModel::None;
  m.bond.enabled = false;    // pure contact law: no adhesion
  m.friction = NoFriction{}; // head-on: the tangential velocity is zero anyway
  System sys(std::move(ps), sp, m);

  ImplicitParams ip = testImplicitParams();
  ip.phi = 0.5;
  ip.control.dtInitial = dt;
  ip.control.dtMax = dt;
  // One sweep contracts by rho ~ phi^2 dt^2 k_max (2/m) ~ 1e-5 (k_max ~ 1e5 N/m at the
  // deepest overlap), so TOL = 1e-12 leaves a fixed-point error ~ 1e-17 of each step's motion:
  // nothing next to the discretisation error.
  ip.control.tol = 1e-12;
  ip.control.maxSweeps = 30;
  ImplicitStaggered integ(ip);

  Collision c{};
  c.keBefore = translationalKineticEnergy(sys.particles());
  c.vRelBefore = sys.particles().velocity(0).x - sys.particles().velocity(1).x;
  int restarts = 0;
  advanceTo(sys, integ, kTEnd, [&](const System& sy, const StepRecord& rec) {
    restarts += rec.restarts;
    const auto& p = sy.particles();
    const double d = p.position(1).x - p.position(0).x;
    c.maxEps = std::max(c.maxEps, (2.0 * kR - d) / (2.0 * kR));
    const double kp =
        0.5 * (sy.forceField().particleStiffness(0) + sy.forceField().particleStiffness(1));
    const double e = translationalKineticEnergy(p) + elasticEnergy(kp, 2.0 * kR - d);
    c.maxEnergyDrift = std::max(c.maxEnergyDrift, std::abs(e - c.keBefore) / c.keBefore);
  });
  EXPECT_EQ(restarts, 0);
  const auto& p = sys.particles();
  c.keAfter = translationalKineticEnergy(p);
  c.vRelAfter = p.velocity(1).x - p.velocity(0).x;
  c.dFinal = p.position(1).x - p.position(0).x;
  return c;
}

} // namespace

// Without damping the contact is conservative (potential V(delta) = int K eps^2 A, which is
// C^3 at delta = 0), so the kinetic energy after separation must equal the energy before.
//
// Bounds. The trapezoidal rule conserves the energy of a linear oscillator exactly; for this
// stiffening spring its energy error during contact is O((omega dt)^2) with
// omega = sqrt(k_max / mu), k_max = dF/ddelta at the deepest overlap, mu = m/2. Bound used:
// max over the run of |KE + V - E0| / E0 <= (omega dt)^2 (an O(1) constant on the leading
// term), and halving dt must divide that error by 4 within [3.8, 4.2] (the next term is
// O((omega dt)^2) ~ 1e-4 relative). The rule is symmetric and conjugate to the symplectic
// midpoint rule by a map that is the identity wherever the force vanishes, so once the
// particles have separated the O(dt^2) part of the error is returned: the kinetic energy
// after separation must be within (omega dt)^2 of the initial one and, beyond that, far
// below the in-contact error (< 1/10 of it; what remains comes only from the steps that
// straddle contact entry and exit, where the law is not smooth). A scheme that is not
// symmetric (a wrong F^L, a phi != 1/2 slip) leaves an O(dt) or O(dt^2) residual and fails.
TEST(HeadOnContact, UndampedCollisionConservesKineticEnergy) {
  const double dt1 = 2.0e-5, dt2 = 1.0e-5;
  const Collision c1 = collide(0.0, dt1);
  const Collision c2 = collide(0.0, dt2);
  for (const Collision& c : {c1, c2}) {
    ASSERT_GT(c.dFinal, 2.0 * kR) << "the particles must have separated";
    ASSERT_GT(c.maxEps, 0.05) << "the contact must have been a real one";
  }
  // k_max: d/ddelta [K (delta/2R)^2 pi (R delta - delta^2/4)] ~ 3 K pi delta^2 / (4 R).
  const double kp = 1.0e7 * std::exp(0.4);
  const double mass = 2000.0 * (4.0 / 3.0) * std::numbers::pi * kR * kR * kR;
  const double deltaMax = 2.0 * kR * c1.maxEps;
  const double kMax = 3.0 * kp * std::numbers::pi * deltaMax * deltaMax / (4.0 * kR);
  const double omega = std::sqrt(kMax / (0.5 * mass));
  const double err1 = std::abs(c1.keAfter - c1.keBefore) / c1.keBefore;
  const double err2 = std::abs(c2.keAfter - c2.keBefore) / c2.keBefore;
  std::printf("undamped: eps_max %.4f omega %.1f  dE/E = %.3e (dt %.0e), %.3e (dt %.0e)\n",
              c1.maxEps, omega, err1, dt1, err2, dt2);
  std::printf("in-contact energy drift %.3e (dt %.0e), %.3e (dt %.0e); bound (omega dt)^2 = "
              "%.3e, %.3e\n",
              c1.maxEnergyDrift, dt1, c2.maxEnergyDrift, dt2, (omega * dt1) * (omega * dt1),
              (omega * dt2) * (omega * dt2));
  EXPECT_LT(c1.maxEnergyDrift, (omega * dt1) * (omega * dt1));
  EXPECT_LT(c2.maxEnergyDrift, (omega * dt2) * (omega * dt2));
  const double ratio = c1.maxEnergyDrift / c2.maxEnergyDrift;
  EXPECT_GT(ratio, 3.8) << "in-contact energy error must be second order";
  EXPECT_LT(ratio, 4.2) << "in-contact energy error must be second order";
  EXPECT_LT(err1, (omega * dt1) * (omega * dt1));
  EXPECT_LT(err2, (omega * dt2) * (omega * dt2));
  EXPECT_LT(err1, 0.1 * c1.maxEnergyDrift) << "energy not returned after separation";
  EXPECT_LT(err2, 0.1 * c2.maxEnergyDrift) << "energy not returned after separation";
  // Momentum: equal and opposite velocities stay so (symmetric problem).
  EXPECT_NEAR(c1.vRelAfter, c1.vRelBefore * std::sqrt(c1.keAfter / c1.keBefore), 1e-9);
}

// With damping the coefficient of restitution e = v_sep / v_app is below 1 and strictly
// decreasing in c. Time-step effects on e are O((omega dt)^2) ~ 1e-4, far below the
// differences between the three values of c (a factor 3 apart), so no tolerance is needed
// beyond strict ordering and e < 1.
TEST(HeadOnContact, RestitutionBelowOneAndDecreasingInDamping) {
  const double dt = 1.0e-5;
  double prev = 1.0;
  for (const double c : {1.0e4, 3.0e4, 1.0e5}) {
    const Collision col = collide(c, dt);
    ASSERT_GT(col.dFinal, 2.0 * kR) << "c = " << c << ": the particles must have separated";
    const double e = col.vRelAfter / col.vRelBefore;
    std::printf("c = %.0e: restitution %.4f, KE ratio %.4f\n", c, e, col.keAfter / col.keBefore);
    EXPECT_GT(e, 0.0) << "c = " << c;
    EXPECT_LT(e, prev) << "c = " << c;
    // Energy bookkeeping: KE after = e^2 KE before for this symmetric pair.
    EXPECT_NEAR(col.keAfter / col.keBefore, e * e, 1e-9);
    prev = e;
  }
}
