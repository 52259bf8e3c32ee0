// Order of accuracy of the phi-scheme (docs/model.md §9, (3.1)-(3.2)).
//
// Problem: two unit-mass particles interacting only through the near-field law (2.15) with a
// mass basis, abar1 = abar2 = 1, beta1 = 1, beta2 = 2, so the pair force along n_ij is
//   f(d) = 1/d - 1/d^2       (attraction for d > 1, repulsion for d < 1, d* = 1).
// The centre distance obeys d'' = -(1/m_i + 1/m_j) f(d) = -2 f(d): a smooth anharmonic
// oscillator about d* = 1 with small-amplitude frequency omega = sqrt(2 f'(1)) = sqrt(2).
// Released at rest from d = 1.3 it swings between 1.3 and about 0.785 (energy
// ln d + 1/d = const), far from contact (R_i + R_j = 0.1), so only (2.15) acts.
//
// The reference is an independent RK4 integration of the scalar ODE with a step 100x
// smaller than the smallest step under test; its error (O(h^4), ~1e-13) is far below the
// discretisation errors measured (>= 1e-6).
#include "electrodem/integrate/implicit_staggered.hpp"
#include "electrodem/sim/run.hpp"
#include "support/solver_variant.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

using namespace electrodem;
using electrodem::test_support::testImplicitParams;

namespace {

constexpr double kD0 = 1.3;   // initial centre distance
constexpr double kTEnd = 3.0; // about 2/3 of a period: the error is sampled mid-swing
const double kOmega = std::sqrt(2.0);

double pairForce(double d) {
  return 1.0 / d - 1.0 / (d * d);
}

struct PhaseState {
  double d, v; // centre distance and its rate
};

// RK4 for d'' = -2 f(d).
PhaseState referenceSolution(double tEnd, double h) {
  PhaseState s{kD0, 0.0};
  auto acc = [](double d) { return -2.0 * pairForce(d); };
  const int n = static_cast<int>(std::lround(tEnd / h));
  for (int k = 0; k < n; ++k) {
    const double k1d = s.v, k1v = acc(s.d);
    const double k2d = s.v + 0.5 * h * k1v, k2v = acc(s.d + 0.5 * h * k1d);
    const double k3d = s.v + 0.5 * h * k2v, k3v = acc(s.d + 0.5 * h * k2d);
    const double k4d = s.v + h * k3v, k4v = acc(s.d + h * k3d);
    s.d += h / 6.0 * (k1d + 2.0 * k2d + 2.0 * k3d + k4d);
    s.v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
  }
  return s;
}

// Runs the library's implicit phi-scheme at a fixed step dt and returns the phase-space error
// sqrt(dd^2 + (dv/omega)^2) at kTEnd against the reference.
double runError(double phi, double dt, const PhaseState& ref) {
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore ps;
  ParticleSpec a;
  a.radius = 0.05;
  a.mass = 1.0;
  a.position = {-0.5 * kD0, 0.0, 0.0};
  ParticleSpec b = a;
  b.position = {0.5 * kD0, 0.0, 0.0};
  ps.add(a, sp);
  ps.add(b, sp);

  ForceModel m;
  m.gravity.g = {}; // none (the core default is the paper's -9.81 m/s^2)
  m.drag.model = DragModel::None;
  m.nearField.enabled = true;
  m.nearField.cutoff = std::numeric_limits<double>::infinity(); // all pairs, untapered
  m.nearField.taper = 0.0;
  m.nearField.basis = NearFieldBasis::Mass;
  m.nearField.abar1 = 1.0;
  m.nearField.beta1 = 1.0;
  m.nearField.abar2 = 1.0;
  m.nearField.beta2 = 2.0;
  System sys(std::move(ps), sp, m);

  ImplicitParams ip = testImplicitParams();
  ip.phi = phi;
  ip.control.dtInitial = dt;
  ip.control.dtMax = dt;
  // Fixed-point solve far below the discretisation error. One sweep contracts the iterate by
  // rho ~ phi^2 dt^2 |f'|(1/m_i + 1/m_j) <= 1e-3 here, so the accepted iterate is within
  // rho * TOL * |r^{L+1} - r^L| of the exact solution of (3.1)-(3.2): <= 1e-12 * |step| per step,
  // summed over the run <= 1e-12, while the smallest discretisation error is >= 1e-6. TOL is
  // not set tighter because (3.5) is relative to the step's displacement, which at the
  // turning point of the first step is only f(1.3) dt^2 / 2 ~ 1e-6: a round-off change of one
  // ulp of |r| ~ 0.65 (1e-16) would already read w ~ 1e-10 there and force restarts.
  ip.control.tol = 1e-9;
  ip.control.maxSweeps = 50;
  ImplicitStaggered integ(ip);

  int restarts = 0, wrongSteps = 0;
  advanceTo(sys, integ, kTEnd, [&](const System&, const StepRecord& rec) {
    restarts += rec.restarts;
    if (rec.dt != dt) ++wrongSteps;
  });
  // The step sizes are powers of two and kTEnd is a multiple of each: every step is exactly dt.
  EXPECT_EQ(restarts, 0) << "dt = " << dt;
  EXPECT_EQ(wrongSteps, 0) << "dt = " << dt;

  const auto& s = sys.particles();
  const double d = s.position(1).x - s.position(0).x;
  const double v = s.velocity(1).x - s.velocity(0).x;
  return std::hypot(d - ref.d, (v - ref.v) / kOmega);
}

// Least-squares slope of log(error) against log(dt).
double fittedSlope(const std::vector<double>& dts, const std::vector<double>& errs) {
  const double n = static_cast<double>(dts.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t k = 0; k < dts.size(); ++k) {
    const double x = std::log(dts[k]), y = std::log(errs[k]);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

struct OrderResult {
  double slope;
  std::vector<double> errors;
};

OrderResult measureOrder(double phi) {
  // omega dt from 0.044 to 0.0055: the asymptotic regime (see the slope bands below).
  const std::vector<double> dts{1.0 / 32, 1.0 / 64, 1.0 / 128, 1.0 / 256};
  const PhaseState ref = referenceSolution(kTEnd, dts.back() / 100.0);
  OrderResult r;
  for (const double dt : dts) r.errors.push_back(runError(phi, dt, ref));
  r.slope = fittedSlope(dts, r.errors);
  return r;
}

} // namespace

// phi = 0.5 is the trapezoidal rule: global error C2 dt^2 (1 + O(omega dt)^2) — the rule is
// symmetric, so its error expansion contains even powers only. Over dt in [dt_min, 8 dt_min]
// with omega dt <= 0.044 the relative size of the next term, (omega dt)^2 ~ 2e-3, moves the
// fitted slope by far less than 0.05. Accepted band [1.9, 2.1]: wide enough for an O(1)
// coefficient on that correction, narrow enough to fail for order 1 or 3.
TEST(OrderOfAccuracy, TrapezoidalPhiHalfIsSecondOrder) {
  const OrderResult r = measureOrder(0.5);
  // The errors must sit far above the reference and fixed-point floors (~1e-12).
  for (const double e : r.errors) EXPECT_GT(e, 1e-9) << "error at the floor: slope meaningless";
  EXPECT_GT(r.slope, 1.9);
  EXPECT_LT(r.slope, 2.1);
  std::printf("phi = 0.5: slope %.4f, errors %.3e %.3e %.3e %.3e\n", r.slope, r.errors[0],
              r.errors[1], r.errors[2], r.errors[3]);
}

// phi = 1 is backward Euler: global error C1 dt (1 + a dt + ...). The first correction is
// odd, of relative size ~ omega dt <= 0.044 at the largest step, shifting a two-point slope by
// about a omega dt / (2 ln 2) <= 0.03 a (|a| of order 1). Accepted band [0.9, 1.1].
TEST(OrderOfAccuracy, BackwardEulerPhiOneIsFirstOrder) {
  const OrderResult r = measureOrder(1.0);
  // The errors must sit far above the reference and fixed-point floors (~1e-12).
  for (const double e : r.errors) EXPECT_GT(e, 1e-9) << "error at the floor: slope meaningless";
  EXPECT_GT(r.slope, 0.9);
  EXPECT_LT(r.slope, 1.1);
  std::printf("phi = 1.0: slope %.4f, errors %.3e %.3e %.3e %.3e\n", r.slope, r.errors[0],
              r.errors[1], r.errors[2], r.errors[3]);
}
