// Physics test: a sphere falling from rest under gravity with Stokes drag
// (docs/model.md §6, (B.2)) follows v(t) = v_t (1 - exp(-t / tau)) and reaches the terminal speed
// v_t = m g / (6 pi mu R), tau = m / (6 pi mu R).
//
// Numerics. The problem is the linear ODE v' = g - v / tau. The phi = 1/2 scheme (3.1) at a
// fixed step dt gives v_n = v_t (1 - r^n) with r = (1 - z/2) / (1 + z/2), z = dt / tau, and
// ln r = -z - z^3/12 - z^5/80 - ..., so r^n = e^{-nz} e^{-y}, y = n (z^3/12 + ...). The error is
//   |v_n - v(t_n)| = v_t e^{-nz} (1 - e^{-y}) <= v_t (nz) e^{-nz} z^2 / 12 (1 + O(z^2))
//                  <= v_t z^2 / (12 e) (1 + O(z^2)),
// the maximum of x e^{-x} being 1/e at x = nz = 1 (t = tau). On the step grid the maximum is
// attained to within O(z^2) too, so the measured maximum must lie in [0.9, 1.01] of this
// bound: a sharp check that the scheme is exactly the trapezoidal rule. The position
// r_n = r_0 + sum dt (v_k + v_{k+1}) / 2 differs from the exact one by the summed velocity
// error (<= v_t tau z^2 / 12, integrating x e^{-x}) plus the trapezoidal quadrature error of
// the exact v (<= dt^2 / 12 int |v''| = v_t tau z^2 / 12): bound v_t tau z^2 / 6.
// The fixed-point solve contracts by phi z ~ 4e-3 per sweep; with TOL = 1e-12 its error is
// ~1e-14 v_t, negligible against z^2 / (12 e) ~ 2e-6.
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

constexpr double kG = 9.81;

struct Fall {
  double vt, tau;
  double maxVelErr; // max over steps of |v_n - v(t_n)|
  double maxPosErr; // max over steps of |x_n - x(t_n)|
  double vFinal;    // speed at the end
  double reynolds;  // Re at the terminal speed
};

Fall fall(DragModel model, double radius, double density, double dt, double tEnd) {
  SpeciesTable sp;
  Species s;
  s.density = density;
  sp.add(s);
  ParticleStore ps;
  ParticleSpec p;
  p.radius = radius;
  ps.add(p, sp);
  ForceModel m;
  m.gravity.g = {-kG, 0.0, 0.0};
  m.drag.model = model; // mu_g = 1.8e-5 Pa s, rho_g = 1.225 kg/m^3, still gas
  System sys(std::move(ps), sp, m);

  const double mass = sys.particles().mass(0);
  const double zeta = 6.0 * std::numbers::pi * m.drag.muGas * radius;
  Fall f{};
  f.tau = mass / zeta;
  f.vt = mass * kG / zeta;
  f.reynolds = 2.0 * radius * m.drag.rhoGas * f.vt / m.drag.muGas;

  ImplicitParams ip = testImplicitParams();
  ip.control.dtInitial = dt;
  ip.control.dtMax = dt;
  ip.control.tol = 1e-12;
  ip.control.maxSweeps = 30;
  ImplicitStaggered integ(ip);
  advanceTo(sys, integ, tEnd, [&](const System& sy, const StepRecord& rec) {
    const double t = rec.t;
    const double e = std::exp(-t / f.tau);
    const double v = -f.vt * (1.0 - e);
    const double x = -f.vt * (t - f.tau * (1.0 - e));
    f.maxVelErr = std::max(f.maxVelErr, std::abs(sy.particles().velocity(0).x - v));
    f.maxPosErr = std::max(f.maxPosErr, std::abs(sy.particles().position(0).x - x));
  });
  f.vFinal = norm(sys.particles().velocity(0));
  return f;
}

void checkFall(const Fall& f, double dt, double tEnd, const char* label) {
  const double z = dt / f.tau;
  const double velBound = f.vt * z * z / (12.0 * std::numbers::e);
  const double posBound = f.vt * f.tau * z * z / 6.0;
  std::printf("%s: tau %.4e s  v_t %.6e m/s  Re %.3g  z %.2e  vel.err/bound %.4f  "
              "pos.err/bound %.4f  |v(T)-v_t|/v_t %.2e\n",
              label, f.tau, f.vt, f.reynolds, z, f.maxVelErr / velBound, f.maxPosErr / posBound,
              std::abs(f.vFinal - f.vt) / f.vt);
  // The relaxation time must be short against the run for the terminal check below.
  ASSERT_GT(tEnd / f.tau, 23.0);
  EXPECT_LT(f.maxVelErr, 1.01 * velBound);
  EXPECT_GT(f.maxVelErr, 0.9 * velBound);
  EXPECT_LT(f.maxPosErr, 1.01 * posBound);
  // Terminal speed: the remaining transient is v_t e^{-T/tau} (< 1.1e-10 v_t for T > 23 tau;
  // the numerical r^n is smaller still), plus round-off. Accepted: 1e-9 v_t.
  EXPECT_NEAR(f.vFinal, f.vt, 1e-9 * f.vt);
}

} // namespace

// R = 0.1 mm, rho = 1000 kg/m^3 in air: tau = 2 rho R^2 / (9 mu) = 0.123 s, v_t = 1.21 m/s.
// T = 3 s ~ 24 tau, dt = 1 ms (z = 8e-3): 3000 steps.
TEST(StokesTerminal, StokesDragTrajectoryAndTerminalSpeed) {
  const double dt = 1e-3, tEnd = 3.0;
  const Fall f = fall(DragModel::Stokes, 1e-4, 1000.0, dt, tEnd);
  checkFall(f, dt, tEnd, "stokes");
}

// The default Chow law reduces to Stokes for Re <= 1 (Appendix B): a 10 um sphere falls at
// v_t ~ 1.2e-2 m/s, Re ~ 0.016, with tau ~ 1.2 ms; the same bounds apply with the same z.
TEST(StokesTerminal, ChowDragIsStokesBelowReynoldsOne) {
  const double tau = 2.0 * 1000.0 * 1e-10 / (9.0 * 1.8e-5);
  const double dt = 8.1e-3 * tau, tEnd = 24.0 * tau;
  const Fall f = fall(DragModel::Chow, 1e-5, 1000.0, dt, tEnd);
  ASSERT_LT(f.reynolds, 1.0);
  checkFall(f, dt, tEnd, "chow, Re < 1");
}
