// Physics test: a sphere launched sliding (no spin) on the substrate ends
// rolling without slip at v0 / (1 + 2 R^2 / (5 L^2)), L = R - delta the lever arm
// (docs/model.md §12.7), and the contact-point dissipation never adds kinetic energy (§3).
//
// Substrate x = 0 with normal +x, gravity (-9.81, 0, 0); the sphere starts at the analytic
// resting overlap delta* (K eps^2 A = m g, solved by bisection) with zero normal velocity, so
// no vertical oscillation is excited: the tangential forces and moments have no normal
// component, and the normal part of the contact-point dissipation, c A (dv . n), vanishes
// while v_x = 0. Gravity and the normal contact then do no work and the potential energies
// (m g x and the elastic energy of the contact) stay constant; the kinetic energy alone must
// be non-increasing. The test checks the premise (x stays at R - delta*).
//
// Why the final speed is exact in the discrete scheme: the tangential contact force F_t acts
// at lever -L e_x, so m dv_y = dt Fbar and I dw_z = -L dt Fbar in every sweep of (3.1), with
// the same Fbar (force and moment come from one evaluation). Hence m v_y + (I / L) w_z is an
// exact invariant of every iterate, for any dt, phi and TOL, as long as L is constant. Rolling
// means v_y = L w_z, which gives v = v0 / (1 + I / (m L^2)) = v0 / (1 + 2 R^2 / (5 L^2)).
#include "electrodem/integrate/implicit_staggered.hpp"
#include "electrodem/sim/run.hpp"
#include "support/solver_variant.hpp"
#include "support/substrate_equilibrium.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

using namespace electrodem;
using electrodem::test_support::testImplicitParams;

namespace {

constexpr double kR = 0.05;
constexpr double kG = 9.81;
constexpr double kV0 = 5.0; // fast enough that the contact starts in the slip branch of (2.9)

double substrateArea(double delta) {
  return test_support::substrateArea(kR, delta);
}
double zohdiEquilibrium(double kp, double mg) {
  return test_support::zohdiEquilibrium(kR, kp, mg);
}

struct Slide {
  double delta0;       // resting overlap the run started from
  double vFinal;       // v_y at the end
  double slipFinal;    // |contact-point velocity| at the end
  double maxKeRise;    // largest step-to-step increase of the total kinetic energy
  double ke0;          // initial kinetic energy
  double maxNormalDev; // max |x - (R - delta0)| over the run
  double relaxRate;    // lambda of the slip's exponential decay (see below)
  double tEnd;
  bool slipAtStart; // the first contact was in the slip branch
  std::size_t bonds;
};

// control: the integrator's controller; tEnd: run length.
Slide slide(const StepControlParams& control, double tEnd) {
  SpeciesTable sp;
  sp.add(Species{}); // paper's values: c 1e5, K_f 1e7, mu_s 0.4, mu_d 0.3
  ForceModel m;
  m.gravity.g = {-kG, 0.0, 0.0};
  m.drag.model = DragModel::None;
  m.walls.push_back(Wall{.plane = Plane{.point = {0.0, 0.0, 0.0}, .normal = {1.0, 0.0, 0.0}},
                         .species = 0,
                         .temperature = 300.0});

  // The pair stiffness the library will use (both at 300 K), to start at equilibrium.
  const double kp = m.thermal.stiffness(sp[0].kp0, 300.0);
  const double mass = sp[0].density * (4.0 / 3.0) * std::numbers::pi * kR * kR * kR;
  const double delta0 = zohdiEquilibrium(kp, mass * kG);

  ParticleStore ps;
  ParticleSpec p;
  p.radius = kR;
  p.position = {kR - delta0, 0.0, 0.0};
  p.velocity = {0.0, kV0, 0.0};
  ps.add(p, sp);
  System sys(std::move(ps), sp, m);
  EXPECT_DOUBLE_EQ(
      0.5 * (sys.forceField().particleStiffness(0) + sys.forceField().wallStiffness(0)), kp);

  Slide out{};
  out.delta0 = delta0;
  out.tEnd = tEnd;
  out.ke0 = translationalKineticEnergy(sys.particles()) + rotationalKineticEnergy(sys.particles());
  // (2.9) at the start: slip if K_f |dv_t| A dt >= mu_s |F^n| (F^n = m g at equilibrium).
  const double area = substrateArea(delta0);
  out.slipAtStart = sp[0].kf * kV0 * area * control.dtInitial >= sp[0].muS * mass * kG;
  // Slip-velocity decay rate: the contact-point dissipation alone is a viscous coefficient
  // eta = c A on the contact-point velocity, whose effective inverse mass is 1/m + L^2/I.
  // The friction force only adds to it (K_f A dt in the stick branch), so this is a lower bound.
  const double lever = kR - delta0;
  const double inertia = 0.4 * mass * kR * kR;
  out.relaxRate = sp[0].damping * area * (1.0 / mass + lever * lever / inertia);

  ImplicitParams ip = testImplicitParams();
  ip.control = control;
  ImplicitStaggered integ(ip);
  double kePrev = out.ke0;
  advanceTo(sys, integ, tEnd, [&](const System& sy, const StepRecord& rec) {
    const double ke = rec.kineticTranslational + rec.kineticRotational;
    out.maxKeRise = std::max(out.maxKeRise, ke - kePrev);
    kePrev = ke;
    out.maxNormalDev =
        std::max(out.maxNormalDev, std::abs(sy.particles().position(0).x - (kR - delta0)));
  });
  const auto& s = sys.particles();
  out.vFinal = s.velocity(0).y;
  // Contact-point velocity v + w x (L n), n = -e_x.
  const double leverNow = s.position(0).x;
  out.slipFinal = norm(s.velocity(0) + cross(s.angularVelocity(0), Vec3{-leverNow, 0.0, 0.0}));
  out.bonds = sys.history().bondCount();
  return out;
}

double rollingSpeed(double delta) {
  const double lever = kR - delta;
  return kV0 / (1.0 + 2.0 * kR * kR / (5.0 * lever * lever));
}

} // namespace

// Tolerances. The slip decays as exp(-lambda t), lambda >= 175 /s; T = 0.3 s gives
// lambda T > 50 (asserted > 40), a remainder ~ 1e-22 of v0. The invariant above is exact up to
// round-off (~1e-16 per step, ~1e-13 over the 1200+ steps) and the variation of L, itself at
// round-off (asserted: |x - x0| < 1e-12 delta*). Accepted: |v - v_roll| < 1e-10 v0 and
// final slip < 1e-10 v0. The prediction differs from the textbook 5/7 v0 by about 2% at this
// overlap, which the test also asserts, so a lever arm of R (or of the centre) fails it.
TEST(SlidingToRolling, PaperControllerEndsRollingAtLeverArmSpeed) {
  const Slide s = slide(StepControlParams{}, 0.3); // the paper's TOL 1e-5, dt 2.5e-6 .. 2.5e-4
  const double vRoll = rollingSpeed(s.delta0);
  std::printf("paper controller: v_final/v0 %.12f  predicted %.12f  5/7 = %.12f  slip %.2e  "
              "lambda T %.1f  max|dx| %.2e  max KE rise %.2e KE0\n",
              s.vFinal / kV0, vRoll / kV0, 5.0 / 7.0, s.slipFinal, s.relaxRate * s.tEnd,
              s.maxNormalDev, s.maxKeRise / s.ke0);
  ASSERT_GT(s.relaxRate * s.tEnd, 40.0) << "run too short for the exponential approach";
  ASSERT_EQ(s.bonds, 0u) << "eps* < eps_crit: no bond expected";
  EXPECT_LT(s.maxNormalDev, 1e-12 * s.delta0) << "premise: no normal motion";
  EXPECT_NEAR(s.vFinal, vRoll, 1e-10 * kV0);
  EXPECT_LT(s.slipFinal, 1e-10 * kV0);
  EXPECT_GT(std::abs(s.vFinal / kV0 - 5.0 / 7.0), 0.01) << "lever arm must be R - delta";
}

// Kinetic energy (translational + rotational) is non-increasing step to step. Fixed step
// dt = 2.5e-4 and TOL = 1e-12. Bound on a spurious rise: (i) round-off of the energy sums,
// a few ulp of KE0 (~1e-15 KE0); (ii) the fixed-point error: one sweep contracts by
// rho ~ phi dt lambda ~ 0.02, the last sweep changed v by <= TOL |v| / phi, so the accepted v
// is within ~ rho * 2 TOL |v| of the solution of (3.1), an energy error ~ 0.1 TOL KE0. Both are
// far below the accepted 1e-12 KE0. The exact scheme dissipates: with linear viscous forces
// F = -eta u at the contact point, dKE = dt Fbar . ubar = -dt eta |ubar|^2 <= 0, and in the
// slip branch Fbar stays antiparallel to ubar.
TEST(SlidingToRolling, KineticEnergyNeverIncreases) {
  StepControlParams c;
  c.dtInitial = 2.5e-4;
  c.dtMax = 2.5e-4;
  c.tol = 1e-12;
  c.maxSweeps = 40;
  const Slide s = slide(c, 0.3);
  ASSERT_TRUE(s.slipAtStart) << "the run should exercise the slip branch of (2.9) first";
  const double keRoll = 0.5 * (1.0 + 2.0 * kR * kR / (5.0 * (kR - s.delta0) * (kR - s.delta0))) *
                        (4.0 / 3.0) * std::numbers::pi * kR * kR * kR * 2000.0 *
                        rollingSpeed(s.delta0) * rollingSpeed(s.delta0);
  std::printf("fixed dt: max KE rise %.2e of KE0; v_final/v0 %.12f (pred. %.12f); KE "
              "rolling/KE0 %.6f\n",
              s.maxKeRise / s.ke0, s.vFinal / kV0, rollingSpeed(s.delta0) / kV0, keRoll / s.ke0);
  EXPECT_LT(s.maxKeRise, 1e-12 * s.ke0);
  EXPECT_LT(s.maxNormalDev, 1e-12 * s.delta0) << "premise: no normal motion";
  EXPECT_NEAR(s.vFinal, rollingSpeed(s.delta0), 1e-10 * kV0);
}
