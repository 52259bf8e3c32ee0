#include "electrodem/integrate/implicit_staggered.hpp"
#include "electrodem/sim/run.hpp"

#include <gtest/gtest.h>

using namespace electrodem;

TEST(Smoke, TwoParticlesFall) {
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore ps;
  ps.add({{0, 0, 0}, {-1, 0, 0}, {}, 0.05}, sp);
  ps.add({{0.2, 0, 0}, {-1, 0, 0}, {}, 0.05}, sp);
  ForceModel m;
  m.gravity.g = {-9.81, 0, 0};
  m.walls.push_back({Plane{{-0.5, 0, 0}, {1, 0, 0}}});
  System sys(std::move(ps), sp, m);
  ImplicitStaggered integ(ImplicitParams{});
  advanceTo(sys, integ, 0.5);
  EXPECT_GT(sys.particles().position(0).x, -0.5);
}
