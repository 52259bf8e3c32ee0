// Issue 10, item 14: a numerical failure at t = 0 caused by an extreme field, charge or
// density (E = 1e300, qbar = -1e30, density 1e300) was blamed on "the contact about to form".
// The diagnosis tests the body forces and fields first and names the one no step can carry.
#include "electrodem/sim/diagnose.hpp"
#include "electrodem/sim/system.hpp"

#include <gtest/gtest.h>

#include <limits>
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
  EXPECT_TRUE(has(d.cause, "electric.E or the charges (charge.qbar")) << d.cause;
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
