// Charging and charge decay (docs/model.md §5, "Charging and charge decay") against their
// closed forms: Pauthenier's q(t) = q_s t / (t + tau), the condenser model's exponential
// approach to the contact-potential equilibrium with the total charge kept, the cap, and the
// decay q0 exp(-t / tau_r) on a grounded wall (and none off it). Each update is the exact
// solution of its rate law over the step, so the tolerances are round-off of a few operations
// per step accumulated over the steps, not a discretisation error.
#include "electrodem/sim/charging.hpp"

#include "electrodem/force/models/coulomb.hpp"
#include "electrodem/system/system.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace electrodem;

namespace {

constexpr double kPi = std::numbers::pi;

/// Particles at rest with no force at all (no contacts' forces matter: charging reads the
/// geometry only), a uniform E along x where it acts, walls as given.
System restingSystem(const std::vector<ParticleSpec>& specs, const SpeciesTable& sp,
                     const Vec3& e = {}, std::vector<Wall> walls = {}) {
  ParticleStore ps;
  for (const ParticleSpec& p : specs) ps.add(p, sp);
  ForceModel m;
  m.gravity.g = {};
  m.drag.model = DragModel::None;
  m.lorentz.electric = e;
  m.walls = std::move(walls);
  return System(std::move(ps), sp, m);
}

ParticleSpec at(const Vec3& r, double radius, double q = 0.0, std::uint32_t species = 0) {
  ParticleSpec p;
  p.position = r;
  p.radius = radius;
  p.charge = q;
  p.species = species;
  return p;
}

} // namespace

// From rest, q(t) = q_s t / (t + tau) exactly at every step end, whatever the step; a charge
// of the other sign is driven through zero to q_s (1/u grows by dt / tau from u0 > 1); a
// particle outside the corona keeps its charge; a charge at saturation takes no more.
TEST(Charging, PauthenierChargingFollowsItsClosedForm) {
  SpeciesTable sp;
  Species s;
  s.relativePermittivity = 4.0;
  sp.add(s);
  const double e = 5e5, a = 50e-6;
  ChargingModel m;
  m.field = true;
  m.ionDensity = 2e14;
  m.ionMobility = 2.2e-4;
  m.corona = FieldRegion::box({-1.0, -1.0, -1.0}, {1.0, 1.0, 1.0});
  const double qs = -pauthenierSaturation(4.0, a, e), tau = m.pauthenierTime();
  EXPECT_NEAR(qs, -4.0 * kPi * kVacuumPermittivity * 2.0 * a * a * e, 1e-15 * std::abs(qs));
  EXPECT_NEAR(tau, 4.0 * kVacuumPermittivity / (2e14 * 1.602176634e-19 * 2.2e-4), 1e-15 * tau);
  const double q0 = 0.5 * std::abs(qs); // the other sign than the ions
  System sys = restingSystem({at({0, 0, 0}, a), at({0.5, 0, 0}, a, q0), at({2.0, 0, 0}, a, 1e-15)},
                             sp, {e, 0.0, 0.0});
  for (const double dt : {0.013 * tau, 0.41 * tau}) {
    for (std::size_t i = 0; i < 2; ++i) sys.particles().setCharge(i, i == 0 ? 0.0 : q0);
    double t = 0.0;
    for (int k = 0; k < 200; ++k) {
      advanceCharges(m, sys, dt);
      t += dt;
      // Each step is 1/u += dt / tau: 200 roundings of a few operations each.
      const double fromRest = qs * t / (t + tau);
      EXPECT_NEAR(sys.particles().charge(0), fromRest, 1e-13 * std::abs(qs)) << "step " << k;
      const double u0 = 1.0 - q0 / qs; // 1.5
      const double other = qs * (1.0 - 1.0 / (1.0 / u0 + t / tau));
      EXPECT_NEAR(sys.particles().charge(1), other, 1e-13 * std::abs(qs)) << "step " << k;
    }
    EXPECT_EQ(sys.particles().charge(2), 1e-15); // outside the corona
  }
  sys.particles().setCharge(0, 1.2 * qs); // beyond saturation: no ion reaches it
  advanceCharges(m, sys, tau);
  EXPECT_EQ(sys.particles().charge(0), 1.2 * qs);
}

// Two touching spheres of work functions phi_a < phi_b: the potential difference
// D = (phi_j - phi_i) - (q_i/C_i - q_j/C_j) decays as exp(-g A (1/C_i + 1/C_j) t), the sum
// of the charges is kept to round-off at every step, and the one with the higher work
// function ends negative. A third sphere apart exchanges nothing.
TEST(Charging, ContactChargingRelaxesToTheContactPotentialAndKeepsTheTotal) {
  SpeciesTable sp;
  Species lo, hi;
  lo.name = "lo";
  lo.workFunction = 4.1;
  hi.name = "hi";
  hi.workFunction = 4.9;
  sp.add(lo);
  sp.add(hi);
  const double ri = 1e-4, rj = 2e-4, overlap = 2e-6;
  const double q0i = 3e-14, q0j = -1e-14;
  System sys = restingSystem({at({0, 0, 0}, ri, q0i, 0), at({ri + rj - overlap, 0, 0}, rj, q0j, 1),
                              at({0.01, 0, 0}, ri, 7e-15, 0)},
                             sp);
  ChargingModel m;
  m.contact = true;
  m.contactConductance = 1e3;
  m.maxSurfaceCharge = 1.0; // no cap here
  const double c = 4.0 * kPi * kVacuumPermittivity, invCi = 1.0 / (c * ri), invCj = 1.0 / (c * rj);
  // The contact area of the model's geometry (contact_geometry.hpp) for this overlap.
  const double d = ri + rj - overlap, li = (d * d + ri * ri - rj * rj) / (2.0 * d);
  const double area = kPi * (ri * ri - li * li);
  const double lambda = m.contactConductance * area * (invCi + invCj);
  const double total = q0i + q0j + 7e-15;
  const double d0 = (4.9 - 4.1) - (q0i * invCi - q0j * invCj);
  const double dt = 0.05 / lambda;
  for (int k = 1; k <= 100; ++k) {
    advanceCharges(m, sys, dt);
    const ParticleStore& s = sys.particles();
    const double sum = s.charge(0) + s.charge(1) + s.charge(2);
    EXPECT_NEAR(sum, total, 4.0 * k * 1e-16 * std::abs(q0i)) << "step " << k; // round-off
    const double drive = (4.9 - 4.1) - (s.charge(0) * invCi - s.charge(1) * invCj);
    // The area is the model's own (its formula, not this test's): 1e-9 relative.
    EXPECT_NEAR(drive, d0 * std::exp(-lambda * k * dt), 1e-9 * std::abs(d0)) << "step " << k;
    EXPECT_EQ(s.charge(2), 7e-15);
  }
  // From neutral, the equilibrium q_i/C_i - q_j/C_j = phi_j - phi_i with q_i = -q_j: the
  // higher work function (j) ends negative, q_i = (phi_j - phi_i) / (1/C_i + 1/C_j).
  sys.particles().setCharge(0, 0.0);
  sys.particles().setCharge(1, 0.0);
  for (int k = 0; k < 100; ++k) advanceCharges(m, sys, 1.0 / lambda); // e^-100: equilibrium
  const double eq = 0.8 / (invCi + invCj);
  EXPECT_NEAR(sys.particles().charge(0), eq, 1e-12 * eq);
  EXPECT_NEAR(sys.particles().charge(1), -eq, 1e-12 * eq);
}

// The cap: an exchange stops where the charge reaches sigma_max 4 pi a^2, and the total is
// still kept.
TEST(Charging, ContactChargingStopsAtTheCap) {
  SpeciesTable sp;
  Species lo, hi;
  lo.name = "lo";
  lo.workFunction = 0.0;
  hi.name = "hi";
  hi.workFunction = 5000.0; // an effective drive whose equilibrium (5.6e-12 C) is above the cap
  sp.add(lo);
  sp.add(hi);
  const double r = 1e-4;
  System sys = restingSystem({at({0, 0, 0}, r, 0.0, 0), at({2 * r - 1e-6, 0, 0}, r, 0.0, 1)}, sp);
  ChargingModel m;
  m.contact = true;
  m.contactConductance = 1e6;
  m.maxSurfaceCharge = 2.66e-5;
  const double cap = 2.66e-5 * 4.0 * kPi * r * r;
  for (int k = 0; k < 50; ++k) advanceCharges(m, sys, 1.0);
  EXPECT_NEAR(sys.particles().charge(0), cap, 1e-15 * cap);
  EXPECT_NEAR(sys.particles().charge(1), -cap, 1e-15 * cap);
  EXPECT_EQ(sys.particles().charge(0) + sys.particles().charge(1), 0.0);
}

// On a grounded wall q = q0 exp(-t / tau_r); the same particle on an ungrounded wall, or of an
// insulating species (tau_r = inf), keeps its charge.
TEST(Charging, AChargeDecaysOnAGroundedWallOnly) {
  SpeciesTable sp;
  Species conductor, insulator;
  conductor.name = "conductor";
  conductor.chargeRelaxationTime = 2e-6;
  insulator.name = "insulator";
  sp.add(conductor);
  sp.add(insulator);
  const double r = 1e-4, q0 = 5e-14;
  std::vector<Wall> walls{
      Wall{.plane = Plane{.point = {0, 0, 0}, .normal = {0, 0, 1}}, .grounded = true},
      Wall{.plane = Plane{.point = {0, 0, 1}, .normal = {0, 0, -1}}, .grounded = false}};
  System sys =
      restingSystem({at({0, 0, r - 1e-7}, r, q0, 0), at({0.01, 0, r - 1e-7}, r, q0, 1),
                     at({0.02, 0, 1.0 - r + 1e-7}, r, q0, 0), at({0.03, 0, 0.5}, r, q0, 0)},
                    sp, {}, walls);
  ChargingModel m; // no field, no contact charging: the walls' decay alone
  ASSERT_TRUE(chargesEvolve(m, sys));
  const double dt = 3e-7;
  for (int k = 1; k <= 40; ++k) {
    advanceCharges(m, sys, dt);
    EXPECT_NEAR(sys.particles().charge(0), q0 * std::exp(-k * dt / 2e-6), 1e-15 * k * q0);
  }
  EXPECT_EQ(sys.particles().charge(1), q0); // insulating
  EXPECT_EQ(sys.particles().charge(2), q0); // on the ungrounded wall
  EXPECT_EQ(sys.particles().charge(3), q0); // touching nothing
  // Without a grounded wall nothing evolves.
  walls[0].grounded = false;
  const System ungrounded = restingSystem({at({0, 0, 0.5}, r, q0, 0)}, sp, {}, walls);
  EXPECT_FALSE(chargesEvolve(m, ungrounded));
}

// Induction: on a grounded plane in the normal field E_n a conducting sphere's charge goes
// to (2 pi^3 / 3) eps0 a^2 E_n = 1.645 (4 pi eps0 a^2 E_n) as q_ind (1 - exp(-t / tau_r)),
// of E_n's sign (a field pointing into the domain charges it positive); off the wall it keeps
// what it took. The lift-off field of the closed forms for Sayyah et al.'s 500 um alumina
// spheres (rho 3950 kg/m^3) is 5.2 kV/cm.
TEST(Charging, InductionOnAGroundedPlaneGivesTheLebedevSkalskayaCharge) {
  SpeciesTable sp;
  Species conductor;
  conductor.chargeRelaxationTime = 1e-3;
  sp.add(conductor);
  const double a = 250e-6, e = 4e5, tau = 1e-3;
  const std::vector<Wall> walls{
      Wall{.plane = Plane{.point = {0, 0, 0}, .normal = {1, 0, 0}}, .grounded = true}};
  System sys = restingSystem({at({a - 1e-8, 0, 0}, a), at({0.01, 0, 0}, a)}, sp, {e, 0, 0}, walls);
  ChargingModel m;
  m.induction = true;
  const double qInd = 2.0 * kPi * kPi * kPi / 3.0 * kVacuumPermittivity * a * a * e;
  EXPECT_NEAR(qInd / (4.0 * kPi * kVacuumPermittivity * a * a * e), 1.6449, 1e-4); // pi^2 / 6
  const double dt = 1e-4;
  for (int k = 1; k <= 100; ++k) {
    advanceCharges(m, sys, dt);
    EXPECT_NEAR(sys.particles().charge(0), qInd * -std::expm1(-k * dt / tau), 1e-14 * k * qInd);
  }
  EXPECT_EQ(sys.particles().charge(1), 0.0);
  // The other field direction: the charge of the other sign.
  System reversed = restingSystem({at({a - 1e-8, 0, 0}, a)}, sp, {-e, 0, 0}, walls);
  for (int k = 0; k < 100; ++k) advanceCharges(m, reversed, dt);
  EXPECT_NEAR(reversed.particles().charge(0), -qInd * -std::expm1(-100 * dt / tau), 1e-12 * qInd);
  // Sayyah et al.'s spheres: the closed forms' lift-off field.
  const double weight = 3950.0 * 4.0 / 3.0 * kPi * a * a * a * 9.81;
  EXPECT_NEAR(liftOffField(a, weight), 5.17e5, 0.01e5);
}
