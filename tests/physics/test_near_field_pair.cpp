// The near-field ionization interaction of one pair (docs/model.md §5, paper (2.15)),
//   F^nf_ij = (alpha1 d^-beta1 - alpha2 d^-beta2) n_ij,  alpha_k = abar_k s_i s_j c_i c_j,
// positive along n_ij = (r_j - r_i)/d = attraction of i towards j.
//
// Round-off: the force is a handful of multiplications, one pow per term and one subtraction
// (plus d = sqrt(|dr|^2) and the division of dr by d), so the library and the hand computation
// agree to a few ulps of the larger term. kRoundOff = 1e-13 is ~500 ulps of the larger of the
// two terms, far above those few ulps and far below any wrong factor (a missing c_i, a wrong
// measure, a swapped exponent all change the result by O(1)).
#include "electrodem/system/system.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <ostream>
#include <string>
#include <vector>

using namespace electrodem;

namespace {

constexpr double kRoundOff = 1e-13;
constexpr double kPi = std::numbers::pi;

/// All pairs, untapered (the core default is the scenario's 0.5 m cut-off with a taper).
NearFieldLaw allPairsLaw() {
  NearFieldLaw l;
  l.cutoff = std::numeric_limits<double>::infinity();
  l.taper = 0.0;
  return l;
}

struct PairSetup {
  NearFieldLaw law = allPairsLaw();
  double r0 = 0.05, r1 = 0.1;      // radii
  double rho0 = 2000, rho1 = 5000; // densities of the two species
  double q0 = 3e-3, q1 = -7e-4;    // charges
  int c0 = +1, c1 = +1;            // signs c_i
};

ForceModel modelWith(const NearFieldLaw& law) {
  ForceModel m;
  m.drag.model = DragModel::None; // isolate the near field: no drag, no gravity, no fields
  m.gravity.g = {};
  m.nearField = law;
  m.nearField.enabled = true;
  return m;
}

/// A system of particles 0 and 1 at distance d along a fixed oblique direction (so the test
/// does not rely on axis-aligned arithmetic), plus optional extra particles.
System makePair(const PairSetup& p, double d, const std::vector<ParticleSpec>& extra = {}) {
  SpeciesTable sp;
  Species a, b;
  a.density = p.rho0;
  b.density = p.rho1;
  sp.add(a);
  sp.add(b);
  const Vec3 origin{0.3, -0.2, 0.1};
  const Vec3 dir = Vec3{1.0, 2.0, -2.0} / 3.0; // unit
  ParticleStore ps;
  ParticleSpec s0{origin, {}, {}, p.r0, 0, p.q0, p.c0};
  ParticleSpec s1{origin + d * dir, {}, {}, p.r1, 1, p.q1, p.c1};
  ps.add(s0, sp);
  ps.add(s1, sp);
  for (const auto& e : extra) ps.add(e, sp);
  return System(std::move(ps), sp, modelWith(p.law));
}

Vec3 unitFrom0To1(const System& sys) {
  const Vec3 dr = sys.particles().position(1) - sys.particles().position(0);
  return dr / norm(dr);
}

/// Hand computation of s_i for one basis (docs/model.md §5): q, 4 pi R^2, (4/3) pi R^3, rho V.
double handMeasure(NearFieldBasis basis, double r, double rho, double q) {
  switch (basis) {
  case NearFieldBasis::Charge:
    return q;
  case NearFieldBasis::SurfaceArea:
    return 4.0 * kPi * r * r;
  case NearFieldBasis::Volume:
    return 4.0 / 3.0 * kPi * r * r * r;
  case NearFieldBasis::Mass:
    return rho * 4.0 / 3.0 * kPi * r * r * r;
  }
  return 0.0;
}

/// Expected signed magnitude along n_01 and the larger term's size (the round-off scale).
struct Expected {
  double along, scale;
};
Expected handForce(const PairSetup& p, double d) {
  const NearFieldLaw& l = p.law;
  const double s0 = handMeasure(l.basis, p.r0, p.rho0, p.q0);
  const double s1 = handMeasure(l.basis, p.r1, p.rho1, p.q1);
  const double alpha1 = l.abar1 * s0 * s1 * p.c0 * p.c1;
  const double alpha2 = l.abar2 * s0 * s1 * p.c0 * p.c1;
  const double t1 = alpha1 * std::pow(d, -l.beta1), t2 = alpha2 * std::pow(d, -l.beta2);
  return {t1 - t2, std::max(std::abs(t1), std::abs(t2))};
}

ParticleForce forceOn(const System& sys, std::size_t i) {
  return sys.forceOn(i, 2.5e-6, EvalPoint::Trial);
}

void expectForceMatches(const System& sys, const PairSetup& p, double d) {
  const Expected e = handForce(p, d);
  const Vec3 f0 = forceOn(sys, 0).force;
  const Vec3 expected = e.along * unitFrom0To1(sys);
  EXPECT_LE(norm(f0 - expected), kRoundOff * e.scale)
      << "d = " << d << ": force on 0 (" << f0.x << ", " << f0.y << ", " << f0.z
      << "), hand-computed (" << expected.x << ", " << expected.y << ", " << expected.z << ")";
}

NearFieldLaw lawWith(double abar1, double beta1, double abar2, double beta2,
                     NearFieldBasis basis = NearFieldBasis::Mass) {
  NearFieldLaw l = allPairsLaw();
  l.basis = basis;
  l.abar1 = abar1;
  l.beta1 = beta1;
  l.abar2 = abar2;
  l.beta2 = beta2;
  return l;
}

} // namespace

// ---------------------------------------------------------------- sign change at d*

class NearFieldSignChange : public ::testing::TestWithParam<NearFieldLaw> {};

TEST_P(NearFieldSignChange, RepulsiveInsideAttractiveOutsideEqualAndOpposite) {
  PairSetup p;
  p.law = GetParam();
  // d* = (alpha2/alpha1)^(1/(beta2-beta1)): the particle measures and signs cancel in the ratio.
  const double dStar = std::pow(p.law.abar2 / p.law.abar1, 1.0 / (p.law.beta2 - p.law.beta1));
  EXPECT_NEAR(p.law.signChangeDistance(), dStar, 1e-15 * dStar);
  // Radii small enough that the pair does not touch at 0.9 d* (no contact force mixes in).
  p.r0 = 0.2 * dStar;
  p.r1 = 0.25 * dStar;
  // 1% either side of d*: |F| there is ~1% of either term, ~1e11 times the round-off scale.
  for (const double factor : {0.99, 1.01, 0.5, 2.0}) {
    const double d = factor * dStar;
    const System sys = makePair(p, d);
    const Vec3 n = unitFrom0To1(sys);
    const ParticleForce f0 = forceOn(sys, 0), f1 = forceOn(sys, 1);
    const double along = dot(f0.force, n);
    if (factor < 1.0)
      EXPECT_LT(along, 0.0) << "inside d* the pair must repel (d/d* = " << factor << ")";
    else
      EXPECT_GT(along, 0.0) << "beyond d* the pair must attract (d/d* = " << factor << ")";
    // Central force: no component off the line of centres (beyond round-off).
    EXPECT_LE(norm(tangential(f0.force, n)), kRoundOff * std::abs(along));
    // The pair is evaluated once in canonical order and negated for the partner, so for two
    // particles the forces are exactly opposite (bitwise).
    EXPECT_EQ(f1.force.x, -f0.force.x);
    EXPECT_EQ(f1.force.y, -f0.force.y);
    EXPECT_EQ(f1.force.z, -f0.force.z);
    // The near field is central: no moment.
    EXPECT_EQ(norm(f0.moment), 0.0);
    expectForceMatches(sys, p, d);
  }
}

std::string lawName(const ::testing::TestParamInfo<NearFieldLaw>& info) {
  return "Law" + std::to_string(info.index);
}

INSTANTIATE_TEST_SUITE_P(Laws, NearFieldSignChange,
                         ::testing::Values(lawWith(0.5, 1.0, 0.01, 2.0), // paper: d* = 0.02
                                           lawWith(0.5, 1.0, 0.3, 2.0),  // d* = 0.6
                                           lawWith(2.0, 1.5, 0.5, 2.5),  // pow path, d* = 0.25
                                           lawWith(1.0, 2.0, 0.064, 3.0) // d* = 0.064
                                           ),
                         lawName);

// ---------------------------------------------------------------- decompositions

struct BasisCase {
  NearFieldBasis basis;
  int c0, c1;
};

void PrintTo(const BasisCase& c, std::ostream* os) {
  *os << "basis " << static_cast<int>(c.basis) << " signs " << c.c0 << " " << c.c1;
}

std::string basisCaseName(const ::testing::TestParamInfo<BasisCase>& info) {
  static const char* const names[] = {"Charge", "SurfaceArea", "Volume", "Mass"};
  auto sign = [](int c) { return c > 0 ? "P" : "M"; };
  return std::string(names[static_cast<int>(info.param.basis)]) + "_" + sign(info.param.c0) +
         sign(info.param.c1);
}

class NearFieldBasisTest : public ::testing::TestWithParam<BasisCase> {};

TEST_P(NearFieldBasisTest, MagnitudeMatchesHandComputation) {
  const BasisCase bc = GetParam();
  PairSetup p;
  p.law = lawWith(0.5, 1.0, 0.3, 2.0, bc.basis); // d* = 0.6
  p.c0 = bc.c0;
  p.c1 = bc.c1;
  for (const double d : {0.3, 0.59, 0.61, 1.7, 12.0}) {
    const System sys = makePair(p, d);
    expectForceMatches(sys, p, d);
  }
}

TEST_P(NearFieldBasisTest, NegativeSignFlipsTheDirection) {
  const BasisCase bc = GetParam();
  PairSetup p;
  p.law = lawWith(0.5, 1.0, 0.3, 2.0, bc.basis);
  p.c0 = bc.c0;
  p.c1 = bc.c1;
  PairSetup flipped = p;
  flipped.c0 = -p.c0; // alpha_k -> -alpha_k: attraction <-> repulsion
  for (const double d : {0.3, 1.7}) {
    const Vec3 f = forceOn(makePair(p, d), 0).force;
    const Vec3 g = forceOn(makePair(flipped, d), 0).force;
    // Only the sign of both alphas changes; every other operation is identical, so the flip is
    // exact in floating point.
    EXPECT_EQ(g.x, -f.x);
    EXPECT_EQ(g.y, -f.y);
    EXPECT_EQ(g.z, -f.z);
    EXPECT_GT(norm(f), 0.0);
  }
}

INSTANTIATE_TEST_SUITE_P(Bases, NearFieldBasisTest,
                         ::testing::Values(BasisCase{NearFieldBasis::Charge, +1, +1},
                                           BasisCase{NearFieldBasis::Charge, -1, +1},
                                           BasisCase{NearFieldBasis::SurfaceArea, +1, +1},
                                           BasisCase{NearFieldBasis::SurfaceArea, +1, -1},
                                           BasisCase{NearFieldBasis::Volume, +1, +1},
                                           BasisCase{NearFieldBasis::Volume, -1, -1},
                                           BasisCase{NearFieldBasis::Mass, +1, +1},
                                           BasisCase{NearFieldBasis::Mass, -1, +1}),
                         basisCaseName);

TEST(NearFieldBasis, UnlikeSignsBeyondDStarRepel) {
  // c_i c_j = -1: alpha < 0 for positive measures, so beyond d* the pair repels and inside it
  // attracts (the mirror image of the like-sign case).
  PairSetup p;
  p.law = lawWith(0.5, 1.0, 0.3, 2.0, NearFieldBasis::Mass);
  p.c1 = -1;
  const System out = makePair(p, 1.2), in = makePair(p, 0.3);
  EXPECT_LT(dot(forceOn(out, 0).force, unitFrom0To1(out)), 0.0);
  EXPECT_GT(dot(forceOn(in, 0).force, unitFrom0To1(in)), 0.0);
}

// ---------------------------------------------------------------- cut-off radius

TEST(NearFieldCutoff, NoForceBeyondSameForceWithin) {
  const double rc = 1.0;
  PairSetup all;
  all.law = lawWith(0.5, 1.0, 0.3, 2.0);
  PairSetup cut = all;
  cut.law.cutoff = rc; // finite: evaluated through the near-field interaction list
  // Just within and just beyond r_c (0.1% either side; the list skin is ~R/2 = 0.025, so the
  // pair beyond r_c is still in the list and the cut-off test itself must reject it).
  for (const double d : {0.999 * rc, 0.5 * rc, 0.2 * rc}) {
    const System a = makePair(all, d), c = makePair(cut, d);
    const Vec3 fa = forceOn(a, 0).force, fc = forceOn(c, 0).force;
    EXPECT_GT(norm(fa), 0.0);
    // Same arithmetic on the same pair, whichever path found it: identical to round-off.
    EXPECT_LE(norm(fc - fa), kRoundOff * norm(fa)) << "d = " << d;
    expectForceMatches(c, cut, d);
  }
  for (const double d : {1.001 * rc, 1.02 * rc, 3.0 * rc}) {
    const System a = makePair(all, d), c = makePair(cut, d);
    EXPECT_GT(norm(forceOn(a, 0).force), 0.0) << "all pairs: the force acts at any distance";
    EXPECT_EQ(norm(forceOn(c, 0).force), 0.0) << "d = " << d << " beyond r_c = " << rc;
    EXPECT_EQ(norm(forceOn(c, 1).force), 0.0);
  }
}

TEST(NearFieldCutoff, ThirdParticleOnlySeesPartnersWithinRange) {
  // 0 and 1 at 0.8 (within r_c = 1); particle 2 at 0.7 from 1 but ~1.5 from 0 (beyond).
  const double rc = 1.0;
  PairSetup cut;
  cut.law = lawWith(0.5, 1.0, 0.3, 2.0);
  cut.law.cutoff = rc;
  const Vec3 origin{0.3, -0.2, 0.1};
  const Vec3 dir = Vec3{1.0, 2.0, -2.0} / 3.0;
  const ParticleSpec third{origin + 1.5 * dir, {}, {}, 0.05, 0, 0.0, +1};
  const System with = makePair(cut, 0.8, {third});
  const System without = makePair(cut, 0.8);
  // Particle 0 sees only particle 1 (2 is beyond r_c): the same force as in the pair alone.
  const Vec3 f0 = forceOn(with, 0).force, g0 = forceOn(without, 0).force;
  EXPECT_LE(norm(f0 - g0), kRoundOff * norm(g0));
  // Particle 1 sees both 0 and 2: its force differs from the pair-alone one.
  const Vec3 f1 = forceOn(with, 1).force, g1 = forceOn(without, 1).force;
  EXPECT_GT(norm(f1 - g1), 1e-3 * norm(g1));
  // The total internal force vanishes (Newton's third law, pair by pair).
  const Vec3 total = f0 + f1 + forceOn(with, 2).force;
  EXPECT_LE(norm(total), kRoundOff * (norm(f0) + norm(f1)));
}

TEST(NearFieldCutoff, TaperScalesTheForceBySwitchingFunction) {
  const double rc = 1.0;
  PairSetup all;
  all.law = lawWith(0.5, 1.0, 0.3, 2.0);
  PairSetup tapered = all;
  tapered.law.cutoff = rc;
  tapered.law.taper = 0.2; // smooth switch-off between 0.8 and 1.0
  for (const double d : {0.5, 0.8, 0.85, 0.9, 0.99}) {
    const System a = makePair(all, d), t = makePair(tapered, d);
    const Vec3 fa = forceOn(a, 0).force, ft = forceOn(t, 0).force;
    const double s = tapered.law.switching(d);
    // One extra multiplication by S: round-off as for the untapered force.
    EXPECT_LE(norm(ft - s * fa), kRoundOff * norm(fa)) << "d = " << d;
    // Still equal and opposite.
    EXPECT_EQ(forceOn(t, 1).force, -ft);
  }
  EXPECT_EQ(norm(forceOn(makePair(tapered, 1.0001), 0).force), 0.0);
}
