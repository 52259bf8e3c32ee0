// Physics test: a charged sphere released at height h0 over a grounded plane falls under
// its image force alone (docs/model.md §5, "Coulomb forces and a grounded substrate"). The
// image potential is U(h) = -k q^2 / (4 h), so the speed at height h is
// v(h) = sqrt(2 k q^2 / (4 m) (1 / h - 1 / h0)), and E = m v^2 / 2 + U(h) is conserved.
#include "electrodem/integrate/velocity_verlet.hpp"
#include "electrodem/system/system.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace electrodem;

namespace {

struct Fall {
  System sys;
  double k, q, m;
};

// No gravity, no drag, no wall contact before the end (the particle stops 2 radii above
// the plane): the image force is the only force.
Fall released(double h0) {
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore ps;
  ParticleSpec p;
  p.position = {0.0, 0.0, h0};
  p.radius = 0.01;
  p.charge = 1e-5;
  ps.add(p, sp);
  ForceModel model;
  model.gravity.g = {};
  model.drag.model = DragModel::None;
  model.coulomb.enabled = true;
  model.coulomb.groundedPlane = GroundedPlane{.point = {}, .normal = {0.0, 0.0, 1.0}};
  System sys(std::move(ps), sp, model);
  const double m = sys.particles().mass(0);
  return {std::move(sys), model.coulomb.k(), 1e-5, m};
}

double energy(const Fall& f) {
  const auto& s = f.sys.particles();
  const double h = s.position(0).z, v2 = dot(s.velocity(0), s.velocity(0));
  return 0.5 * f.m * v2 - f.k * f.q * f.q / (4.0 * h);
}

} // namespace

// Falls from h0 = 1 m to h = 0.1 m (from 27 to 2700 m/s^2), at two steps: the energy error
// of velocity Verlet is second order, so halving dt divides the largest error by about 4
// (between 3 and 5); the speed at the end matches v(h) within that error (100 times it:
// the energy's relative error maps onto the speed's through |E| / (m v^2), about 1 here).
TEST(ImageChargeFall, EnergyIsConservedToSecondOrder) {
  double worst[2] = {0.0, 0.0};
  for (int run = 0; run < 2; ++run) {
    Fall f = released(1.0);
    const double dt = (run == 0 ? 2e-4 : 1e-4);
    VelocityVerlet verlet(dt);
    const double e0 = energy(f);
    while (f.sys.particles().position(0).z > 0.1) {
      verlet.step(f.sys, 1e300);
      worst[run] = std::max(worst[run], std::abs(energy(f) - e0) / std::abs(e0));
    }
    const auto& s = f.sys.particles();
    const double h = s.position(0).z;
    const double v = std::sqrt(2.0 * f.k * f.q * f.q / (4.0 * f.m) * (1.0 / h - 1.0));
    EXPECT_NEAR(-s.velocity(0).z, v, 100.0 * worst[run] * v) << dt;
    EXPECT_EQ(s.velocity(0).x, 0.0);
  }
  ASSERT_GT(worst[1], 0.0);
  const double ratio = worst[0] / worst[1];
  EXPECT_GT(ratio, 3.0) << worst[0] << " " << worst[1];
  EXPECT_LT(ratio, 5.0) << worst[0] << " " << worst[1];
}
