// Physics test: a charged particle gyrating in a uniform B field under velocity Verlet
// (docs/model.md §5, "Velocity Verlet and B"). With a Boris step of dt/2 in each half kick
// the speed is kept to round-off, the velocity turns by 4 atan(omega dt / 4) per step, and
// the E x B drift is exact; with q v x B among the other forces (MagneticPush::InForce) the speed
// grows by sqrt(1 + (omega dt)^2) per step, as explicit Euler on the gyration does.
#include "electrodem/force/models/lorentz.hpp"
#include "electrodem/integrate/velocity_verlet.hpp"
#include "electrodem/system/system.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <limits>

using namespace electrodem;

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

// One sphere (R = 0.05 m, 2000 kg/m^3: m = 1.047 kg) with charge q at the origin, no gravity,
// no drag, no walls, in the uniform fields E and B (B only where `bRegion` says).
System gyrating(const Vec3& v0, double q, const Vec3& e, const Vec3& b,
                FieldRegion bRegion = FieldRegion::everywhere()) {
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore ps;
  ParticleSpec p;
  p.velocity = v0;
  p.radius = 0.05;
  p.charge = q;
  ps.add(p, sp);
  ForceModel m;
  m.gravity.g = {};
  m.drag.model = DragModel::None;
  m.lorentz.electric = e;
  m.lorentz.magnetic = b;
  m.lorentz.setRegions(FieldRegion::everywhere(), bRegion);
  return System(std::move(ps), sp, m);
}

double perpSpeed(const Vec3& v) {
  return std::hypot(v.x, v.y);
}

// B along z, omega dt = 0.2: about 31 steps per turn.
constexpr double kB = 0.2, kQ = 1.0;
double omegaOf(const System& sys) {
  return kQ * kB / sys.particles().mass(0);
}

} // namespace

// The rotation alone: |v| kept, the angle 2 atan(|omega| dt / 2) about omega (negative sense:
// dv/dt = v x omega), the parallel component untouched, and no field no change, bit for bit.
TEST(MagneticGyration, BorisRotationTurnsByTheCayleyAngle) {
  const Vec3 v{1.0, 0.25, -0.5}, omega{0.0, 0.0, 3.0};
  const double dt = 0.1;
  const Vec3 w = borisRotation(v, omega, dt);
  const double theta = 2.0 * std::atan(0.5 * norm(omega) * dt);
  // A rotation by -theta about z.
  const Vec3 expected{v.x * std::cos(theta) + v.y * std::sin(theta),
                      -v.x * std::sin(theta) + v.y * std::cos(theta), v.z};
  // About 20 roundings of numbers of order |v| each: 1e-15 relative is round-off.
  EXPECT_LT(norm(w - expected), 1e-15 * norm(v) * 10);
  EXPECT_NEAR(norm(w), norm(v), 8 * kEps * norm(v));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(w.z), std::bit_cast<std::uint64_t>(v.z));
  const Vec3 same = borisRotation(v, Vec3{}, dt);
  EXPECT_EQ(std::bit_cast<std::uint64_t>(same.x), std::bit_cast<std::uint64_t>(v.x));
}

// 2000 steps at omega dt = 0.2 (65 turns): the speed stays |v0| to round-off (each step's
// rotation rounds a few ulps, so at most N x 20 eps), the parallel velocity bit for bit, and
// the perpendicular velocity is v0's turned by N x 4 atan(omega dt / 4) (two rotations of
// dt/2 per step).
TEST(MagneticGyration, BorisKeepsTheSpeedAndTurnsAtItsPhase) {
  const Vec3 v0{1.0, 0.0, 0.3};
  System sys = gyrating(v0, kQ, {}, {0.0, 0.0, kB});
  const double omega = omegaOf(sys), dt = 0.2 / omega;
  VelocityVerlet verlet(dt);
  constexpr int kSteps = 2000;
  for (int k = 0; k < kSteps; ++k) verlet.step(sys, 1e300);
  const Vec3 v = sys.particles().velocity(0);
  EXPECT_NEAR(norm(v), norm(v0), kSteps * 20 * kEps * norm(v0));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(v.z), std::bit_cast<std::uint64_t>(v0.z));
  const double angle = kSteps * 4.0 * std::atan(0.05);
  const Vec3 expected{v0.x * std::cos(angle), -v0.x * std::sin(angle), v0.z};
  // The phase accumulates one rounding of the angle per step: N x 20 eps again.
  EXPECT_LT(norm(v - expected), kSteps * 20 * kEps * norm(v0));
}

// The defect the rotation mends, measured: with q v x B among the forces, the half-step
// speed grows by sqrt(1 + (omega dt)^2) per step, so |v_perp| after N steps is
// (1 + (omega dt)^2)^((N - 1) / 2) times its value after the first (x 2.1 after 38 steps).
TEST(MagneticGyration, TheMagneticForceAtTheHalfStepVelocityGrowsTheSpeed) {
  const Vec3 v0{1.0, 0.0, 0.3};
  System sys = gyrating(v0, kQ, {}, {0.0, 0.0, kB});
  const double omega = omegaOf(sys), dt = 0.2 / omega;
  VelocityVerlet verlet(dt, MagneticPush::InForce);
  verlet.step(sys, 1e300);
  const double first = perpSpeed(sys.particles().velocity(0));
  constexpr int kSteps = 38;
  for (int k = 1; k < kSteps; ++k) verlet.step(sys, 1e300);
  const double growth = perpSpeed(sys.particles().velocity(0)) / first;
  EXPECT_NEAR(growth, std::pow(1.04, 0.5 * (kSteps - 1)), 1e-12 * growth);
  EXPECT_GT(growth, 2.0);
}

// E perpendicular to B: the E x B drift v_d = E x B / B^2 is a fixed point of each Boris
// half step (v' = R (v + h a / 2) + h a / 2 with R the Cayley rotation: (I - R) v_d = (I + R)
// h a / 2 is q E + q v_d x B = 0), and v' - v_d = R (v - v_d), so |v - v_d| is kept to
// round-off from any start.
TEST(MagneticGyration, TheExBDriftIsExact) {
  const Vec3 b{0.0, 0.0, kB}, e{0.0, 0.05, 0.0};
  const Vec3 drift = (1.0 / dot(b, b)) * cross(e, b); // (0.25, 0, 0) m/s
  {
    System sys = gyrating(drift, kQ, e, b);
    const double dt = 0.2 / omegaOf(sys);
    VelocityVerlet verlet(dt);
    for (int k = 0; k < 500; ++k) verlet.step(sys, 1e300);
    EXPECT_LT(norm(sys.particles().velocity(0) - drift), 500 * 20 * kEps * norm(drift));
    const Vec3 x = sys.particles().position(0), expected = sys.time() * drift;
    EXPECT_LT(norm(x - expected), 500 * 20 * kEps * norm(expected));
  }
  const Vec3 v0{0.0, -0.7, 0.1};
  System sys = gyrating(v0, kQ, e, b);
  const double dt = 0.2 / omegaOf(sys);
  VelocityVerlet verlet(dt);
  for (int k = 0; k < 2000; ++k) verlet.step(sys, 1e300);
  EXPECT_NEAR(norm(sys.particles().velocity(0) - drift), norm(v0 - drift),
              2000 * 20 * kEps * norm(v0 - drift));
}

// B restricted to a half-space the particle never enters: no rotation, the straight line of
// a free particle, bit for bit (the rotation is skipped where B does not act).
TEST(MagneticGyration, NoRotationOutsideTheFieldsRegion) {
  const Vec3 v0{0.3, -0.2, 0.1};
  System sys = gyrating(v0, kQ, {}, {0.0, 0.0, kB}, FieldRegion::belowX(-1.0));
  VelocityVerlet verlet(0.5);
  for (int k = 0; k < 100; ++k) verlet.step(sys, 1e300);
  const Vec3 v = sys.particles().velocity(0);
  EXPECT_EQ(std::bit_cast<std::uint64_t>(v.x), std::bit_cast<std::uint64_t>(v0.x));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(v.y), std::bit_cast<std::uint64_t>(v0.y));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(v.z), std::bit_cast<std::uint64_t>(v0.z));
}
