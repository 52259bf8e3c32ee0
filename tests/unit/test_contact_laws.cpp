// Unit tests of the contact force laws and of the contact kernel that combines them
// (docs/model.md §2-§4, §7, §12.5-§12.7; paper (2.3), (2.7)-(2.13)).
#include "electrodem/force/contact_kernel.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace electrodem;

namespace {

// Hand values below are a few floating-point operations on exact-ish inputs: 1e-14 relative
// (about 50 ulp) is round-off with margin, far below any formula error.
constexpr double kRel = 1e-14;

PairParams pairParams(double damping = 1e5, double kf = 1e7, double muS = 0.4, double muD = 0.3,
                      double knb = 1e6, double ktb = 1e3, double kt = 1e5) {
  return PairParams{.pp = 2.0,
                    .damping = damping,
                    .kf = kf,
                    .muS = muS,
                    .muD = muD,
                    .knb = knb,
                    .pb = 2.0,
                    .ktb = ktb,
                    .kt = kt,
                    .youngsStar = 1e7};
}

FrictionInput frictionInput(const Vec3& dvt, const Vec3& n, double fn, Vec3 spring = {},
                            EvalPoint at = EvalPoint::Trial) {
  // A K_f dt = 0.01 * 1e7 * 1e-4 = 10 N s/m, mu_s fn = 0.4 fn.
  return FrictionInput{.dvt = dvt,
                       .n = n,
                       .area = 0.01,
                       .fn = fn,
                       .dt = 1e-4,
                       .kf = 1e7,
                       .muS = 0.4,
                       .muD = 0.25,
                       .kt = 1e5,
                       .spring = spring,
                       .at = at};
}

void expectVecNear(const Vec3& a, const Vec3& b, double tol, const char* what = "") {
  EXPECT_NEAR(a.x, b.x, tol) << what;
  EXPECT_NEAR(a.y, b.y, tol) << what;
  EXPECT_NEAR(a.z, b.z, tol) << what;
}

/// A random overlapping pair with random velocities and spins.
struct RandomPair {
  Vec3 ri, rj;
  double Ri, Rj;
  ContactInput in;
};

RandomPair randomPair(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> rad(0.05, 0.2);
  std::uniform_real_distribution<double> frac(0.02, 0.6); // overlap fraction of the smaller R
  RandomPair p;
  p.Ri = rad(rng);
  p.Rj = rad(rng);
  Vec3 dir{u(rng), u(rng), u(rng)};
  dir /= norm(dir);
  const double d = p.Ri + p.Rj - frac(rng) * std::min(p.Ri, p.Rj);
  p.ri = {3 * u(rng), 3 * u(rng), 3 * u(rng)};
  p.rj = p.ri + d * dir;
  p.in.vi = {u(rng), u(rng), u(rng)};
  p.in.vj = {u(rng), u(rng), u(rng)};
  p.in.wi = 20.0 * Vec3{u(rng), u(rng), u(rng)};
  p.in.wj = 20.0 * Vec3{u(rng), u(rng), u(rng)};
  p.in.kp = 1e7;
  p.in.rStar = p.Ri * p.Rj / (p.Ri + p.Rj);
  p.in.dt = 1e-4;
  p.in.at = EvalPoint::Trial;
  return p;
}

/// Power of the contact on both partners: F_i.v_i + M_i.w_i + F_j.v_j + M_j.w_j, F_j = -F_i.
double contactPower(const ContactOutput& c, const ContactInput& in) {
  return dot(c.force, in.vi) + dot(c.momentI, in.wi) - dot(c.force, in.vj) + dot(c.momentJ, in.wj);
}

} // namespace

// ------------------------------------------------------------------ normal laws (2.3)

TEST(NormalLaws, ZohdiPowerLawHandValues) {
  // K eps^p A: 1e7 * 0.05^2 * 0.01 = 250; p = 3: 12.5; p = 1.5 goes through std::pow.
  const ZohdiPowerLaw law;
  EXPECT_NEAR(law.repulsion({0.0, 0.05, 0.01, 1e7, 2.0, 0.0, 0.0}), 250.0, 250.0 * kRel);
  EXPECT_NEAR(law.repulsion({0.0, 0.05, 0.01, 1e7, 3.0, 0.0, 0.0}), 12.5, 12.5 * kRel);
  EXPECT_NEAR(law.repulsion({0.0, 0.05, 0.01, 1e7, 1.0, 0.0, 0.0}), 5000.0, 5000.0 * kRel);
  const double f15 = 1e7 * 0.05 * std::sqrt(0.05) * 0.01; // 0.05^1.5 = 0.05 sqrt(0.05)
  EXPECT_NEAR(law.repulsion({0.0, 0.05, 0.01, 1e7, 1.5, 0.0, 0.0}), f15, f15 * kRel);
  // It reads eps, area and K_p only: delta, R*, E* are ignored.
  EXPECT_EQ(law.repulsion({0.3, 0.05, 0.01, 1e7, 2.0, 9.0, 1e12}),
            law.repulsion({0.0, 0.05, 0.01, 1e7, 2.0, 0.0, 0.0}));
}

TEST(NormalLaws, HertzHandValue) {
  // (4/3) E* sqrt(R*) delta^1.5 with E* = 1e7, R* = 0.025, delta = 0.004:
  // sqrt(R* delta) = 0.01, so F = (4/3) 1e7 * 0.01 * 0.004 = 1600/3.
  const HertzLaw law;
  const double f = law.repulsion({0.004, 0.9, 0.5, 123.0, 2.0, 0.025, 1e7});
  EXPECT_NEAR(f, 1600.0 / 3.0, 1600.0 / 3.0 * kRel);
  // delta^1.5 scaling: doubling delta multiplies F by 2^1.5.
  const double f2 = law.repulsion({0.008, 0.9, 0.5, 123.0, 2.0, 0.025, 1e7});
  EXPECT_NEAR(f2 / f, 2.0 * std::sqrt(2.0), kRel);
}

TEST(NormalLaws, HookeHandValue) {
  const HookeLaw law; // k delta = 1e4 * 0.003 = 30
  EXPECT_NEAR(law.repulsion({0.003, 0.9, 0.5, 1e4, 2.0, 0.025, 1e7}), 30.0, 30.0 * kRel);
}

// ------------------------------------------------------------------ dissipation (2.7)

TEST(Dissipation, EachModeAgainstHandValues) {
  const Vec3 dvc{1, 2, 3}, dvCentre{-1, 0.5, 2}, n{0, 0, 1};
  const double area = 0.1, c = 10.0; // c A = 1
  DissipationLaw law;
  law.mode = DissipationMode::ContactPoint;
  expectVecNear(law.force(dvc, dvCentre, n, area, c), {1, 2, 3}, kRel);
  EXPECT_TRUE(law.producesMoment());
  law.mode = DissipationMode::Centre;
  expectVecNear(law.force(dvc, dvCentre, n, area, c), {-1, 0.5, 2}, kRel);
  EXPECT_FALSE(law.producesMoment()); // the literal form acts at the centres (docs/model.md §3)
  law.mode = DissipationMode::Normal;
  expectVecNear(law.force(dvc, dvCentre, n, area, c), {0, 0, 3}, kRel);
  EXPECT_FALSE(law.producesMoment());
  law.mode = DissipationMode::LinearDashpot; // c (dv.n) n, no area
  expectVecNear(law.force(dvc, dvCentre, n, area, c), {0, 0, 30}, 30 * kRel);
  EXPECT_FALSE(law.producesMoment());
  law.mode = DissipationMode::None;
  EXPECT_EQ(law.force(dvc, dvCentre, n, area, c), Vec3{});
  EXPECT_FALSE(law.producesMoment());
}

TEST(Dissipation, ContactPointPowerIsMinusCAdvSquaredAndNeverPositive) {
  // With K_p = 0 and no friction the contact is pure dissipation; its power on both partners,
  // counting translation and spin, must be exactly -c A |dv|^2 with dv the contact-point
  // relative velocity (docs/model.md §3), hence <= 0 for any velocities and spins.
  std::mt19937_64 rng(12345);
  DissipationLaw diss; // ContactPoint
  const PairParams p = pairParams();
  int checked = 0;
  for (int k = 0; k < 2000; ++k) {
    RandomPair rp = randomPair(rng);
    rp.in.kp = 0.0;
    const ContactGeometry g = pairGeometry(rp.ri, rp.Ri, rp.rj, rp.Rj);
    ASSERT_TRUE(g.touching);
    const ContactOutput c =
        contactForce(ZohdiPowerLaw{}, NoFriction{}, diss, BondLaw{}, g, p, nullptr, rp.in);
    const Vec3 vci = rp.in.vi + cross(rp.in.wi, g.li * g.n);
    const Vec3 vcj = rp.in.vj + cross(rp.in.wj, -g.lj * g.n);
    const double expected = -p.damping * g.area * norm2(vcj - vci);
    const double power = contactPower(c, rp.in);
    // Sum of ~8 products of magnitude |F| |v|: round-off ~1e-15 |F| (|v| + L|w|) each.
    const double scale = norm(c.force) * (norm(rp.in.vi) + norm(rp.in.vj) + g.li * norm(rp.in.wi) +
                                          g.lj * norm(rp.in.wj));
    ASSERT_NEAR(power, expected, 1e-13 * scale) << "sample " << k;
    ASSERT_LE(power, 1e-13 * scale) << "sample " << k;
    ++checked;
  }
  EXPECT_EQ(checked, 2000);
}

TEST(Dissipation, EveryModeWithFrictionAndBondNeverInjectsEnergy) {
  // Take the normal repulsion's power out (it is elastic, of either sign); what remains —
  // dissipation in every mode, stick/slip friction, the tangential bond force — only removes
  // energy. Centre mode has no moment; its power is -c A |v_j - v_i|^2.
  std::mt19937_64 rng(777);
  const PairParams p = pairParams();
  ContactHistory bonded;
  bonded.bonded = true;
  BondLaw bond;
  for (DissipationMode mode :
       {DissipationMode::ContactPoint, DissipationMode::Centre, DissipationMode::Normal,
        DissipationMode::LinearDashpot, DissipationMode::None}) {
    DissipationLaw diss;
    diss.mode = mode;
    for (int k = 0; k < 500; ++k) {
      const RandomPair rp = randomPair(rng);
      const ContactGeometry g = pairGeometry(rp.ri, rp.Ri, rp.rj, rp.Rj);
      ASSERT_TRUE(g.touching);
      for (const ContactHistory* h : {static_cast<const ContactHistory*>(nullptr),
                                      static_cast<const ContactHistory*>(&bonded)}) {
        const ContactOutput c =
            contactForce(ZohdiPowerLaw{}, RegularizedStickSlip{}, diss, bond, g, p, h, rp.in);
        // Elastic parts: repulsion -fn n and, when bonded, adhesion +fb n.
        const double fb = h ? bond.adhesion(g.eps, g.area, p.knb, p.pb) : 0.0;
        const double elastic = dot((fb - c.normalRepulsion) * g.n, rp.in.vi - rp.in.vj);
        const double power = contactPower(c, rp.in) - elastic;
        const double scale =
            (norm(c.force) + c.normalRepulsion + fb) *
            (norm(rp.in.vi) + norm(rp.in.vj) + g.li * norm(rp.in.wi) + g.lj * norm(rp.in.wj));
        ASSERT_LE(power, 1e-13 * scale) << "mode " << static_cast<int>(mode) << " sample " << k;
      }
    }
  }
}

// ------------------------------------------------------------------ friction (2.8)-(2.11)

TEST(RegularizedStickSlip, StickBelowTheSwitch) {
  // K_f |dv_t| A dt = 10 * 0.3 = 3 N < mu_s |F^n| = 0.4 * 10 = 4 N: stick, F = 3 N along tau.
  const RegularizedStickSlip law;
  const FrictionOutput out = law.force(frictionInput({0, 0.3, 0}, {1, 0, 0}, 10.0));
  expectVecNear(out.force, {0, 3.0, 0}, 3.0 * kRel);
  EXPECT_EQ(out.spring, Vec3{}); // no history
}

TEST(RegularizedStickSlip, SlipAboveTheSwitch) {
  // K_f |dv_t| A dt = 10 * 0.5 = 5 N >= 4 N: slip, F = mu_d |F^n| tau = 0.25 * 10 = 2.5 N.
  const RegularizedStickSlip law;
  const Vec3 dvt = Vec3{0, 0.3, -0.4}; // |dv_t| = 0.5
  const FrictionOutput out = law.force(frictionInput(dvt, {1, 0, 0}, 10.0));
  expectVecNear(out.force, 2.5 * dvt / 0.5, 2.5 * kRel);
}

TEST(RegularizedStickSlip, BothSidesOfTheSwitch) {
  // Switch speed s* = mu_s |F^n| / (K_f A dt) = 4 / 10. Just below: stick at ~mu_s |F^n|;
  // just above: slip at mu_d |F^n| (the law jumps by (mu_s - mu_d) |F^n| there, by design).
  const RegularizedStickSlip law;
  const double sStar = 0.4;
  const Vec3 tau{0, 0, 1};
  const FrictionOutput below = law.force(frictionInput((sStar * (1 - 1e-9)) * tau, {1, 0, 0}, 10));
  const FrictionOutput above = law.force(frictionInput((sStar * (1 + 1e-9)) * tau, {1, 0, 0}, 10));
  expectVecNear(below.force, 4.0 * (1 - 1e-9) * tau, 4.0 * kRel);
  expectVecNear(above.force, 2.5 * tau, 2.5 * kRel);
}

TEST(RegularizedStickSlip, ZeroTangentialVelocityGivesZeroForce) {
  const RegularizedStickSlip law;
  EXPECT_EQ(law.force(frictionInput({0, 0, 0}, {1, 0, 0}, 10.0)).force, Vec3{});
  EXPECT_EQ(law.force(frictionInput({0, 0, 0}, {1, 0, 0}, 0.0)).force, Vec3{});
}

TEST(CundallStrack, SpringAdvancesAtTrialNotAtStart) {
  // k_t = 1e5, dt = 1e-4, dv_t = 0.2 e_y, stored xi = 1e-6 e_y.
  const CundallStrack law;
  const Vec3 n{1, 0, 0}, dvt{0, 0.2, 0}, xi{0, 1e-6, 0};
  const FrictionOutput start = law.force(frictionInput(dvt, n, 10.0, xi, EvalPoint::Start));
  expectVecNear(start.force, {0, 0.1, 0}, 0.1 * kRel); // k_t xi, unadvanced
  expectVecNear(start.spring, xi, 1e-6 * kRel);
  const FrictionOutput trial = law.force(frictionInput(dvt, n, 10.0, xi, EvalPoint::Trial));
  // xi + dv_t dt = 1e-6 + 2e-5 = 2.1e-5; F = 2.1 N (below mu_s |F^n| = 4 N).
  expectVecNear(trial.spring, {0, 2.1e-5, 0}, 2.1e-5 * kRel);
  expectVecNear(trial.force, {0, 2.1, 0}, 2.1 * kRel);
}

TEST(CundallStrack, SpringRotatedIntoTangentPlaneKeepingLength) {
  // The stored xi = (3, 4, 0) 1e-6 has a normal part along n = e_x (the contact rotated):
  // it is projected to (0, 4, 0) and rescaled to its length 5e-6.
  const CundallStrack law;
  const Vec3 n{1, 0, 0};
  const FrictionOutput out =
      law.force(frictionInput({}, n, 10.0, Vec3{3e-6, 4e-6, 0}, EvalPoint::Start));
  expectVecNear(out.spring, {0, 5e-6, 0}, 5e-6 * kRel);
  expectVecNear(out.force, {0, 0.5, 0}, 0.5 * kRel);
  EXPECT_NEAR(dot(out.force, n), 0.0, 0.5 * kRel);
  // A stored displacement entirely along the normal has no tangential direction: dropped.
  const FrictionOutput along = law.force(frictionInput({}, n, 10.0, Vec3{1e-6, 0, 0}));
  EXPECT_EQ(along.force, Vec3{});
  EXPECT_EQ(along.spring, Vec3{});
}

TEST(CundallStrack, CappedAtCoulomb) {
  // k_t xi = 1e5 * 1e-4 = 10 N > mu_s |F^n| = 4 N: the spring slips to mu_d |F^n| = 2.5 N and
  // xi is reset to F / k_t = 2.5e-5.
  const CundallStrack law;
  const FrictionOutput out =
      law.force(frictionInput({}, {1, 0, 0}, 10.0, Vec3{0, 0, 1e-4}, EvalPoint::Start));
  expectVecNear(out.force, {0, 0, 2.5}, 2.5 * kRel);
  expectVecNear(out.spring, {0, 0, 2.5e-5}, 2.5e-5 * kRel);
  // Just below the cap: untouched.
  const FrictionOutput under =
      law.force(frictionInput({}, {1, 0, 0}, 10.0, Vec3{0, 0, 3.9e-5}, EvalPoint::Start));
  expectVecNear(under.force, {0, 0, 3.9}, 3.9 * kRel);
  // No normal force: no friction at all.
  const FrictionOutput loose =
      law.force(frictionInput({0, 1, 0}, {1, 0, 0}, 0.0, Vec3{0, 0, 1e-6}, EvalPoint::Trial));
  EXPECT_EQ(loose.force, Vec3{});
}

TEST(NoFriction, IsZero) {
  EXPECT_EQ(NoFriction{}.force(frictionInput({0, 5, 0}, {1, 0, 0}, 10.0)).force, Vec3{});
}

// ------------------------------------------------------------------ bonds (2.12)-(2.13)

TEST(BondLaw, ActivationThreshold) {
  BondLaw bond; // eps_crit = 0.1, strict
  EXPECT_FALSE(bond.activates(0.05));
  EXPECT_FALSE(bond.activates(0.1));
  EXPECT_TRUE(bond.activates(std::nextafter(0.1, 1.0)));
  EXPECT_TRUE(bond.activates(0.3));
  bond.epsCrit = 0.25;
  EXPECT_FALSE(bond.activates(0.2));
  bond.enabled = false;
  EXPECT_FALSE(bond.activates(0.9));
}

TEST(BondLaw, ForceValues) {
  const BondLaw bond;
  // (2.12): K_nb eps^p_b A = 1e6 * 0.2^2 * 0.01 = 400.
  EXPECT_NEAR(bond.adhesion(0.2, 0.01, 1e6, 2.0), 400.0, 400.0 * kRel);
  EXPECT_NEAR(bond.adhesion(0.2, 0.01, 1e6, 1.0), 2000.0, 2000.0 * kRel);
  // (2.13): K_tb |dv_t| A dt tau = 1e3 * 0.5 * 0.01 * 1e-4 e_z = 5e-4 e_z.
  expectVecNear(bond.tangential({0, 0, 0.5}, 0.01, 1e-4, 1e3), {0, 0, 5e-4}, 5e-4 * kRel);
}

TEST(ContactKernel, BondedContactAddsAdhesionAlongNormal) {
  // i at the origin, j along +x; no dissipation, no friction, centres at rest.
  const ContactGeometry g = pairGeometry({0, 0, 0}, 0.1, {0.15, 0, 0}, 0.1);
  ASSERT_TRUE(g.touching);
  DissipationLaw none;
  none.mode = DissipationMode::None;
  const PairParams p = pairParams();
  ContactInput in{};
  in.kp = 1e7;
  in.dt = 1e-4;
  ContactHistory h;
  h.bonded = true;
  const BondLaw bond;
  const ContactOutput free =
      contactForce(ZohdiPowerLaw{}, NoFriction{}, none, bond, g, p, nullptr, in);
  const ContactOutput glued = contactForce(ZohdiPowerLaw{}, NoFriction{}, none, bond, g, p, &h, in);
  const double fn = 1e7 * g.eps * g.eps * g.area;
  const double fb = 1e6 * g.eps * g.eps * g.area;
  expectVecNear(free.force, {-fn, 0, 0}, fn * kRel);
  expectVecNear(glued.force, {fb - fn, 0, 0}, fn * kRel); // adhesion pulls i towards j
  EXPECT_NEAR(glued.normalRepulsion, fn, fn * kRel);      // |F^n| excludes the bond (§12.5)
}

// ------------------------------------------------------------------ the contact kernel

TEST(ContactKernel, NormalRepulsionPushesIAway) {
  const ContactGeometry g = pairGeometry({0, 0, 0}, 0.1, {0, 0.18, 0}, 0.1);
  DissipationLaw none;
  none.mode = DissipationMode::None;
  ContactInput in{};
  in.kp = 1e7;
  const ContactOutput c =
      contactForce(ZohdiPowerLaw{}, NoFriction{}, none, BondLaw{}, g, pairParams(), nullptr, in);
  // eps = 0.02 / 0.2 = 0.1, a^2 = 0.01 - 0.0081 = 0.0019: F = 1e7 * 0.01 * 0.0019 pi.
  const double fn = 1e7 * 0.01 * 0.0019 * std::numbers::pi;
  EXPECT_NEAR(c.normalRepulsion, fn, fn * 1e-13); // eps, a^2 carry cancellation: ~100 ulp
  expectVecNear(c.force, {0, -fn, 0}, fn * 1e-13);
  EXPECT_EQ(c.momentI, Vec3{});
  EXPECT_EQ(c.momentJ, Vec3{});
}

TEST(ContactKernel, SpinEntersTheContactPointVelocity) {
  // i spins about z at w; j at rest along +x. v^c_i = w e_z x (L_i e_x) = w L_i e_y, so
  // dv = -w L_i e_y and slip friction on i is -mu_d |F^n| e_y; its moment opposes the spin.
  const ContactGeometry g = pairGeometry({0, 0, 0}, 0.1, {0.16, 0, 0}, 0.08);
  ASSERT_TRUE(g.touching);
  DissipationLaw none;
  none.mode = DissipationMode::None;
  const PairParams p = pairParams();
  ContactInput in{};
  in.wi = {0, 0, 1000.0};
  in.kp = 1e7;
  in.dt = 1e-4;
  const ContactOutput c =
      contactForce(ZohdiPowerLaw{}, RegularizedStickSlip{}, none, BondLaw{}, g, p, nullptr, in);
  const double fn = c.normalRepulsion;
  ASSERT_GT(p.kf * 1000.0 * g.li * g.area * in.dt, p.muS * fn); // slipping
  expectVecNear(c.force, {-fn, -p.muD * fn, 0}, fn * kRel);
  expectVecNear(c.momentI, {0, 0, -g.li * p.muD * fn}, fn * kRel);
  expectVecNear(c.momentJ, {0, 0, -g.lj * p.muD * fn}, fn * kRel);
}

TEST(ContactKernel, RollingOnASubstrateAtLeverArmLHasNoTangentialForce) {
  // Sphere R on the plane z = 0 with overlap delta: the contact point is at L = R - delta
  // (§12.7), so rolling without slip is v = w L, not w R.
  const double R = 0.1, delta = 0.01, v = 1.0;
  const ContactGeometry g =
      planeGeometry({0, 0, R - delta}, R, Plane{.point = {0, 0, 0}, .normal = {0, 0, 1}});
  ASSERT_TRUE(g.touching);
  const PairParams p = pairParams();
  ContactInput in{};
  in.vi = {v, 0, 0};
  in.kp = 1e7;
  in.rStar = R;
  in.dt = 1e-4;
  DissipationLaw diss;
  in.wi = {0, v / (R - delta), 0}; // v + w x (L n) = 0 with n = -e_z
  const ContactOutput rolling =
      contactForce(ZohdiPowerLaw{}, RegularizedStickSlip{}, diss, BondLaw{}, g, p, nullptr, in);
  const double fn = rolling.normalRepulsion;
  // Residual tangential velocity is round-off of v - w L ~ 1e-16: force ~ K_f A dt 1e-16.
  expectVecNear(rolling.force, {0, 0, fn}, fn * kRel);
  expectVecNear(rolling.momentI, {}, fn * R * kRel);
  // "Textbook" rolling w = v / R: the contact point still moves forward at v (1 - L/R) =
  // v delta / R, so friction and dissipation on the sphere point backwards (-x).
  in.wi = {0, v / R, 0};
  const ContactOutput skid =
      contactForce(ZohdiPowerLaw{}, RegularizedStickSlip{}, diss, BondLaw{}, g, p, nullptr, in);
  EXPECT_LT(skid.force.x, -1e-3 * fn);
  // (L n) x F_t = (-L e_z) x (-|F_t| e_x) = +L |F_t| e_y: spins the sphere up towards v / L.
  EXPECT_GT(skid.momentI.y, 0.0);
}

TEST(ContactKernel, SphereBehindTheWallGetsTheFrictionMomentOfItsContactPoint) {
  // Centre a distance b behind the plane z = 0, sliding along x: the contact point is on the
  // plane, at r + L n with L = -b and n = -e_z, i.e. b above the centre. The moment on the
  // sphere is (L n) x F_t = (b e_z) x (F_t,x e_x) = b F_t,x e_y; a clamped L = 0 gave none.
  const double R = 0.1, b = 0.03;
  const ContactGeometry g =
      planeGeometry({0, 0, -b}, R, Plane{.point = {0, 0, 0}, .normal = {0, 0, 1}});
  ASSERT_TRUE(g.touching);
  ContactInput in{};
  in.vi = {1.0, 0, 0};
  in.kp = 1e7;
  in.rStar = R;
  in.dt = 1e-4;
  in.wall = true;
  const ContactOutput c = contactForce(ZohdiPowerLaw{}, RegularizedStickSlip{}, DissipationLaw{},
                                       BondLaw{}, g, pairParams(), nullptr, in);
  ASSERT_LT(c.force.x, 0.0); // friction opposes the sliding
  expectVecNear(c.momentI, cross(g.li * g.n, Vec3{c.force.x, c.force.y, 0.0}),
                std::abs(c.force.x) * b * kRel);
  EXPECT_LT(c.momentI.y, 0.5 * b * c.force.x); // clearly non-zero, of the sign above
}

TEST(ContactKernel, MomentsAreLeverArmCrossTangentialForce) {
  std::mt19937_64 rng(4242);
  const PairParams p = pairParams();
  ContactHistory h;
  h.bonded = true;
  for (int k = 0; k < 500; ++k) {
    const RandomPair rp = randomPair(rng);
    const ContactGeometry g = pairGeometry(rp.ri, rp.Ri, rp.rj, rp.Rj);
    const ContactOutput c = contactForce(ZohdiPowerLaw{}, RegularizedStickSlip{}, DissipationLaw{},
                                         BondLaw{}, g, p, &h, rp.in);
    const Vec3 ft = tangential(c.force, g.n);
    const double tol = 1e-14 * norm(c.force) * (g.li + g.lj); // a cross product: a few ulp
    expectVecNear(c.momentI, cross(g.li * g.n, ft), tol, "M_i");
    expectVecNear(c.momentJ, cross(g.lj * g.n, ft), tol, "M_j");
  }
}

TEST(ContactKernel, PairForcesEqualAndOppositeFromEitherSide) {
  // Evaluating the same contact from j's side (geometry seen from j, partners swapped) gives
  // the opposite force and the same moments: the pair conserves linear momentum, and the
  // kernel does not depend on which partner is called i.
  std::mt19937_64 rng(99);
  const PairParams p = pairParams();
  for (DissipationMode mode : {DissipationMode::ContactPoint, DissipationMode::Centre}) {
    DissipationLaw diss;
    diss.mode = mode;
    for (int k = 0; k < 500; ++k) {
      const RandomPair rp = randomPair(rng);
      const ContactGeometry gi = pairGeometry(rp.ri, rp.Ri, rp.rj, rp.Rj);
      const ContactGeometry gj = pairGeometry(rp.rj, rp.Rj, rp.ri, rp.Ri);
      ContactInput swapped = rp.in;
      std::swap(swapped.vi, swapped.vj);
      std::swap(swapped.wi, swapped.wj);
      // Skip the (measure-zero) samples within 1e-9 of the stick/slip switch, where a
      // round-off difference may legitimately pick the other branch.
      const Vec3 dvt = tangential(rp.in.vj + cross(rp.in.wj, -gi.lj * gi.n) - rp.in.vi -
                                      cross(rp.in.wi, gi.li * gi.n),
                                  gi.n);
      const double fn = rp.in.kp * gi.eps * gi.eps * gi.area;
      if (std::abs(p.kf * norm(dvt) * gi.area * rp.in.dt / (p.muS * fn) - 1.0) < 1e-9) continue;
      const ContactOutput ci = contactForce(ZohdiPowerLaw{}, RegularizedStickSlip{}, diss,
                                            BondLaw{}, gi, p, nullptr, rp.in);
      const ContactOutput cj = contactForce(ZohdiPowerLaw{}, RegularizedStickSlip{}, diss,
                                            BondLaw{}, gj, p, nullptr, swapped);
      // L_i from j's side is computed by a different formula ((A.1) with i, j swapped): the
      // two differ by round-off of d and R^2/d, ~1e-15 relative; forces inherit that, times
      // the spin lever w L / v ~ 10 of the random samples: 1e-12 relative.
      const double tol = 1e-12 * norm(ci.force);
      expectVecNear(cj.force, -ci.force, tol, "force");
      expectVecNear(cj.momentI, ci.momentJ, tol * (gi.li + gi.lj), "moment on j");
      expectVecNear(cj.momentJ, ci.momentI, tol * (gi.li + gi.lj), "moment on i");
    }
  }
}

TEST(ContactKernel, AngularMomentumConservedAboutAnyPoint) {
  // r_i x F_i + M_i + r_j x F_j + M_j = 0 about any origin O, F_j = -F_i. The contact point
  // seen from i, r_i + L_i n, and from j, r_j - L_j n, coincide because L_i + L_j = d; so the
  // couple of the tangential force is exactly balanced by the two moments.
  std::mt19937_64 rng(2017);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  const PairParams p = pairParams();
  ContactHistory bonded;
  bonded.bonded = true;
  for (DissipationMode mode :
       {DissipationMode::ContactPoint, DissipationMode::Normal, DissipationMode::LinearDashpot}) {
    DissipationLaw diss;
    diss.mode = mode;
    for (int k = 0; k < 500; ++k) {
      const RandomPair rp = randomPair(rng);
      const Vec3 origin{u(rng), u(rng), u(rng)};
      const ContactGeometry g = pairGeometry(rp.ri, rp.Ri, rp.rj, rp.Rj);
      for (const ContactHistory* h : {static_cast<const ContactHistory*>(nullptr),
                                      static_cast<const ContactHistory*>(&bonded)}) {
        const ContactOutput c =
            contactForce(ZohdiPowerLaw{}, RegularizedStickSlip{}, diss, BondLaw{}, g, p, h, rp.in);
        const Vec3 torque = cross(rp.ri - origin, c.force) + c.momentI +
                            cross(rp.rj - origin, -c.force) + c.momentJ;
        // Terms of size |r - O| |F| ~ 10 |F| cancel: round-off ~ a few ulp of that.
        const double tol = 1e-14 * norm(c.force) * (norm(rp.ri - origin) + norm(rp.rj - origin));
        expectVecNear(torque, {}, tol, "torque");
      }
    }
  }
}

TEST(ContactKernel, CundallStrackSpringThroughTheKernel) {
  // The kernel passes the stored spring and returns the advanced one; the tangential spring
  // force acts at the contact point.
  const ContactGeometry g = pairGeometry({0, 0, 0}, 0.1, {0.19, 0, 0}, 0.1);
  DissipationLaw none;
  none.mode = DissipationMode::None;
  const PairParams p = pairParams();
  ContactInput in{};
  in.vj = {0, 0.2, 0};
  in.kp = 1e7;
  in.dt = 1e-4;
  ContactHistory h;
  h.spring = {0, 1e-7, 0};
  in.at = EvalPoint::Trial;
  const ContactOutput trial =
      contactForce(ZohdiPowerLaw{}, CundallStrack{}, none, BondLaw{}, g, p, &h, in);
  ASSERT_LT(p.kt * 2.1e-5, p.muS * trial.normalRepulsion); // below the Coulomb cap
  expectVecNear(trial.spring, {0, 1e-7 + 2e-5, 0}, 2e-5 * kRel);
  EXPECT_NEAR(trial.force.y, p.kt * (1e-7 + 2e-5), 2.01 * kRel);
  expectVecNear(trial.momentI, cross(g.li * g.n, Vec3{0, trial.force.y, 0}), 1e-15);
  in.at = EvalPoint::Start;
  const ContactOutput start =
      contactForce(ZohdiPowerLaw{}, CundallStrack{}, none, BondLaw{}, g, p, &h, in);
  expectVecNear(start.spring, h.spring, 1e-7 * kRel);
}
