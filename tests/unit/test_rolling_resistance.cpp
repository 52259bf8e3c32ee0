// The constant-directional-torque rolling resistance (force/models/rolling.hpp, LIGGGHTS
// `rolling_friction cdt`): the law on its own, in the contact kernel, and through the force
// field on every evaluation path. Off (NoRolling, the default) or with mu_r = 0, every force
// and moment is the same bits as without the law.
#include "electrodem/core/error.hpp"
#include "electrodem/force/contact_kernel.hpp"
#include "electrodem/system/system.hpp"
#include "support/evaluation_paths.hpp"
#include "support/random.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <vector>

using namespace electrodem;
using electrodem::test_support::allAtOnce;
using electrodem::test_support::Forces;
using electrodem::test_support::perParticle;
using electrodem::test_support::Rng;

namespace {

// Tolerance of a hand computation of the same formula in another order: a few ulp of the
// magnitude; 1e-14 relative (about 50 ulp) is round-off with margin, far below any formula error.
constexpr double kRel = 1e-14;

bool sameBits(const Vec3& a, const Vec3& b) {
  return std::bit_cast<std::uint64_t>(a.x) == std::bit_cast<std::uint64_t>(b.x) &&
         std::bit_cast<std::uint64_t>(a.y) == std::bit_cast<std::uint64_t>(b.y) &&
         std::bit_cast<std::uint64_t>(a.z) == std::bit_cast<std::uint64_t>(b.z);
}

Vec3 unit(const Vec3& v) {
  return v / norm(v);
}

RollingInput input(const Vec3& n, const Vec3& wi, const Vec3& wj) {
  return {.n = n, .wi = wi, .wj = wj, .fn = 3.0, .rEff = 0.04, .muR = 0.2};
}

} // namespace

// Saturated (|w_r,t| >= w_reg): M = -mu_r R_eff |F^n| w_r,t / |w_r,t|, against the rolling
// direction, perpendicular to the normal, of magnitude mu_r R_eff |F^n|.
TEST(RollingLaw, SaturatedTorqueOpposesTheRollingSpinWithConstantMagnitude) {
  Rng rng{7};
  const ConstantDirectionalTorque law;
  for (int k = 0; k < 1000; ++k) {
    const Vec3 n = unit(rng.inBox(1.0));
    const RollingInput in = input(n, 20.0 * rng.inBox(1.0), 20.0 * rng.inBox(1.0));
    const Vec3 wr = tangential(in.wi - in.wj, n);
    if (norm(wr) < law.omegaReg) continue;
    Vec3 m;
    ASSERT_TRUE(law.moment(in, m));
    const double magnitude = in.muR * in.rEff * in.fn;
    EXPECT_NEAR(norm(m), magnitude, kRel * magnitude);
    EXPECT_NEAR(dot(m, unit(wr)), -magnitude, kRel * magnitude) << "antiparallel to w_r,t";
    EXPECT_NEAR(dot(m, n), 0.0, kRel * magnitude) << "no torque about the normal";
  }
}

// Below w_reg the torque is viscous: -mu_r R_eff |F^n| w_r,t / w_reg, continuous at w_reg.
TEST(RollingLaw, BelowTheRegularisationSpinTheTorqueIsProportional) {
  const ConstantDirectionalTorque law{.omegaReg = 0.5};
  const Vec3 n{0.0, 0.0, 1.0};
  for (const double w : {1e-9, 1e-3, 0.25, 0.5}) {
    Vec3 m;
    ASSERT_TRUE(law.moment(input(n, {w, 0.0, 0.0}, {}), m));
    const double want = -0.2 * 0.04 * 3.0 * w / 0.5;
    EXPECT_NEAR(m.x, want, kRel * std::abs(want)) << "w = " << w;
    EXPECT_EQ(m.y, 0.0);
    EXPECT_EQ(m.z, 0.0);
  }
}

// No relative rolling, no torque: w_i = w_j, spin about the normal only, mu_r = 0, |F^n| = 0.
TEST(RollingLaw, NoTorqueWithoutRelativeRollingOrCoefficient) {
  const ConstantDirectionalTorque law;
  Vec3 m{1.0, 2.0, 3.0};
  const Vec3 n{0.0, 1.0, 0.0};
  EXPECT_FALSE(law.moment(input(n, {}, {}), m));
  EXPECT_FALSE(law.moment(input(n, {4.0, -1.0, 2.0}, {4.0, -1.0, 2.0}), m));
  EXPECT_FALSE(law.moment(input(n, {0.0, 7.0, 0.0}, {0.0, -3.0, 0.0}), m)) << "twist about n";
  RollingInput noMu = input(n, {5.0, 0.0, 0.0}, {});
  noMu.muR = 0.0;
  EXPECT_FALSE(law.moment(noMu, m));
  RollingInput noLoad = input(n, {5.0, 0.0, 0.0}, {});
  noLoad.fn = 0.0;
  EXPECT_FALSE(law.moment(noLoad, m));
  EXPECT_EQ(m, (Vec3{1.0, 2.0, 3.0})) << "untouched";
  EXPECT_FALSE(NoRolling{}.moment(input(n, {5.0, 0.0, 0.0}, {}), m));
  // A twist about an oblique normal leaves at most round-off of the projection.
  const Vec3 oblique = unit({1.0, 2.0, -0.5});
  if (law.moment(input(oblique, 9.0 * oblique, {}), m)) {
    EXPECT_LT(norm(m), 1e-14 * 0.2 * 0.04 * 3.0 / law.omegaReg * 9.0);
  }
  // A twist added to a rolling spin changes nothing (the law sees w_r,t only).
  Vec3 rollOnly, rollAndTwist;
  ASSERT_TRUE(law.moment(input(n, {3.0, 0.0, 0.0}, {}), rollOnly));
  ASSERT_TRUE(law.moment(input(n, {3.0, 40.0, 0.0}, {}), rollAndTwist));
  EXPECT_TRUE(sameBits(rollOnly, rollAndTwist));
}

namespace {

struct Contact {
  ContactGeometry g;
  ContactInput in;
};

// Two overlapping spheres along a random direction with random spins.
Contact randomPair(Rng& rng) {
  const double ri = 0.05, rj = 0.08;
  const Vec3 dir = unit(rng.inBox(1.0));
  const Vec3 a = rng.inBox(1.0);
  Contact c;
  c.g = pairGeometry(a, ri, a + (ri + rj - 0.01) * dir, rj);
  c.in = {.vi = rng.inBox(1.0),
          .wi = 20.0 * rng.inBox(1.0),
          .vj = rng.inBox(1.0),
          .wj = 20.0 * rng.inBox(1.0),
          .kp = 1e7,
          .rStar = ri * rj / (ri + rj),
          .dt = 1e-4,
          .at = EvalPoint::Trial,
          .mEff = 1.0,
          .ri = ri,
          .rj = rj};
  return c;
}

PairParams pairWithRolling(double muR) {
  Species s;
  s.muR = muR;
  return SpeciesTable::combine(s, s);
}

} // namespace

// In the kernel: the force is untouched, i receives M_r and the partner -M_r on top of the
// friction moments, with |M_r| = mu_r R* |F^n| (|F^n| the repulsion, as the friction limit).
TEST(RollingLaw, KernelAddsEqualAndOppositeMomentsAndNoForce) {
  Rng rng{11};
  const PairParams p = pairWithRolling(0.3);
  const DissipationLaw diss;
  const BondLaw bond;
  const ConstantDirectionalTorque cdt;
  for (int k = 0; k < 200; ++k) {
    const Contact c = randomPair(rng);
    ASSERT_TRUE(c.g.touching);
    const ContactOutput off =
        contactForce(ZohdiPowerLaw{}, RegularizedStickSlip{}, diss, bond, c.g, p, nullptr, c.in);
    const ContactOutput on = contactForce(ZohdiPowerLaw{}, RegularizedStickSlip{}, diss, bond, c.g,
                                          p, nullptr, c.in, cdt);
    EXPECT_TRUE(sameBits(on.force, off.force));
    EXPECT_TRUE(sameBits(on.spring, off.spring));
    Vec3 mr;
    const RollingInput rin{.n = c.g.n,
                           .wi = c.in.wi,
                           .wj = c.in.wj,
                           .fn = off.normalRepulsion,
                           .rEff = c.in.rStar,
                           .muR = 0.3};
    ASSERT_TRUE(cdt.moment(rin, mr));
    EXPECT_TRUE(sameBits(on.momentI, off.momentI + mr));
    EXPECT_TRUE(sameBits(on.momentJ, off.momentJ - mr));
    const Vec3 wr = tangential(c.in.wi - c.in.wj, c.g.n);
    if (norm(wr) >= cdt.omegaReg) {
      const double magnitude = 0.3 * c.in.rStar * off.normalRepulsion;
      EXPECT_NEAR(norm(mr), magnitude, kRel * magnitude);
      EXPECT_LT(dot(mr, wr), 0.0);
    }
  }
}

// With the law off, or on with mu_r = 0, the kernel's output is the same bits.
TEST(RollingLaw, KernelWithoutCoefficientIsBitwiseTheLawOff) {
  Rng rng{13};
  const PairParams p = pairWithRolling(0.0);
  for (int k = 0; k < 200; ++k) {
    const Contact c = randomPair(rng);
    const ContactOutput off = contactForce(ZohdiPowerLaw{}, RegularizedStickSlip{},
                                           DissipationLaw{}, BondLaw{}, c.g, p, nullptr, c.in);
    const ContactOutput on =
        contactForce(ZohdiPowerLaw{}, RegularizedStickSlip{}, DissipationLaw{}, BondLaw{}, c.g, p,
                     nullptr, c.in, ConstantDirectionalTorque{});
    EXPECT_TRUE(sameBits(on.force, off.force));
    EXPECT_TRUE(sameBits(on.momentI, off.momentI));
    EXPECT_TRUE(sameBits(on.momentJ, off.momentJ));
  }
}

// The combination rule: mu_r of a pair is the mean of the species' values.
TEST(RollingLaw, PairCoefficientIsTheMeanOfTheSpecies) {
  Species a, b;
  a.muR = 0.1;
  b.muR = 0.4;
  SpeciesTable t;
  t.add(a);
  t.add(b);
  EXPECT_EQ(t.pair(0, 1).muR, 0.5 * (0.1 + 0.4));
  EXPECT_EQ(t.pair(1, 0).muR, t.pair(0, 1).muR);
  EXPECT_EQ(t.pair(0, 0).muR, 0.1);
  Species bad;
  bad.muR = -0.1;
  EXPECT_THROW(t.add(bad), InvalidArgument);
  ForceModel m;
  m.rolling = ConstantDirectionalTorque{.omegaReg = 0.0};
  EXPECT_THROW(validate(m, 1), InvalidArgument);
}

namespace {

// 200 particles of two species in a box so small that most overlap several others, above a
// wall that many of them touch.
System denseBed(const RollingLaw& rolling, double muR, PairEvaluation pairs) {
  SpeciesTable sp;
  Species a, b;
  a.name = "a";
  a.kp0 = 1e5;
  a.muR = muR;
  b.name = "b";
  b.density = 5000.0;
  b.muR = 2.0 * muR;
  sp.add(a);
  sp.add(b);
  ParticleStore ps = test_support::denseCloud(sp, 200, 0.3, 3);
  ForceModel m;
  m.gravity.g = {-9.81, 0, 0};
  m.rolling = rolling;
  m.contactPairs = pairs;
  m.walls.push_back(Wall{.plane = Plane{.point = {-0.28, 0, 0}, .normal = {1, 0, 0}},
                         .species = 1,
                         .temperature = 300.0});
  return System(std::move(ps), sp, m);
}

void expectBitwiseEqual(const Forces& a, const Forces& b, bool moments, const char* what) {
  ASSERT_EQ(a.f.size(), b.f.size());
  for (std::size_t i = 0; i < a.f.size(); ++i) {
    ASSERT_TRUE(sameBits(a.f[i], b.f[i])) << what << ": force on " << i;
    if (moments) {
      ASSERT_TRUE(sameBits(a.m[i], b.m[i])) << what << ": moment on " << i;
    }
  }
}

} // namespace

// Every evaluation path applies the law: the half-list gather, the full list and the
// per-particle forceOn of the Gauss-Seidel sweeps give the same bits, walls included; the
// law changes moments only.
TEST(RollingLaw, EveryEvaluationPathAppliesItAlike) {
  System half = denseBed(ConstantDirectionalTorque{}, 0.2, PairEvaluation::Half);
  System full = denseBed(ConstantDirectionalTorque{}, 0.2, PairEvaluation::Full);
  System off = denseBed(NoRolling{}, 0.2, PairEvaluation::Half);
  const Forces h = allAtOnce(half);
  expectBitwiseEqual(h, allAtOnce(full), true, "half vs full");
  expectBitwiseEqual(h, perParticle(half), true, "half vs forceOn");
  const Forces o = allAtOnce(off);
  expectBitwiseEqual(h, o, false, "forces with vs without rolling");
  std::size_t changed = 0;
  for (std::size_t i = 0; i < h.m.size(); ++i) changed += !(h.m[i] == o.m[i]);
  EXPECT_GT(changed, h.m.size() / 2) << "most particles touch another or the wall";
}

// One sphere on the wall: the wall contact's torque is -mu_r R_i |F^n| w_t / |w_t| (R_eff = R_i).
TEST(RollingLaw, WallContactUsesTheParticleRadius) {
  SpeciesTable sp;
  Species s;
  s.muR = 0.25;
  sp.add(s);
  ParticleStore ps;
  ParticleSpec p;
  p.radius = 0.05;
  p.position = {0.049, 0.0, 0.0};
  p.angularVelocity = {3.0, 0.0, -4.0}; // a twist about the normal (x) and a rolling spin (z)
  ps.add(p, sp);
  ForceModel m;
  m.friction = NoFriction{};
  m.drag.model = DragModel::None;
  m.dissipation.mode = DissipationMode::None;
  m.gravity.g = {}; // none (the core default is the paper's -9.81 m/s^2)
  m.walls.push_back(Wall{.plane = Plane{.point = {}, .normal = {1, 0, 0}}});
  ForceModel off = m;
  m.rolling = ConstantDirectionalTorque{};
  System on(ParticleStore(ps), sp, m), without(std::move(ps), sp, off);
  const ParticleForce a = on.forceOn(0, 1e-4, EvalPoint::Trial);
  const ParticleForce b = without.forceOn(0, 1e-4, EvalPoint::Trial);
  EXPECT_TRUE(sameBits(a.force, b.force));
  EXPECT_EQ(b.moment, Vec3{}) << "frictionless, undamped: no other moment";
  const double fn = norm(a.force); // the repulsion alone (no gravity here)
  const double want = 0.25 * 0.05 * fn;
  EXPECT_NEAR(a.moment.z, want, kRel * want) << "against w_z < 0";
  EXPECT_EQ(a.moment.x, 0.0);
  EXPECT_EQ(a.moment.y, 0.0);
}

// Off, or on with mu_r = 0 for every species, the whole field is the same bits.
TEST(RollingLaw, FieldWithoutCoefficientIsBitwiseTheLawOff) {
  System zero = denseBed(ConstantDirectionalTorque{}, 0.0, PairEvaluation::Half);
  System off = denseBed(NoRolling{}, 0.0, PairEvaluation::Half);
  expectBitwiseEqual(allAtOnce(zero), allAtOnce(off), true, "mu_r = 0 vs off");
  expectBitwiseEqual(perParticle(zero), perParticle(off), true, "mu_r = 0 vs off (forceOn)");
}
