// Physics test (docs/fields.md): a field map drives the run. A charged
// sphere in the mapped field E = (-k x, 0, 0) (a grid of 5 x 3 x 3 points; trilinear
// interpolation reproduces a linear field to rounding) oscillates as x(t) = x0 cos(w t),
// w^2 = q k / m (docs/model.md §5, (2.14)).
//
// Numerics. For the linear system x' = v, v' = -w^2 x the phi = 1/2 scheme (3.1) is the
// trapezoidal rule, which maps (x, v / w) by a rotation through theta = 2 atan(w dt / 2) per
// step: x_n = x0 cos(n theta), exactly. What remains is the fixed-point solve (TOL = 1e-12 of
// each step's change, <= 1e-12 x0 w dt per step) and rounding (~eps x0 per step): over
// N = 2000 steps below 1e-10 x0 together; 1e-9 x0 is the bound. Against the exact motion the
// phase lags by n (w dt - theta) = n (w dt)^3 / 12 (1 + O(w^2 dt^2)), so
// |x_n - x0 cos(w t_n)| <= x0 t w^3 dt^2 / 12; the measured maximum must reach 0.8 of the
// bound at the end of the run (where |sin| is near 1 in the last quarter period) and stay
// below 1.01 of it: the field the map gives is the linear one, not merely close to it.
#include "electrodem/force/models/field_map.hpp"
#include "electrodem/integrate/implicit_staggered.hpp"
#include "electrodem/sim/run.hpp"
#include "support/solver_variant.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>

using namespace electrodem;
using electrodem::test_support::testImplicitParams;

TEST(FieldMapOscillator, MappedLinearFieldGivesHarmonicMotion) {
  constexpr double kPi = std::numbers::pi;
  const double x0 = 0.01, q = 1e-9, radius = 1e-4, density = 1000.0;
  const double w = 2.0 * kPi; // period 1 s
  SpeciesTable sp;
  Species s;
  s.density = density;
  sp.add(s);
  ParticleStore ps;
  ParticleSpec p;
  p.radius = radius;
  p.position = {x0, 0.0, 0.0};
  p.charge = q;
  ps.add(p, sp);
  const double mass = ps.mass(0);
  const double k = w * w * mass / q; // [N/C per m]

  // The grid spans [-2 x0, 2 x0] along x (the motion stays within +-x0), [-x0, x0] across.
  FieldMap map;
  map.dims = {5, 3, 3};
  map.origin = {-2.0 * x0, -x0, -x0};
  map.spacing = {x0, x0, x0};
  for (std::size_t kz = 0; kz < 3; ++kz)
    for (std::size_t j = 0; j < 3; ++j)
      for (std::size_t i = 0; i < 5; ++i)
        map.values.push_back({-k * (map.origin.x + static_cast<double>(i) * x0), 0.0, 0.0});
  ForceModel m;
  m.gravity.g = {};
  m.drag.model = DragModel::None;
  m.lorentz.electricMap = std::make_shared<const FieldMap>(map);
  validate(m, sp.size());
  System sys(std::move(ps), sp, m);

  const double dt = 1e-3, tEnd = 2.0;
  ImplicitParams ip = testImplicitParams();
  ip.control.dtInitial = dt;
  ip.control.dtMax = dt;
  ip.control.tol = 1e-12;
  ip.control.maxSweeps = 30;
  ImplicitStaggered integ(ip);
  const double theta = 2.0 * std::atan(0.5 * w * dt);
  double maxDiscrete = 0.0, maxExact = 0.0, tLast = 0.0;
  std::size_t steps = 0;
  advanceTo(sys, integ, tEnd, [&](const System& sy, const StepRecord& rec) {
    ++steps;
    const double n = std::round(rec.t / dt);
    const double x = sy.particles().position(0).x;
    maxDiscrete = std::max(maxDiscrete, std::abs(x - x0 * std::cos(n * theta)));
    maxExact = std::max(maxExact, std::abs(x - x0 * std::cos(w * rec.t)));
    tLast = rec.t;
  });
  const double phaseBound = x0 * tEnd * w * w * w * dt * dt / 12.0;
  std::printf("steps %zu  |x - x0 cos(n theta)| %.3e x0  |x - x0 cos(w t)| / bound %.4f\n", steps,
              maxDiscrete / x0, maxExact / phaseBound);
  ASSERT_NEAR(tLast, tEnd, 1e-9);
  ASSERT_NEAR(static_cast<double>(steps), tEnd / dt, 1.0); // a fixed step: the analysis holds
  EXPECT_LT(maxDiscrete, 1e-9 * x0);
  EXPECT_LT(maxExact, 1.01 * phaseBound);
  EXPECT_GT(maxExact, 0.8 * phaseBound);
}
