// Physics test: a sphere resting on the substrate under gravity settles at the
// analytic equilibrium overlap (docs/model.md §3, §7, §8).
//
// Substrate: the plane x = 0 with normal +x, gravity (-9.81, 0, 0) as in the paper. The
// sphere is released at rest just touching the plane, overshoots, and the contact-point
// dissipation (2.7) damps the vertical oscillation. At rest the phi-scheme's fixed point is
// F = 0 exactly (v^{L+1} = v^L = 0 forces phi F^{L+1} + (1 - phi) F^L = 0 with F^{L+1} = F^L),
// so the discrete equilibrium IS the continuous one, independent of dt and of TOL: the only
// errors left are the undamped remainder of the transient and round-off.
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

constexpr double kR = 0.05; // the paper's binder particle
constexpr double kG = 9.81;

struct Settled {
  double delta; // final overlap
  double speed; // final |v|
  double mass;
  double kpPair;  // K_p,ij of particle and wall after thermal softening (4.1)-(4.2)
  double damping; // c
};

Settled settle(const NormalLaw& law, double tEnd) {
  SpeciesTable sp;
  sp.add(Species{}); // paper's values: rho 2000, K_p0 1e7, c 1e5
  ParticleStore ps;
  ParticleSpec p;
  p.radius = kR;
  p.position = {kR, 0.0, 0.0}; // just touching, at rest
  ps.add(p, sp);

  ForceModel m;
  m.normal = law;
  m.gravity.g = {-kG, 0.0, 0.0};
  m.drag.model = DragModel::None;
  m.bond.enabled = false; // adhesion would shift the equilibrium; eps stays < 0.1 anyway
  m.walls.push_back(Wall{.plane = Plane{.point = {0.0, 0.0, 0.0}, .normal = {1.0, 0.0, 0.0}},
                         .species = 0,
                         .temperature = 300.0});
  System sys(std::move(ps), sp, m);

  ImplicitStaggered integ(testImplicitParams()); // the paper's controller: TOL 1e-5, dt_max 2.5e-4
  advanceTo(sys, integ, tEnd);

  const auto& s = sys.particles();
  Settled out{};
  out.delta = kR - s.position(0).x;
  out.speed = norm(s.velocity(0));
  out.mass = s.mass(0);
  out.kpPair = 0.5 * (sys.forceField().particleStiffness(0) + sys.forceField().wallStiffness(0));
  out.damping = sp[0].damping;
  return out;
}

double substrateArea(double delta) {
  return test_support::substrateArea(kR, delta);
}
double zohdiEquilibrium(double kp, double mg) {
  return test_support::zohdiEquilibrium(kR, kp, mg);
}

// Tolerance on the overlap. Transient: near equilibrium the vertical motion is a damped
// oscillator with decay rate lambda = c A(delta*) / (2 m); starting from an offset of at most
// delta* it leaves delta* exp(-lambda T). With c = 1e5, A(delta*) ~ 5.5e-4 m^2, m = 1.05 kg,
// lambda ~ 26 /s and lambda T ~ 39 (checked below): e^-39 ~ 1e-17 relative. The early phase,
// at smaller overlap and area, decays more slowly, which we bound generously by demanding
// lambda T > 30 (e^-30 ~ 1e-13). Round-off: the position x ~ R has ulp ~ 7e-18, 4e-15 of
// delta*. TOL does not enter (see the header). Accepted relative error: 1e-9, many orders
// above the sum of these and still a sharp test (a wrong K_p,ij, area or eps changes delta*
// by percent).
constexpr double kRelTol = 1e-9;

} // namespace

TEST(RestingContact, ZohdiLawReachesAnalyticOverlap) {
  const double kTEnd = 1.5;
  const Settled s = settle(ZohdiPowerLaw{}, kTEnd);
  // §12.8 and §12.14: particle and substrate both at 300 K, K_p = 1e7 exp(0.4).
  EXPECT_NEAR(s.kpPair, 1.0e7 * std::exp(0.4), 1e-6);
  const double mg = s.mass * kG;
  const double deltaStar = zohdiEquilibrium(s.kpPair, mg);
  const double lambda = s.damping * substrateArea(deltaStar) / (2.0 * s.mass);
  std::printf("Zohdi: delta* %.15e  simulated %.15e  rel.err %.2e  lambda T %.1f  |v| %.1e\n",
              deltaStar, s.delta, std::abs(s.delta - deltaStar) / deltaStar, lambda * kTEnd,
              s.speed);
  ASSERT_GT(lambda * kTEnd, 30.0) << "run too short for the transient bound";
  EXPECT_LT(deltaStar / kR, 0.1) << "equilibrium must be below the bonding strain";
  EXPECT_NEAR(s.delta, deltaStar, kRelTol * deltaStar);
  // The velocity left by the transient is of order omega delta* e^{-lambda T}: tiny.
  EXPECT_LT(s.speed, 1e-9);
}

// Hertz law: (4/3) E* sqrt(R*) delta^{3/2} = m g with R* = R on the plane and
// 1/E* = 2 (1 - nu^2) / E (particle and substrate of the same species): closed form. The
// Hertz overlap is 5x smaller, so the area and the decay rate lambda (~5 /s) are too: the run is
// longer to keep the same transient bound lambda T > 30.
TEST(RestingContact, HertzLawReachesAnalyticOverlap) {
  const double kTEnd = 8.0;
  const Settled s = settle(HertzLaw{}, kTEnd);
  const Species sp{};
  const double eStar = sp.youngs / (2.0 * (1.0 - sp.poisson * sp.poisson));
  const double mg = s.mass * kG;
  const double deltaStar = std::pow(3.0 * mg / (4.0 * eStar * std::sqrt(kR)), 2.0 / 3.0);
  const double lambda = s.damping * substrateArea(deltaStar) / (2.0 * s.mass);
  std::printf("Hertz: delta* %.15e  simulated %.15e  rel.err %.2e  lambda T %.1f  |v| %.1e\n",
              deltaStar, s.delta, std::abs(s.delta - deltaStar) / deltaStar, lambda * kTEnd,
              s.speed);
  ASSERT_GT(lambda * kTEnd, 30.0) << "run too short for the transient bound";
  EXPECT_NEAR(s.delta, deltaStar, kRelTol * deltaStar);
  EXPECT_LT(s.speed, 1e-9);
}
