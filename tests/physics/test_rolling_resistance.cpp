// Physics test (issue 13): a sphere rolling without slip on the substrate under gravity, with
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

Roll roll(Scheme scheme) {
  SpeciesTable sp;
  Species mat; // paper's values: c 1e5, K_f 1e7, mu_s 0.4
  mat.muR = kMuR;
  sp.add(mat);
  ForceModel m;
  m.gravity.g = {-kG, 0.0, 0.0};
  m.drag.model = DragModel::None;
  m.rolling = ConstantDirectionalTorque{};
  m.walls.push_back(Wall{.plane = Plane{.point = {0.0, 0.0, 0.0}, .normal = {1.0, 0.0, 0.0}},
                         .species = 0,
                         .temperature = 300.0});

  const double kp = m.thermal.stiffness(sp[0].kp0, 300.0);
  const double mass = sp[0].density * (4.0 / 3.0) * std::numbers::pi * kR * kR * kR;
  const double delta0 = test_support::zohdiEquilibrium(kR, kp, mass * kG);
  const double lever = kR - delta0;

  ParticleStore ps;
  ParticleSpec p;
  p.radius = kR;
  p.position = {lever, 0.0, 0.0};
  p.velocity = {0.0, kV0, 0.0};
  p.angularVelocity = {0.0, 0.0, kV0 / lever}; // contact point v + w x (-L e_x) at rest
  ps.add(p, sp);
  System sys(std::move(ps), sp, m);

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
