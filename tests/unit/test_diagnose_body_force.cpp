// A numerical failure at t = 0 caused by an extreme field, charge or density (E = 1e300,
// qbar = -1e30, density 1e300) was blamed on "the contact about to form". The diagnosis
// tests the body forces and fields first and names the one no step can carry: a force
// independent of the speed before the drag an absurd speed gives, the field a particle is
// about to enter, and the forces of the last good state before those of the blown-up one.
#include "electrodem/sim/diagnose.hpp"
#include "electrodem/system/system.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

using namespace electrodem;

namespace {

/// Two spheres of radius 0.1 a gap of 0.05 apart, closing at 1 m/s (a contact about to form:
/// what the old diagnosis named), charged with q each.
System closingPair(ForceModel m, double q, double density = 2000.0) {
  SpeciesTable sp;
  Species s;
  s.density = density;
  sp.add(s);
  ParticleStore ps;
  ps.add({{0, 0, 0}, {0.5, 0, 0}, {}, 0.1, 0}, sp);
  ps.add({{0.25, 0, 0}, {-0.5, 0, 0}, {}, 0.1, 0}, sp);
  ps.setCharge(0, q);
  ps.setCharge(1, q);
  System sys(std::move(ps), sp, m);
  sys.refresh();
  return sys;
}

bool has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

} // namespace

TEST(DiagnoseBodyForce, AnExtremeElectricFieldIsTheCauseNotTheContact) {
  ForceModel m;
  m.gravity.g = {}; // none (the core default is the paper's -9.81 m/s^2)
  m.lorentz.electric = {1e300, 0, 0};
  const System sys = closingPair(m, 0.01);
  const Diagnosis d = diagnose(sys, FailureKind::Diverged);
  ASSERT_TRUE(d.bodyForce);
  EXPECT_EQ(d.bodyForce->source, BodyForce::Source::Electric);
  const double mass = sys.particles().mass(0);
  EXPECT_DOUBLE_EQ(d.bodyForce->acceleration, 0.01 * 1e300 / mass);
  EXPECT_TRUE(d.nextContact); // still found, no longer the cause
  EXPECT_TRUE(has(d.cause, "the electric field E = (1e+300, 0, 0) N/C on particle 0 (mass "))
      << d.cause;
  EXPECT_TRUE(has(d.cause, ", charge 0.01 C) gives an acceleration of ")) << d.cause;
  EXPECT_TRUE(has(d.cause, "within a step of 1e-14 s")) << d.cause;
  EXPECT_TRUE(has(d.cause, "electric.E, its map or the charges (charge.qbar")) << d.cause;
  EXPECT_FALSE(has(d.cause, "contact about to form")) << d.cause;
  EXPECT_TRUE(has(d.findings, "gives an acceleration of")) << d.findings;
}

TEST(DiagnoseBodyForce, AnExtremeChargeInAModestField) {
  ForceModel m;
  m.gravity.g = {}; // none (the core default is the paper's -9.81 m/s^2)
  m.lorentz.electric = {-100, 0, 0};
  const Diagnosis d = diagnose(closingPair(m, -1e30), FailureKind::StepFloor);
  ASSERT_TRUE(d.bodyForce);
  EXPECT_EQ(d.bodyForce->source, BodyForce::Source::Electric);
  EXPECT_TRUE(has(d.cause, "charge -1e+30 C")) << d.cause;
}

// Coulomb forces between charges of a few coulombs each (the paper's qbar = 100 per unit area
// gives such) are named, with what to change, not the contact about to form: at a step of
// 1e-6 s, 1.5e11 m/s^2 moves a sphere of radius 0.1 m by more than its radius.
TEST(DiagnoseBodyForce, ExtremeChargesUnderCoulombAreTheCause) {
  ForceModel m;
  m.gravity.g = {};
  m.coulomb.enabled = true;
  const System sys = closingPair(m, 3.0);
  const Diagnosis d = diagnose(sys, FailureKind::StepFloor, nullptr, 1e-6);
  ASSERT_TRUE(d.bodyForce);
  EXPECT_EQ(d.bodyForce->source, BodyForce::Source::Coulomb);
  // k q^2 / d^2 at d = 0.25 m: 1.29e12 N.
  const double k = 1.0 / (4.0 * std::numbers::pi * 8.8541878128e-12);
  EXPECT_NEAR(d.bodyForce->force, k * 9.0 / 0.0625, 1e-12 * k * 9.0 / 0.0625);
  EXPECT_TRUE(has(d.cause, "the Coulomb forces of the other charges (relative permittivity 1)"))
      << d.cause;
  EXPECT_TRUE(has(d.cause, "give physical charges, or coulomb.enabled = false")) << d.cause;
  // The same pair without the law: nothing extreme, the contact diagnosis as before.
  ForceModel off;
  off.gravity.g = {};
  EXPECT_FALSE(diagnose(closingPair(off, 3.0), FailureKind::StepFloor, nullptr, 1e-6).bodyForce);
}

TEST(DiagnoseBodyForce, AForceThatOverflowsIsNamedAsNotFinite) {
  // The near field of the paper's mass basis with a density of 1e300: alpha = abar m_i m_j
  // overflows. The state is finite, the kind NonFinite: the old sentence is kept in front.
  ForceModel m;
  m.nearField.enabled = true;
  m.nearField.cutoff = std::numeric_limits<double>::infinity(); // all pairs
  m.nearField.basis = NearFieldBasis::Mass;
  const Diagnosis d = diagnose(closingPair(m, 0.0, 1e300), FailureKind::NonFinite);
  ASSERT_TRUE(d.bodyForce);
  EXPECT_EQ(d.bodyForce->source, BodyForce::Source::NearField);
  EXPECT_TRUE(has(d.cause, "a force became NaN or infinite: the near field of particle 1 at a "
                           "centre distance of 0.25 m (measures s c = "))
      << d.cause;
  EXPECT_TRUE(has(d.cause, "gives a force that is not finite")) << d.cause;
  EXPECT_TRUE(has(d.cause, "the masses: the species' density")) << d.cause;
}

TEST(DiagnoseBodyForce, TheStepDecidesWhatIsTooMuch) {
  // 1e6 m/s^2 moves a particle of radius 0.1 by 1e-22 m in 1e-14 s (fine) but by 100 m in a
  // step of 0.01 s.
  ForceModel m;
  m.gravity.g = {-1e6, 0, 0};
  const System sys = closingPair(m, 0.0);
  EXPECT_FALSE(diagnose(sys, FailureKind::StepFloor).bodyForce);
  const Diagnosis d = diagnose(sys, FailureKind::StepFloor, nullptr, 0.01);
  ASSERT_TRUE(d.bodyForce);
  EXPECT_EQ(d.bodyForce->source, BodyForce::Source::Gravity);
  EXPECT_TRUE(has(d.cause, "gravity g = (-1e+06, 0, 0) m/s^2 on particle 0")) << d.cause;
  EXPECT_TRUE(has(d.cause, "(a dt^2 = 100 m)")) << d.cause;
}

TEST(DiagnoseBodyForce, OrdinaryFieldsLeaveTheContactDiagnosis) {
  // The paper's fields: gravity, E = 100 N/C, charges of 100 C/m^2: nothing a step of 1e-14 s
  // cannot carry, so the contact about to form is still the likely cause.
  ForceModel m;
  m.gravity.g = {-9.81, 0, 0};
  m.lorentz.electric = {-100, 0, 0};
  m.lorentz.magnetic = {0, 0, 1};
  const Diagnosis d =
      diagnose(closingPair(m, 100.0 * 4.0 * 3.14159 * 0.01), FailureKind::StepFloor);
  EXPECT_FALSE(d.bodyForce);
  EXPECT_TRUE(has(d.cause, "the contact about to form")) << d.cause;
}

/// One sphere of radius 0.1 at x with velocity v and charge q.
System oneSphere(const ForceModel& m, const Vec3& x, const Vec3& v, double q) {
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore ps;
  ps.add({x, v, {}, 0.1, 0}, sp);
  ps.setCharge(0, q);
  System sys(std::move(ps), sp, m);
  sys.refresh();
  return sys;
}

TEST(DiagnoseBodyForce, TheFieldNotTheDragItsSpeedGives) {
  // A charge of 1e28 C in 100 N/C (a = 1e30 / m) has driven the particle to 1e17 m/s, where
  // the quadratic drag (0.5 rho Cd pi r^2 v^2, about 1e31 N) exceeds the field's force: the
  // drag is the consequence, the field the cause.
  ForceModel m;
  m.gravity.g = {};
  m.lorentz.electric = {-100, 0, 0};
  const System sys = oneSphere(m, {}, {-1e17, 0, 0}, 1e28);
  ASSERT_GT(norm(m.drag.force(0.1, {-1e17, 0, 0})), 1e30); // the drag is the larger force
  const Diagnosis d = diagnose(sys, FailureKind::StepFloor);
  ASSERT_TRUE(d.bodyForce);
  EXPECT_EQ(d.bodyForce->source, BodyForce::Source::Electric);
  EXPECT_TRUE(has(d.cause, "charge 1e+28 C")) << d.cause;
  EXPECT_FALSE(has(d.cause, "gas drag")) << d.cause;
  // Without the charge, the drag is named (an extreme gas speed would be the cause).
  const Diagnosis alone = diagnose(oneSphere(m, {}, {-1e17, 0, 0}, 0.0), FailureKind::StepFloor);
  ASSERT_TRUE(alone.bodyForce);
  EXPECT_EQ(alone.bodyForce->source, BodyForce::Source::Drag);
}

TEST(DiagnoseBodyForce, AFieldTheParticleIsAboutToEnter) {
  // E = 1e300 acts where x < 0; the particle is at x = 0.01 (a failed step's trial positions
  // are undone): nothing acts on it now, the field is still the cause.
  ForceModel m;
  m.gravity.g = {};
  m.lorentz.electric = {-1e300, 0, 0};
  m.lorentz.setRegion(FieldRegion::belowX(0.0));
  const Diagnosis d = diagnose(oneSphere(m, {0.01, 0, 0}, {-1, 0, 0}, 0.5), FailureKind::StepFloor);
  ASSERT_TRUE(d.bodyForce);
  EXPECT_EQ(d.bodyForce->source, BodyForce::Source::Electric);
  EXPECT_TRUE(d.bodyForce->whereItActs);
  EXPECT_TRUE(has(d.cause, "the electric field where it acts (|E| up to 1e+300 N/C) on particle 0"))
      << d.cause;
  EXPECT_TRUE(
      has(d.cause, "charge 0.5 C, outside the field's region at (0.01, 0, 0) m) would give"))
      << d.cause;
  // A modest field in the region is no cause.
  m.lorentz.electric = {-100, 0, 0};
  EXPECT_FALSE(
      diagnose(oneSphere(m, {0.01, 0, 0}, {-1, 0, 0}, 0.5), FailureKind::StepFloor).bodyForce);
}

TEST(DiagnoseBodyForce, TheLastGoodStateRanksTheCause) {
  // The failed state: an uncharged particle at an absurd speed (its drag is all that shows).
  // The state the run went back to: the same particle at rest with its charge of 1e28 C in
  // 100 N/C: that is what the cause names, with the kept state's time.
  ForceModel m;
  m.gravity.g = {};
  m.lorentz.electric = {-100, 0, 0};
  Diagnosis d = diagnose(oneSphere(m, {}, {-1e17, 0, 0}, 0.0), FailureKind::StepFloor);
  ASSERT_TRUE(d.bodyForce);
  ASSERT_EQ(d.bodyForce->source, BodyForce::Source::Drag);
  const std::string findings = d.findings;
  rankAtLastGoodState(d, oneSphere(m, {}, {}, 1e28), 0.0);
  ASSERT_TRUE(d.bodyForce);
  EXPECT_EQ(d.bodyForce->source, BodyForce::Source::Electric);
  EXPECT_TRUE(d.bodyForceAtKept);
  EXPECT_TRUE(has(d.cause, "at the last good state (t = 0 s) the electric field E = (-100, 0, 0) "
                           "N/C on particle 0"))
      << d.cause;
  EXPECT_EQ(d.findings, findings); // what the failed state showed
  // A kept state where nothing is excessive leaves the diagnosis as it was.
  const std::string cause = d.cause;
  rankAtLastGoodState(d, oneSphere(m, {}, {}, 0.0), 0.0);
  EXPECT_EQ(d.cause, cause);
}
