// The LAMMPS-equivalent granular laws (bench/compare_lammps.sh): Hertz with material moduli,
// Tsuji damping, Mindlin tangential spring, as LAMMPS' `pair_style granular` with
// `hertz/material E e nu damping tsuji tangential mindlin NULL 1.0 mu` (pair_granular.cpp,
// 29 Sep 2021). Hand values against the formulas, then two small simulations.
#include "electrodem/force/contact_kernel.hpp"
#include "electrodem/integrate/velocity_verlet.hpp"
#include "electrodem/io/scenario.hpp"
#include "electrodem/sim/run.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

using namespace electrodem;

namespace {

constexpr double kRel = 1e-13; // a few dozen flops of round-off on O(1) inputs
constexpr double kE = 5e10, kNu = 0.3;

Species material(double e) {
  Species s;
  s.youngs = kE;
  s.poisson = kNu;
  s.restitution = e;
  s.muS = 0.4;
  s.muD = 0.4;
  return s;
}

double alphaHand(double e) { // Horner form of LAMMPS' expanded polynomial
  return 1.2728 +
         e * (-4.2783 + e * (11.087 + e * (-22.348 + e * (27.467 + e * (-18.022 + e * 4.8218)))));
}

} // namespace

TEST(LammpsGranular, TsujiAlphaPolynomial) {
  for (double e : {0.1, 0.3, 0.5, 0.7, 0.9, 1.0})
    EXPECT_NEAR(tsujiAlpha(e), alphaHand(e), 1e-13) << e;
  // e = 0.5 by hand: 1.2728 - 2.13915 + 2.77175 - 2.7935 + 1.7166875 - 0.5631875 + 0.075340625.
  EXPECT_NEAR(tsujiAlpha(0.5), 0.340740625, 1e-12);
  EXPECT_LT(std::abs(tsujiAlpha(1.0)), 1e-3); // nearly undamped at e = 1
}

TEST(LammpsGranular, EffectiveModuliOfIdenticalMaterials) {
  // LAMMPS mix_stiffnessE: 1/E* = 2 (1-nu^2)/E; mix_stiffnessG: 1/G* = 4 (2-nu)(1+nu)/E.
  const PairParams p = SpeciesTable::combine(material(0.5), material(0.7));
  EXPECT_NEAR(p.youngsStar, kE / (2.0 * (1.0 - kNu * kNu)), kRel * kE);
  EXPECT_NEAR(p.shearStar, kE / (4.0 * (2.0 - kNu) * (1.0 + kNu)), kRel * kE);
  EXPECT_DOUBLE_EQ(p.restitution, 0.6);
  EXPECT_DOUBLE_EQ(p.tsujiAlpha, tsujiAlpha(0.6));
  // An explicit pair keeps its restitution and gets alpha re-derived from it.
  SpeciesTable t;
  t.add(material(0.5));
  PairParams o = t.pair(0, 0);
  o.restitution = 0.9;
  o.tsujiAlpha = 0.0;
  t.setPair(0, 0, o);
  EXPECT_DOUBLE_EQ(t.pair(0, 0).tsujiAlpha, tsujiAlpha(0.9));
}

TEST(LammpsGranular, TsujiDissipationForce) {
  const DissipationLaw d{DissipationMode::Tsuji};
  const Vec3 n{0.0, 0.0, 1.0};
  const Vec3 dv{0.3, -0.2, -2.0}; // approaching: dv.n < 0
  const double eta = tsujiDampingCoefficient(0.34, 0.5, 1e8);
  EXPECT_NEAR(eta, 0.34 * std::sqrt(0.5e8), kRel * eta);
  const Vec3 f = d.force(dv, dv, n, 0.01, 123.0, eta);
  EXPECT_NEAR(f.z, -2.0 * eta, kRel * 2.0 * eta); // normal only, pushes i away from j
  EXPECT_EQ(f.x, 0.0);
  EXPECT_EQ(f.y, 0.0);
  EXPECT_FALSE(d.producesMoment());
  EXPECT_EQ(d.normalCoefficient(0.01, 123.0, eta), eta);
}

namespace {

struct KernelCase {
  PairParams p;
  ContactGeometry g;
  ContactInput in;
  double rStar, mEff, delta, a, kn, etaN, fne;
};

// Two spheres R = 0.05 and 0.2 along z, overlap 1e-3, with masses of rho = 2000 and 5000.
KernelCase kernelCase(const Vec3& vi, const Vec3& vj) {
  KernelCase k;
  k.p = SpeciesTable::combine(material(0.5), material(0.5));
  const double ri = 0.05, rj = 0.2;
  k.delta = 1e-3;
  k.g = pairGeometry({0, 0, 0}, ri, {0, 0, ri + rj - k.delta}, rj);
  const double mi = 2000.0 * 4.0 / 3.0 * std::numbers::pi * ri * ri * ri;
  const double mj = 5000.0 * 4.0 / 3.0 * std::numbers::pi * rj * rj * rj;
  k.rStar = ri * rj / (ri + rj);
  k.mEff = mi * mj / (mi + mj);
  k.in.vi = vi;
  k.in.vj = vj;
  k.in.rStar = k.rStar;
  k.in.mEff = k.mEff;
  k.in.ri = ri;
  k.in.rj = rj;
  k.in.dt = 1e-5;
  k.in.at = EvalPoint::Trial;
  k.a = std::sqrt(k.rStar * k.delta);
  k.kn = 4.0 / 3.0 * k.p.youngsStar * k.a; // LAMMPS knfac
  k.fne = k.kn * k.delta;
  k.etaN = tsujiAlpha(0.5) * std::sqrt(k.mEff * k.kn);
  return k;
}

} // namespace

// Normal: F = (4/3) E* a delta - eta_n vn with eta_n = alpha sqrt(m_eff (4/3) E* a); tangential
// first step: xi = dt dv_t, F_t = 8 G* a xi + eta_n dv_t (under the Coulomb cap).
TEST(LammpsGranular, KernelMatchesHandFormulasInStick) {
  const DissipationLaw d{DissipationMode::Tsuji};
  const BondLaw bond{}; // no history -> no bond force
  const MindlinFriction mindlin{};
  // i moves towards j at 0.1 m/s and slides at 1e-3 m/s in x: far below the cap.
  KernelCase k = kernelCase({1e-3, 0.0, 0.1}, {});
  const ContactOutput c = contactForce(HertzLaw{}, mindlin, d, bond, k.g, k.p, nullptr, k.in);
  const double vn = -0.1; // dv.n (j minus i, along n = +z)
  const double fnTot = k.fne - k.etaN * vn;
  EXPECT_NEAR(c.force.z, -fnTot, kRel * fnTot);
  const double dvt = -1e-3;
  const double kt = 8.0 * k.p.shearStar * k.a;
  const double ft = kt * k.in.dt * dvt + k.etaN * dvt;
  ASSERT_LT(std::abs(ft), 0.4 * fnTot);
  EXPECT_NEAR(c.force.x, ft, kRel * std::abs(ft));
  EXPECT_NEAR(c.spring.x, k.in.dt * dvt, kRel * k.in.dt * 1e-3);
  EXPECT_EQ(c.force.y, 0.0);
  // The moments with LAMMPS' levers R - delta/2 (not the contact-plane ones): (L n) x F_t.
  const double li = 0.05 - 0.5 * k.delta, lj = 0.2 - 0.5 * k.delta;
  EXPECT_NEAR(c.momentI.y, li * ft, kRel * std::abs(li * ft));
  EXPECT_NEAR(c.momentJ.y, lj * ft, kRel * std::abs(lj * ft));
}

// The contact-point velocity uses the radii: spins w_i = (0, 10, 0), w_j = (0, -4, 0) about y
// with n = +z give dv_t = -(R_i w_i + R_j w_j) x n... in x: -(0.05*10 + 0.2*(-4)) = +0.3, and
// at a wall the lever is R (LAMMPS fix wall/gran).
TEST(LammpsGranular, KernelUsesLammpsLeverArms) {
  const DissipationLaw d{DissipationMode::Tsuji};
  const BondLaw bond{};
  KernelCase k = kernelCase({}, {});
  k.in.wi = {0.0, 10.0, 0.0};
  k.in.wj = {0.0, -4.0, 0.0};
  k.in.ri = 0.05;
  k.in.rj = 0.2;
  const ContactOutput c =
      contactForce(HertzLaw{}, MindlinFriction{}, d, bond, k.g, k.p, nullptr, k.in);
  // v^c_i = w_i x (R_i n) = (10 R_i, 0, 0)... (0,10,0) x (0,0,0.05) = (0.5, 0, 0);
  // v^c_j = w_j x (-R_j n) = (0,-4,0) x (0,0,-0.2) = (0.8, 0, 0); dv_t = 0.3 in x.
  EXPECT_NEAR(c.spring.x, 0.3 * k.in.dt, 1e-18);
  // Wall: partner at rest, lever R_i for both the velocity and the moment.
  ContactInput w = k.in;
  w.wj = {};
  w.wall = true;
  w.rj = 0.0;
  const ContactGeometry gw =
      planeGeometry({0, 0, 0}, 0.05, Plane{.point = {0, 0, 0.05 - k.delta}, .normal = {0, 0, -1}});
  const ContactOutput cw =
      contactForce(HertzLaw{}, MindlinFriction{}, d, bond, gw, k.p, nullptr, w);
  EXPECT_NEAR(cw.spring.x, -0.5 * k.in.dt, 1e-18);
  EXPECT_NEAR(cw.momentI.y, 0.05 * cw.force.x, 1e-12 * std::abs(0.05 * cw.force.x));
}

TEST(LammpsGranular, KernelCoulombCapUsesTotalNormalForce) {
  const DissipationLaw d{DissipationMode::Tsuji};
  const BondLaw bond{};
  const MindlinFriction mindlin{};
  KernelCase k = kernelCase({50.0, 0.0, 0.1}, {}); // fast sliding: capped
  const ContactOutput c = contactForce(HertzLaw{}, mindlin, d, bond, k.g, k.p, nullptr, k.in);
  const double fnTot = k.fne + k.etaN * 0.1;
  EXPECT_NEAR(c.force.x, -0.4 * fnTot, kRel * fnTot); // mu |Fne + Fdamp|, opposing the slip
  // LAMMPS: history = -(Fscrit fs/|fs| + eta_t vtr) / k_t; here xi = (F - eta_t dv_t) / k_t.
  const double kt = 8.0 * k.p.shearStar * k.a;
  ASSERT_GT(std::abs(kt * 50.0 * k.in.dt + k.etaN * 50.0), 0.4 * fnTot) << "must be capped";
  EXPECT_NEAR(c.spring.x, (-0.4 * fnTot - k.etaN * -50.0) / kt, 1e-12 * std::abs(c.spring.x));
}

TEST(LammpsGranular, MindlinRotatesSpringIntoTangentPlaneKeepingLength) {
  FrictionInput in{};
  in.n = {0.0, 0.0, 1.0};
  in.spring = {3e-6, 0.0, 4e-6}; // length 5e-6, partly normal (the contact rotated)
  in.at = EvalPoint::Start;      // no increment
  in.muS = 0.4;
  in.fnTotal = 1e6;
  in.contactRadius = 1e-3;
  in.shearStar = 1e10;
  const FrictionOutput o = MindlinFriction{}.force(in);
  EXPECT_NEAR(o.spring.x, 5e-6, 1e-20);
  EXPECT_EQ(o.spring.z, 0.0);
  EXPECT_NEAR(o.force.x, 8.0 * 1e10 * 1e-3 * 5e-6, 1e-9);
}

// A tangential spring history at fixed overlap: constant sliding speed v loads the spring
// linearly, F(n) = k_t n dt v + eta v, until the Coulomb cap mu |F_n| holds it; reversing v then
// drops F at once by 2 eta v and unloads it with the same slope k_t dt v per step.
TEST(LammpsGranular, TangentialSpringLoadsCapsAndUnloads) {
  MindlinFriction law;
  FrictionInput in{};
  in.n = {0.0, 0.0, 1.0};
  in.dt = 1e-5;
  in.muS = 0.4;
  in.fnTotal = 100.0;
  in.contactRadius = 1e-3;
  in.shearStar = 1e9; // k_t = 8e6 N/m
  in.etaN = 50.0;
  in.at = EvalPoint::Trial;
  const double v = 0.01, kt = 8e6, cap = 40.0;
  in.dvt = {v, 0.0, 0.0};
  int n = 0;
  double f = 0.0;
  for (n = 1; n <= 2000; ++n) {
    const FrictionOutput o = law.force(in);
    in.spring = o.spring;
    f = o.force.x;
    const double expected = std::min(kt * n * in.dt * v + in.etaN * v, cap);
    ASSERT_NEAR(f, expected, 1e-9 * cap) << "step " << n;
    if (n > 600) break;
  }
  EXPECT_DOUBLE_EQ(f, cap);
  in.dvt = {-v, 0.0, 0.0};
  for (int m = 1; m <= 10; ++m) {
    const FrictionOutput o = law.force(in);
    in.spring = o.spring;
    EXPECT_NEAR(o.force.x, cap - 2.0 * in.etaN * v - kt * m * in.dt * v, 1e-9 * cap) << m;
  }
}

namespace {

/// Head-on collision of two equal spheres (R = 0.05, rho = 2000, E = 5e10, nu = 0.3) at
/// relative speed vRel with Hertz + Tsuji(e) + Mindlin, velocity Verlet; returns the measured
/// restitution (separation over approach speed).
double measuredRestitution(double e, double vRel, double dt) {
  SpeciesTable sp;
  sp.add(material(e));
  ParticleStore ps;
  ParticleSpec a;
  a.radius = 0.05;
  a.position = {-0.0501, 0.0, 0.0};
  a.velocity = {0.5 * vRel, 0.0, 0.0};
  ParticleSpec b = a;
  b.position = {0.0501, 0.0, 0.0};
  b.velocity = {-0.5 * vRel, 0.0, 0.0};
  ps.add(a, sp);
  ps.add(b, sp);
  ForceModel m;
  m.normal = HertzLaw{};
  m.dissipation.mode = DissipationMode::Tsuji;
  m.friction = MindlinFriction{};
  m.drag.model = DragModel::None;
  m.bond.enabled = false;
  m.gravity.g = {};
  System sys(std::move(ps), sp, m);
  VelocityVerlet vv(dt);
  const double tEnd = 0.0002 / vRel + 2e-3; // approach over the gap, then contact (< 1 ms)
  advanceTo(sys, vv, tEnd);
  const auto& p = sys.particles();
  EXPECT_GT(p.position(1).x - p.position(0).x, 0.1) << "separated";
  return (p.velocity(1).x - p.velocity(0).x) / vRel;
}

} // namespace

namespace {

/// The restitution of the scale-free Hertz-Tsuji oscillator x'' = -x^(3/2) - alpha x^(1/4) x'
/// (m_eff = k = 1; e depends on alpha alone), by RK4 with 40000 steps per contact.
double exactRestitution(double alpha) {
  auto acc = [alpha](double x, double v) {
    return x > 0.0 ? -x * std::sqrt(x) - alpha * std::sqrt(std::sqrt(x)) * v : 0.0;
  };
  double x = 0.0, v = 1.0;
  const double h = 1e-4;
  for (int n = 0; n < 10000000; ++n) {
    const double k1x = v, k1v = acc(x, v);
    const double k2x = v + 0.5 * h * k1v, k2v = acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
    const double k3x = v + 0.5 * h * k2v, k3v = acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
    const double k4x = v + h * k3v, k4v = acc(x + h * k3x, v + h * k3v);
    x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
    v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    if (x <= 0.0) return -v;
  }
  return std::nan("");
}

} // namespace

// What LAMMPS' `damping tsuji` really gives. Its alpha(e) is a polynomial fit, but the fit
// belongs to the damping alpha sqrt(2 m_eff k_n): with LAMMPS' alpha sqrt(m_eff k_n) the
// measured restitution is higher (e = 0.5 -> 0.616). This test pins all three facts:
//  1. electrodem's collision (velocity Verlet, dt = 1e-6, ~270 steps per contact) gives the
//     restitution of the exact oscillator for alpha(e) to 1e-3 (integration error ~1e-4);
//  2. it equals LAMMPS 29 Sep 2021 on the same collision (two R = 0.05 spheres, rho = 2000,
//     E = 5e10, nu = 0.3, e = 0.5, 0.25 m/s each, dt = 1e-6, `lmp`: separation velocity
//     0.154002321 each, e = 0.616009284) to 1e-6: same model, same integrator;
//  3. the fit reproduces e to 2e-3 once alpha is scaled by sqrt(2) (Tsuji's fit quality);
// and e does not depend on the impact speed (a property of the Tsuji damping) beyond 2e-3.
TEST(LammpsGranular, HeadOnTsujiCollisionGivesLammpsRestitution) {
  for (double e : {0.3, 0.5, 0.7, 0.9}) {
    const double e1 = measuredRestitution(e, 0.5, 1e-6);
    const double e2 = measuredRestitution(e, 5.0, 1e-6);
    const double exact = exactRestitution(tsujiAlpha(e));
    EXPECT_NEAR(e1, exact, 1e-3) << "e = " << e;
    EXPECT_NEAR(e2, e1, 2e-3) << "e = " << e << ": speed independence";
    EXPECT_NEAR(exactRestitution(std::sqrt(2.0) * tsujiAlpha(e)), e, 2e-3) << "e = " << e;
    std::printf("Tsuji e = %.2f: measured %.6f (v = 0.5 m/s), %.6f (v = 5 m/s), exact %.6f\n", e,
                e1, e2, exact);
  }
  EXPECT_NEAR(measuredRestitution(0.5, 0.5, 1e-6), 0.616009284, 1e-6) << "LAMMPS' value";
}

// A sphere sliding on a wall under gravity with the Mindlin friction: the Coulomb phase ends
// in rolling without slip at v = (5/7) v0, omega R = v (a rigid-body result: the friction
// impulse changes v and omega R in the ratio 1 : 5/2 whatever the force history). The spring
// then holds the contact point at rest and is damped by eta_t; no rolling resistance is
// modelled, so the rolling speed must hold to round-off: 1e-9 relative after 0.25 s (LAMMPS
// gives 0.71428571428571419 for v0 = 1 in bench's single-particle check).
TEST(LammpsGranular, SlidingSphereEndsRollingAtFiveSevenths) {
  SpeciesTable sp;
  sp.add(material(0.5));
  const double R = 0.05, g = 9.81;
  const double m = 2000.0 * (4.0 / 3.0) * std::numbers::pi * R * R * R;
  const double eStar = sp.pair(0, 0).youngsStar;
  const double delta = std::pow(m * g / (4.0 / 3.0 * eStar * std::sqrt(R)), 2.0 / 3.0);
  ParticleStore ps;
  ParticleSpec a;
  a.radius = R;
  a.position = {-2.0 + R - delta, 0.0, 0.0};
  a.velocity = {0.0, 1.0, 0.0};
  ps.add(a, sp);
  ForceModel mdl;
  mdl.normal = HertzLaw{};
  mdl.dissipation.mode = DissipationMode::Tsuji;
  mdl.friction = MindlinFriction{};
  mdl.drag.model = DragModel::None;
  mdl.bond.enabled = false;
  mdl.gravity.g = {-g, 0.0, 0.0};
  mdl.walls.push_back(Wall{.plane = Plane{.point = {-2.0, 0.0, 0.0}, .normal = {1.0, 0.0, 0.0}},
                           .species = 0,
                           .temperature = 300.0});
  System sys(std::move(ps), sp, mdl);
  VelocityVerlet vv(1e-5);
  advanceTo(sys, vv, 0.25); // the slip phase lasts (2/7) v0 / (mu g) = 0.073 s
  const auto& p = sys.particles();
  EXPECT_NEAR(p.velocity(0).y, 5.0 / 7.0, 1e-9);
  EXPECT_NEAR(p.angularVelocity(0).z * R, 5.0 / 7.0, 1e-9); // contact point at rest
  EXPECT_NEAR(p.velocity(0).x, 0.0, 1e-9);
}

// ---------------------------------------------------------------- scenario keys

namespace {

const std::string kLammpsScenario = R"(
[scenario]
name = "t"
duration = 0.01

[[species]]
name = "a"
youngs = 5e10
restitution = 0.7

[[species]]
name = "w"

[[species_pairs]]
between = ["a", "w"]
shear_star = 2e9
restitution = 0.25

[[particles.inline]]
position = [0.0, 0.0, 0.0]
radius = 0.1
species = "a"

[contact]
normal = "hertz"
dissipation = "tsuji"
friction = "mindlin"
mindlin_damping = 0.5
)";

std::string scenarioError(const std::string& text, std::vector<std::string> overrides = {}) {
  try {
    io::parseScenario(text, "in.toml", overrides);
  } catch (const io::ScenarioError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no ScenarioError";
  return {};
}

std::string benchScenario(const char* name) {
  const auto path =
      std::filesystem::path(__FILE__).parent_path() / ".." / ".." / "bench" / "scenarios" / name;
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

} // namespace

TEST(LammpsGranular, ScenarioKeysParseAndRoundTrip) {
  const io::Scenario s = io::parseScenario(kLammpsScenario, "in.toml");
  EXPECT_DOUBLE_EQ(s.species[0].restitution, 0.7);
  EXPECT_DOUBLE_EQ(s.species[1].restitution, 0.5); // default
  ASSERT_EQ(s.speciesPairs.size(), 1u);
  EXPECT_DOUBLE_EQ(s.speciesPairs[0].params.shearStar, 2e9);
  EXPECT_DOUBLE_EQ(s.speciesPairs[0].params.restitution, 0.25);
  EXPECT_EQ(s.model.dissipation.mode, DissipationMode::Tsuji);
  ASSERT_TRUE(std::holds_alternative<MindlinFriction>(s.model.friction));
  EXPECT_DOUBLE_EQ(std::get<MindlinFriction>(s.model.friction).dampingRatio, 0.5);
  const std::string once = io::resolvedToml(s);
  EXPECT_NE(once.find("mindlin_damping = 0.5"), std::string::npos) << once;
  EXPECT_NE(once.find("shear_star = 2e+09"), std::string::npos) << once;
  EXPECT_EQ(io::resolvedToml(io::parseScenario(once, "resolved.toml")), once);
  // The shipped bench scenarios round-trip too.
  for (const char* f : {"lammps_deposition.toml", "lammps_deposition_pack.toml"}) {
    const std::string text = benchScenario(f);
    ASSERT_FALSE(text.empty()) << f;
    const std::string r = io::resolvedToml(io::parseScenario(text, f));
    EXPECT_EQ(io::resolvedToml(io::parseScenario(r, "resolved.toml")), r) << f;
  }
}

TEST(LammpsGranular, ScenarioKeysAreValidated) {
  const std::string e1 = scenarioError(kLammpsScenario, {"species[0].restitution=1.5"});
  EXPECT_NE(e1.find("restitution"), std::string::npos) << e1;
  EXPECT_NE(e1.find("(0, 1]"), std::string::npos) << e1;
  const std::string e2 = scenarioError(kLammpsScenario, {"species_pairs[0].restitution=2.0"});
  EXPECT_NE(e2.find("restitution"), std::string::npos) << e2;
  const std::string e3 = scenarioError(kLammpsScenario, {"contact.mindlin_damping=-1"});
  EXPECT_NE(e3.find("mindlin_damping"), std::string::npos) << e3;
  // mindlin_damping does not apply to other friction laws: an unknown key there, or, when
  // --set switched the law, dropped with a warning naming it.
  const std::string e4 =
      scenarioError(kLammpsScenario, {"contact.friction=stick_slip", "contact.mindlin_damping=1"});
  EXPECT_NE(e4.find("mindlin_damping"), std::string::npos) << e4;
  const io::Scenario switched = io::parseScenario(
      kLammpsScenario, "in.toml", std::vector<std::string>{"contact.friction=stick_slip"});
  EXPECT_TRUE(std::holds_alternative<RegularizedStickSlip>(switched.model.friction));
  ASSERT_EQ(switched.warnings.size(), 1u);
  EXPECT_NE(switched.warnings[0].find("contact.mindlin_damping"), std::string::npos);
  const std::string e5 = scenarioError(kLammpsScenario, {"species_pairs[0].shear_star=0"});
  EXPECT_NE(e5.find("shear_star"), std::string::npos) << e5;
}
