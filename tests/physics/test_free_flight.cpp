// Physics test: a single charged particle in a uniform E field plus gravity.
#include "electrodem/integrate/implicit_staggered.hpp"
#include "electrodem/sim/run.hpp"
#include "support/solver_variant.hpp"

#include <gtest/gtest.h>

using namespace electrodem;
using electrodem::test_support::testImplicitParams;

TEST(FreeFlight, ChargedParticleMatchesClosedForm) {
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore ps;
  const Vec3 r0{1.0, 0.5, -0.2}, v0{-1.0, 0.3, 0.1};
  ps.add({r0, v0, {}, 0.05}, sp);
  assignCharges(ps, ChargeRule::PerUnitArea, 100.0);
  ForceModel m;
  m.gravity.g = {-9.81, 0, 0};
  m.lorentz.electric = {-100.0, 20.0, 0.0};
  m.drag.model = DragModel::None;
  System sys(std::move(ps), sp, m);
  ImplicitStaggered integ(testImplicitParams());
  advanceTo(sys, integ, 1.0);
  const auto& s = sys.particles();
  // docs/model.md §10 (4.4): constant acceleration a = qE/m + g.
  const Vec3 a = (s.charge(0) / s.mass(0)) * m.lorentz.electric + m.gravity.g;
  const Vec3 r = r0 + v0 * 1.0 + 0.5 * a * 1.0;
  const Vec3 v = v0 + a * 1.0;
  EXPECT_DOUBLE_EQ(sys.time(), 1.0);
  EXPECT_LT(norm(s.position(0) - r) / norm(r), 1e-12);
  EXPECT_LT(norm(s.velocity(0) - v) / norm(v), 1e-12);
}
