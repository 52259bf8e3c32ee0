// The viscous rolling resistance (force/models/rolling.hpp, ViscousRolling: LAMMPS' `rolling
// sds` without its spring and cap): the law against a hand computation, then a sphere spinning
// on a fixed wall contact, whose spin decays exponentially at the closed-form rate.
#include "electrodem/core/error.hpp"
#include "electrodem/force/contact_kernel.hpp"
#include "electrodem/integrate/velocity_verlet.hpp"
#include "electrodem/sim/run.hpp"
#include "electrodem/system/system.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace electrodem;

namespace {

// A hand computation of the same formula in another order: 1e-14 relative is round-off
// (a few ulp) with margin.
constexpr double kRel = 1e-14;

} // namespace

// M_r = -eta_r R*^2 w_r, w_r = (w_i - w_j) minus its normal part: -M_r on the partner, none
// from a spin about the normal, none with eta_r = 0.
TEST(ViscousRolling, MomentIsTheDampingOfTheRollingSpinTimesRStarSquared) {
  const ViscousRolling law{.damping = 3.0};
  const Vec3 n{0.0, 0.6, 0.8};
  const RollingInput in{.n = n, .wi = {1.0, -2.0, 4.0}, .wj = {0.5, 1.0, -1.0}, .rEff = 0.04};
  const Vec3 w = in.wi - in.wj;
  const Vec3 wr = w - dot(w, n) * n;
  Vec3 m;
  ASSERT_TRUE(law.moment(in, m));
  const Vec3 want = -3.0 * 0.04 * 0.04 * wr;
  EXPECT_NEAR(norm(m - want), 0.0, kRel * norm(want));
  EXPECT_NEAR(dot(m, n), 0.0, kRel * norm(want)) << "in the contact plane";

  Vec3 none;
  EXPECT_TRUE(law.moment({.n = n, .wi = 5.0 * n, .wj = {}, .rEff = 0.04}, none));
  EXPECT_NEAR(norm(none), 0.0, kRel) << "a spin about the normal is not rolling";
  EXPECT_FALSE(ViscousRolling{}.moment(in, m)) << "eta_r = 0 (the default): off";

  // In the kernel: M_r on i, -M_r on the partner, nothing else with no other tangential law.
  const ContactGeometry g = pairGeometry({0, 0, 0}, 0.05, {0, 0.09 * 0.6, 0.09 * 0.8}, 0.05);
  const ContactOutput c = contactForce(
      HookeLaw{}, NoFriction{}, DissipationLaw{DissipationMode::None}, BondLaw{.enabled = false}, g,
      PairParams{}, nullptr,
      ContactInput{
          .vi = {}, .wi = in.wi, .vj = {}, .wj = in.wj, .kp = 0.0, .rStar = 0.025, .dt = 1e-4},
      law);
  const Vec3 kernelWant = -3.0 * 0.025 * 0.025 * wr;
  EXPECT_NEAR(norm(c.momentI - kernelWant), 0.0, kRel * norm(kernelWant));
  EXPECT_NEAR(norm(c.momentJ + kernelWant), 0.0, kRel * norm(kernelWant));
}

namespace {

constexpr double kR = 0.01;     // sphere radius [m]; R* = R at a wall
constexpr double kW0 = 50.0;    // initial spin about z, in the wall's plane x = 0 [rad/s]
constexpr double kLambda = 5.0; // decay rate eta_r R*^2 / I [1/s]
constexpr double kT = 0.4;      // duration [s], lambda T = 2

/// The spin about z after kT: a sphere resting in the wall x = 0 at overlap R/100 with no
/// normal force (K_p = 0, thermal softening off), no friction, dissipation, bond or body force, so
/// that the rolling moment is the only one: I dw/dt = -eta_r R^2 w, w = w0 exp(-lambda t), lambda =
/// eta_r R^2 / I, I = (2/5) m R^2.
double spinAfter(double dt) {
  SpeciesTable species;
  Species mat;
  mat.kp0 = 0.0;
  species.add(mat);
  const double mass = mat.density * (4.0 / 3.0) * std::numbers::pi * kR * kR * kR;
  const double inertia = 0.4 * mass * kR * kR;
  ForceModel model;
  model.thermal.enabled = false; // K_p = K_p0 = 0, not the floor K_lim
  model.friction = NoFriction{};
  model.dissipation.mode = DissipationMode::None;
  model.bond.enabled = false;
  model.gravity.g = {};
  model.drag.model = DragModel::None;
  model.rolling = ViscousRolling{.damping = kLambda * inertia / (kR * kR)};
  model.walls.push_back(Wall{.plane = Plane{.point = {0.0, 0.0, 0.0}, .normal = {1.0, 0.0, 0.0}},
                             .species = 0,
                             .temperature = 300.0});
  ParticleStore ps;
  ParticleSpec p;
  p.radius = kR;
  p.position = {0.99 * kR, 0.0, 0.0};
  p.angularVelocity = {0.0, 0.0, kW0};
  ps.add(p, species);
  System sys(std::move(ps), species, model);
  VelocityVerlet verlet(dt);
  advanceTo(sys, verlet, kT, [](const System&, const StepRecord&) {});
  EXPECT_EQ(sys.particles().position(0).x, 0.99 * kR) << "no force: the contact stays";
  return sys.particles().angularVelocity(0).z;
}

} // namespace

// Velocity Verlet kicks with the moment of the half-kicked spin, so the half-step spins follow
// explicit Euler, u_{n+1} = (1 - lambda dt) u_n: the scheme is first order for a
// spin-proportional moment. log(1 - a) = -a - a^2/2 - ..., a = lambda dt, so after T the
// relative error is lambda^2 dt T / 2 to leading order (5e-4 at dt = 1e-4 s; the end kicks
// add O(a^2)); the test allows 1.2 times that and checks that halving dt halves the error.
TEST(ViscousRolling, SpinOnAFixedContactDecaysExponentiallyAtTheClosedFormRate) {
  const double exact = kW0 * std::exp(-kLambda * kT);
  const double dt = 1e-4;
  const double coarse = spinAfter(dt) / exact - 1.0;
  const double fine = spinAfter(0.5 * dt) / exact - 1.0;
  const double bound = 0.5 * kLambda * kLambda * dt * kT;
  EXPECT_LT(std::abs(coarse), 1.2 * bound) << "relative error at dt = " << dt;
  EXPECT_GT(std::abs(coarse), 0.8 * bound) << "the error is the scheme's, not a wrong rate";
  EXPECT_NEAR(coarse / fine, 2.0, 0.05) << "first order in dt";
}

// validate(ForceModel) calls the chosen law's own check (validateLaws): a model built in code
// with a negative or NaN eta_r is refused, as the reader refuses the key.
TEST(ViscousRolling, ValidateRefusesANegativeOrNonFiniteDamping) {
  ForceModel model;
  model.rolling = ViscousRolling{.damping = 2.0};
  EXPECT_NO_THROW(validate(model, 1));
  for (const double bad : {-1.0, std::nan("")}) {
    model.rolling = ViscousRolling{.damping = bad};
    EXPECT_THROW(validate(model, 1), InvalidArgument) << bad;
  }
}
