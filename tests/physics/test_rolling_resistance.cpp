// Physics test: a sphere rolling without slip on the substrate under gravity, with
// the constant-directional-torque rolling resistance (force/models/rolling.hpp, LIGGGHTS
// `rolling_friction cdt`), decelerates at the rate the model predicts.
//
// Substrate x = 0 with normal +x, gravity (-9.81, 0, 0); the sphere starts at the analytic
// resting overlap delta* (|F^n| = m g exactly, no normal motion: see test_sliding_to_rolling)
// moving along +y and spinning at w_z = v0 / L, L = R - delta* the lever arm (§12.7), so its
// contact point is at rest. The rolling torque is M_r = -mu_r R |F^n| e_z (R_eff = R_i at a
// wall; saturated: |w| = v / L >> w_reg throughout). With the tangential contact force F_t at
// lever -L e_x,
//   m dv/dt = F_t,   I dw/dt = -L F_t - mu_r R m g,
// and rolling (v = L w + const) gives (m + I / L^2) dv/dt = -mu_r R m g / L, i.e.
//   a = mu_r g R L / (L^2 + (2/5) R^2)   ->   (5/7) mu_r g as delta* / R -> 0.
//
// Why it is exact in the discrete schemes: force and moment come from one evaluation, so
// m v + (I / L) w changes in each step by exactly -dt mu_r R m g / L (the friction terms
// cancel, for every iterate of the sweep and in velocity Verlet's kicks alike; the rolling
// torque is the same constant at every evaluation). The friction (stick law plus contact-point
// dissipation, both linear in the slip u = v - L w) holds a constant slip u* = m a / ((K_f dt
// + c) A) once the start transient, decaying at lambda >= c A (1/m + L^2/I) ~ 175 /s, is gone.
// Hence v(t2) - v(t1) = -a (t2 - t1) up to: the transient, exp(-lambda t1) u* ~ 1e-17 m/s at
// t1 = 0.2 s; round-off, ~1e-16 per step over 2000 steps on m v (~1e-13 m/s); the sweep's
// residual, ~TOL v / phi per velocity; and a change of u* with dt (adaptive steps only).
#include "electrodem/integrate/implicit_staggered.hpp"
#include "electrodem/integrate/velocity_verlet.hpp"
#include "electrodem/sim/run.hpp"
#include "support/solver_variant.hpp"
#include "support/substrate_equilibrium.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>

using namespace electrodem;
using electrodem::test_support::testImplicitParams;

namespace {

constexpr double kR = 0.05;
constexpr double kG = 9.81;
constexpr double kV0 = 1.0;
constexpr double kMuR = 0.1;
constexpr double kT1 = 0.2, kT2 = 0.5; // measurement window [s]

enum class Scheme { ImplicitFixedStep, ImplicitPaperController, Verlet };

struct Roll {
  double delta0;       // resting overlap
  double a;            // measured deceleration (v(t1) - v(t2)) / (t2 - t1)
  double aPredicted;   // mu_r g R L / (L^2 + 2/5 R^2)
  double maxNormalDev; // max |x - (R - delta0)|
  double wMin;         // smallest |w| in the window (saturation premise)
  double slip;         // the steady slip u* = m a / ((K_f dt_max + c) A)
  double slipDtBound;  // bound on the change of u* with dt in [0, dt_max]
};

/// One sphere of the paper's binder species (c 1e5, K_f 1e7, mu_s 0.4; mu_r = kMuR) resting on
/// the substrate x = 0 at the analytic overlap delta* (|F^n| = m g), with the CDT rolling law.
struct Substrate {
  SpeciesTable species;
  ForceModel model;
  double mass = 0.0, delta0 = 0.0;
};

Substrate substrate() {
  Substrate s;
  Species mat;
  mat.muR = kMuR;
  s.species.add(mat);
  s.model.gravity.g = {-kG, 0.0, 0.0};
  s.model.drag.model = DragModel::None;
  s.model.rolling = ConstantDirectionalTorque{};
  s.model.walls.push_back(Wall{.plane = Plane{.point = {0.0, 0.0, 0.0}, .normal = {1.0, 0.0, 0.0}},
                               .species = 0,
                               .temperature = 300.0});
  const double kp = s.model.thermal.stiffness(mat.kp0, 300.0);
  s.mass = mat.density * (4.0 / 3.0) * std::numbers::pi * kR * kR * kR;
  s.delta0 = test_support::zohdiEquilibrium(kR, kp, s.mass * kG);
  return s;
}

/// The sphere at rest on the substrate, moving at v and spinning at w.
System onSubstrate(const Substrate& su, const Vec3& v, const Vec3& w) {
  ParticleStore ps;
  ParticleSpec p;
  p.radius = kR;
  p.position = {kR - su.delta0, 0.0, 0.0};
  p.velocity = v;
  p.angularVelocity = w;
  ps.add(p, su.species);
  return System(std::move(ps), su.species, su.model);
}

Roll roll(Scheme scheme) {
  const Substrate su = substrate();
  const SpeciesTable& sp = su.species;
  const double mass = su.mass, delta0 = su.delta0;
  const double lever = kR - delta0;
  // Contact point v + w x (-L e_x) at rest.
  System sys = onSubstrate(su, {0.0, kV0, 0.0}, {0.0, 0.0, kV0 / lever});

  const double dtMax = 2.5e-4;
  std::unique_ptr<Integrator> integ;
  if (scheme == Scheme::Verlet) {
    integ = std::make_unique<VelocityVerlet>(dtMax);
  } else {
    ImplicitParams ip = testImplicitParams();
    if (scheme == Scheme::ImplicitFixedStep) {
      ip.control.dtInitial = dtMax;
      ip.control.dtMax = dtMax;
      ip.control.tol = 1e-12;
      ip.control.maxSweeps = 40;
    }
    integ = std::make_unique<ImplicitStaggered>(ip);
  }

  Roll out{};
  out.delta0 = delta0;
  out.aPredicted = kMuR * kG * kR * lever / (lever * lever + 0.4 * kR * kR);
  out.wMin = INFINITY;
  auto watch = [&](const System& sy, const StepRecord&) {
    out.maxNormalDev = std::max(out.maxNormalDev, std::abs(sy.particles().position(0).x - lever));
    if (sy.time() >= kT1) out.wMin = std::min(out.wMin, norm(sy.particles().angularVelocity(0)));
  };
  advanceTo(sys, *integ, kT1, watch);
  const double v1 = sys.particles().velocity(0).y;
  advanceTo(sys, *integ, kT2, watch);
  const double v2 = sys.particles().velocity(0).y;
  out.a = (v1 - v2) / (kT2 - kT1);

  const double area = test_support::substrateArea(kR, delta0);
  const double c = sp[0].damping * area, kfA = sp[0].kf * area;
  out.slip = mass * out.aPredicted / (kfA * dtMax + c);
  // u* ranges over m a / ((K_f dt + c) A) for dt in [0, dt_max]: at most m a K_f dt_max / (c^2 A).
  out.slipDtBound = mass * out.aPredicted * kfA * dtMax / (c * c);
  return out;
}

void report(const char* name, const Roll& r) {
  std::printf("%s: a measured %.12f  predicted %.12f  (5/7) mu_r g %.12f  rel. error %.2e  "
              "delta*/R %.4f  min|w| %.1f rad/s  max|dx| %.2e  slip u* %.2e m/s\n",
              name, r.a, r.aPredicted, 5.0 / 7.0 * kMuR * kG, r.a / r.aPredicted - 1.0,
              r.delta0 / kR, r.wMin, r.maxNormalDev, r.slip);
}

void expectPremises(const Roll& r) {
  EXPECT_LT(r.maxNormalDev, 1e-12 * r.delta0) << "premise: no normal motion, |F^n| = m g";
  EXPECT_GT(r.wMin, 10.0 * ConstantDirectionalTorque{}.omegaReg) << "premise: saturated torque";
  // The lever-arm correction to 5/7: a / ((5/7) mu_r g) - 1 = (3/7) delta*/R to first order.
  EXPECT_NEAR(r.aPredicted / (5.0 / 7.0 * kMuR * kG) - 1.0, 3.0 / 7.0 * r.delta0 / kR,
              r.delta0 / kR * r.delta0 / kR);
}

} // namespace

// Fixed dt = 2.5e-4 and TOL = 1e-12: the sweep's residual leaves ~TOL v / phi ~ 2e-12 m/s on
// each velocity, round-off ~1e-13 m/s, the transient ~1e-17 m/s; over t2 - t1 = 0.3 s that is
// ~1e-11 m/s^2, or 2e-11 of a. Accepted: 1e-9 a.
TEST(RollingResistance, ImplicitFixedStepDeceleratesAtThePredictedRate) {
  const Roll r = roll(Scheme::ImplicitFixedStep);
  report("implicit, fixed dt", r);
  expectPremises(r);
  EXPECT_NEAR(r.a, r.aPredicted, 1e-9 * r.aPredicted);
}

// Velocity Verlet, dt = 2.5e-4 (dt w_n ~ 0.03 for the normal contact, dt lambda ~ 0.05 for the
// slip: stable). Constant forces and torques are integrated exactly; the same round-off and
// transient bounds as above. Accepted: 1e-9 a.
TEST(RollingResistance, VelocityVerletDeceleratesAtThePredictedRate) {
  const Roll r = roll(Scheme::Verlet);
  report("velocity Verlet", r);
  expectPremises(r);
  EXPECT_NEAR(r.a, r.aPredicted, 1e-9 * r.aPredicted);
}

// The paper's controller (TOL 1e-5, dt from 2.5e-6 up to 2.5e-4, the last step shortened onto
// t1 and t2): the steady slip u* depends on dt through the stick term K_f A dt, so v(t1) and
// v(t2) may carry slips of different steps: |du*| <= m a K_f dt_max / (c^2 A). The sweep's
// residual adds ~2 TOL v / phi per velocity. Accepted: the sum of both over (t2 - t1).
TEST(RollingResistance, PaperControllerDeceleratesAtThePredictedRate) {
  const Roll r = roll(Scheme::ImplicitPaperController);
  report("implicit, paper controller", r);
  expectPremises(r);
  const double tol = (r.slipDtBound + 2.0 * 2.0 * 1e-5 * kV0 / 0.5) / (kT2 - kT1);
  std::printf("  accepted |a - a_pred| <= %.2e (%.2e of a)\n", tol, tol / r.aPredicted);
  EXPECT_NEAR(r.a, r.aPredicted, tol);
}

namespace {

// A sphere resting on a frictionless, undamped substrate (|F^n| = m g, no normal motion), spun
// about the tangential axis e_z: the rolling torque is its only moment. I dw/dt = -mu_r R m g
// w / max(w, w_reg): w falls linearly at alpha = mu_r R m g / I = (5/2) mu_r g / R until w_reg
// at t_s = (w0 - w_reg) / alpha, then decays as w_reg exp(-k (t - t_s)), k = alpha / w_reg:
// the regularised branch, where the implicit sweep must still contract (phi dt k < 1).
struct SpinDown {
  double alpha, k, tStop; // predicted
  double wHalf;           // w at t_s / 2 (linear phase)
  double wEnd;            // w at tEnd (exponential phase)
  double tEnd;
  std::size_t shortSteps; // accepted steps below dt other than those landing on t_s / 2, tEnd
};

SpinDown spinDown(double w0, double dt, double tAfterStop) {
  Substrate su = substrate();
  su.model.friction = NoFriction{};
  su.model.dissipation.mode = DissipationMode::None;
  const double mass = su.mass;
  System sys = onSubstrate(su, {}, {0.0, 0.0, w0});

  SpinDown out{};
  const double wReg = ConstantDirectionalTorque{}.omegaReg;
  out.alpha = kMuR * kR * mass * kG / (0.4 * mass * kR * kR);
  out.k = out.alpha / wReg;
  out.tStop = (w0 - wReg) / out.alpha;
  out.tEnd = out.tStop + tAfterStop;
  ImplicitParams ip = testImplicitParams();
  ip.control.dtInitial = dt;
  ip.control.dtMax = dt;
  ip.control.tol = 1e-12;
  ip.control.maxSweeps = 40;
  ImplicitStaggered integ(ip);
  auto watch = [&](const System&, const StepRecord& rec) {
    if (rec.dt < dt && rec.t != 0.5 * out.tStop && rec.t != out.tEnd) ++out.shortSteps;
  };
  advanceTo(sys, integ, 0.5 * out.tStop, watch);
  out.wHalf = sys.particles().angularVelocity(0).z;
  advanceTo(sys, integ, out.tEnd, watch);
  out.wEnd = sys.particles().angularVelocity(0).z;
  return out;
}

} // namespace

// Fixed dt = 2e-6, TOL = 1e-12. Linear phase: a constant torque, exact up to the sweep residual
// and round-off (1e-9 of w0 accepted, as above). Exponential phase: the trapezoidal rule
// (phi = 1/2) multiplies w by (1 - k dt / 2) / (1 + k dt / 2) per step, exp(-k dt) up to
// (k dt)^3 / 12. But the sweep's error (3.5) reads positions only, and nothing translates here:
// the paper's plain sweep accepts its first iterate (§12.2), forward Euler for the spin, factor
// 1 - k dt, off by (k dt)^2 / 2 per step (the predictors and Anderson do better). So N steps
// after the switch are off by at most N (k dt)^2 / 2 relative; the step that holds the switch
// integrates a kinked torque: at most one step's change, alpha dt = k dt w_reg. Accepted:
// k dt + N (k dt)^2 / 2 of w_reg exp(-k T) (6e-3). phi dt k ~ 5e-4: the sweep contracts.
TEST(RollingResistance, SpinDownIsLinearThenExponentialBelowTheRegularisationSpin) {
  const double w0 = 1.0, dt = 2e-6, after = 0.02;
  const SpinDown s = spinDown(w0, dt, after);
  const double wReg = ConstantDirectionalTorque{}.omegaReg;
  const double wHalfPred = w0 - s.alpha * 0.5 * s.tStop;
  const double wEndPred = wReg * std::exp(-s.k * after);
  const double kdt = s.k * dt, steps = after / dt;
  const double tolEnd = (kdt + steps * kdt * kdt / 2.0) * wEndPred;
  std::printf("spin-down: alpha %.4f rad/s^2, k %.1f /s, t_s %.5f s; w(t_s/2) %.12f (pred. "
              "%.12f); w(t_s + %.2f s) %.6e (pred. %.6e, accepted +-%.1e); short steps %zu\n",
              s.alpha, s.k, s.tStop, s.wHalf, wHalfPred, after, s.wEnd, wEndPred, tolEnd,
              s.shortSteps);
  EXPECT_EQ(s.shortSteps, 0u) << "premise: the sweep converged at the fixed step throughout";
  EXPECT_NEAR(s.wHalf, wHalfPred, 1e-9 * w0);
  EXPECT_NEAR(s.wEnd, wEndPred, tolEnd);
  EXPECT_GT(s.wEnd, 0.0) << "the regularised torque never reverses the spin";
}
