// Unit tests of the body-force laws: Lorentz force and field regions, drag, thermal softening,
// near-field interaction (docs/model.md §5, §6, §8, §12.8, §12.9; paper (2.14)-(2.16), (4.1)).
#include "electrodem/force/models/drag.hpp"
#include "electrodem/force/models/lorentz.hpp"
#include "electrodem/force/models/near_field.hpp"
#include "electrodem/force/models/thermal.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

using namespace electrodem;

namespace {

constexpr double kPi = std::numbers::pi;
// A few operations (and at most one exp/pow, correctly rounded to ~1 ulp by glibc) per value:
// 1e-14 relative is round-off with a wide margin.
constexpr double kRel = 1e-14;

void expectVecNear(const Vec3& a, const Vec3& b, double tol) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

} // namespace

// ------------------------------------------------------------------ Lorentz (2.14)

TEST(Lorentz, ElectricAndMagneticHandValues) {
  // q = 2, E = (1, 2, 3), B = (0, 0, 0.5), v = (1, 0, 0): v x B = (0, -0.5, 0),
  // F = 2 (1, 1.5, 3) = (2, 3, 6).
  LorentzLaw law;
  law.electric = {1, 2, 3};
  law.magnetic = {0, 0, 0.5};
  EXPECT_TRUE(law.active());
  expectVecNear(law.force(2.0, {0, 0, 0}, {1, 0, 0}), {2, 3, 6}, 6 * kRel);
  // A general velocity: v = (1, -2, 4), B = (3, 1, -1): v x B = (2 - 4, 12 + 1, 1 + 6).
  law.electric = {};
  law.magnetic = {3, 1, -1};
  expectVecNear(law.force(-0.5, {5, 5, 5}, {1, -2, 4}), {1, -6.5, -3.5}, 7 * kRel);
  // The magnetic part does no work.
  EXPECT_NEAR(dot(law.force(-0.5, {}, {1, -2, 4}), Vec3{1, -2, 4}), 0.0, 1e-14 * 30);
}

TEST(Lorentz, ZeroChargeOrNoFieldGivesNoForce) {
  LorentzLaw law;
  EXPECT_FALSE(law.active());
  EXPECT_EQ(law.force(3.0, {}, {1, 2, 3}), Vec3{});
  law.electric = {-100, 0, 0};
  EXPECT_EQ(law.force(0.0, {}, {1, 2, 3}), Vec3{});
}

TEST(FieldRegion, Everywhere) {
  const FieldRegion r = FieldRegion::everywhere();
  EXPECT_TRUE(r.contains({0, 0, 0}));
  EXPECT_TRUE(r.contains({1e30, -1e30, 7}));
}

TEST(FieldRegion, HalfSpaceBelowXIsASharpSwitchAtTheCentre) {
  // §12.9: the paper's "E acts only where x < 2", tested at the particle centre.
  const FieldRegion r = FieldRegion::belowX(2.0);
  EXPECT_TRUE(r.contains({1.0, 100.0, -100.0}));
  EXPECT_TRUE(r.contains({std::nextafter(2.0, 0.0), 0, 0}));
  EXPECT_FALSE(r.contains({2.0, 0, 0})); // strict x < x0
  EXPECT_FALSE(r.contains({std::nextafter(2.0, 3.0), 0, 0}));
  EXPECT_FALSE(r.contains({5.0, 0, 0}));

  LorentzLaw law;
  law.electric = {-100, 0, 0};
  law.setRegion(r);
  expectVecNear(law.force(0.01, {1.999, 0, 0}, {}), {-1.0, 0, 0}, kRel);
  EXPECT_EQ(law.force(0.01, {2.001, 0, 0}, {}), Vec3{}); // full force, then none
}

TEST(FieldRegion, GeneralHalfSpace) {
  FieldRegion r;
  r.kind = FieldRegion::Kind::HalfSpace;
  r.normal = Vec3{0, 3, 4} / 5.0;
  r.offset = 1.0;
  EXPECT_TRUE(r.contains({100, 0, 1.2}));  // n.r = 0.96
  EXPECT_FALSE(r.contains({100, 0, 1.3})); // n.r = 1.04
}

TEST(FieldRegion, BoxIsHalfOpen) {
  const FieldRegion r = FieldRegion::box({0, -1, -1}, {2, 1, 1});
  EXPECT_TRUE(r.contains({1, 0, 0}));
  EXPECT_TRUE(r.contains({0, -1, -1})); // lo is inside
  EXPECT_FALSE(r.contains({2, 0, 0}));  // hi is outside
  EXPECT_FALSE(r.contains({1, 1, 0}));
  EXPECT_FALSE(r.contains({1, 0, -1.5}));
  EXPECT_FALSE(r.contains({-0.1, 0, 0}));
}

// ------------------------------------------------------------------ drag (2.16), Appendix B

namespace {
// docs/model.md §6, written out independently of the library.
double chowLow(double re) {
  return 24.0 / re;
}
double chowMid(double re) {
  return 24.0 / std::pow(re, 0.646);
}
double chowHigh(double re) {
  return 0.000366 * std::pow(re, 0.4275);
}
} // namespace

TEST(Drag, ChowCoefficientOnBothSidesOfEveryBreakpoint) {
  // Chow's correlation is discontinuous; the jumps C_D(Re+) - C_D(Re-) are (printed below):
  //   Re = 1:    24 -> 24                      jump 0 (continuous)
  //   Re = 400:  24/400^0.646 = 0.500358 -> 0.5                  jump -3.576e-4 (-0.07 %)
  //   Re = 3e5:  0.5 -> 0.000366 (3e5)^0.4275 = 0.080343        jump -0.41966 (-84 %, the
  //              drag crisis)
  //   Re = 2e6:  0.000366 (2e6)^0.4275 = 0.180789 -> 0.18       jump -7.888e-4 (-0.44 %)
  struct Case {
    double re;
    double (*below)(double);
    double (*above)(double);
  };
  auto constHalf = [](double) { return 0.5; };
  auto constLast = [](double) { return 0.18; };
  const Case cases[] = {{1.0, chowLow, chowMid},
                        {400.0, chowMid, constHalf},
                        {3.0e5, constHalf, chowHigh},
                        {2.0e6, chowHigh, constLast}};
  for (const Case& c : cases) {
    const double lo = c.re, hi = std::nextafter(c.re, 2 * c.re); // Re <= breakpoint is below
    EXPECT_NEAR(chowDragCoefficient(lo), c.below(lo), kRel * c.below(lo)) << "Re = " << lo;
    EXPECT_NEAR(chowDragCoefficient(hi), c.above(hi), kRel * c.above(hi)) << "Re+ = " << hi;
    // And well inside each branch.
    EXPECT_NEAR(chowDragCoefficient(0.9 * c.re), c.below(0.9 * c.re), kRel * c.below(0.9 * c.re));
    EXPECT_NEAR(chowDragCoefficient(1.1 * c.re), c.above(1.1 * c.re), kRel * c.above(1.1 * c.re));
    std::printf("Chow C_D at Re = %g: %.6g -> %.6g (jump %+.3g)\n", c.re, chowDragCoefficient(lo),
                chowDragCoefficient(hi), chowDragCoefficient(hi) - chowDragCoefficient(lo));
  }
  // The jumps quoted in the comment above, to the digits quoted (the tolerance is half a unit
  // of the last quoted digit). At Re = 1 the one-ulp step of Re moves 24/Re by ~4e-15.
  EXPECT_NEAR(chowDragCoefficient(std::nextafter(1.0, 2.0)) - chowDragCoefficient(1.0), 0.0, 1e-13);
  EXPECT_NEAR(0.5 - chowDragCoefficient(400.0), -3.576e-4, 0.0005e-4);
  EXPECT_NEAR(chowDragCoefficient(std::nextafter(3e5, 1e6)) - 0.5, -0.41966, 0.000005);
  EXPECT_NEAR(0.18 - chowDragCoefficient(2e6), -7.888e-4, 0.0005e-4);
  // Spot values: Re = 0.5 -> 48, Re = 1e4 -> 0.5, Re = 1e7 -> 0.18.
  EXPECT_NEAR(chowDragCoefficient(0.5), 48.0, 48.0 * kRel);
  EXPECT_EQ(chowDragCoefficient(1e4), 0.5);
  EXPECT_EQ(chowDragCoefficient(1e7), 0.18);
}

TEST(Drag, StokesIsSixPiMuRU) {
  DragLaw law;
  law.model = DragModel::Stokes;
  law.gasVelocity = {0.5, 0, 0};
  // u = v_g - v = (0.5 - 1, 2, -3): F = 6 pi mu R u.
  const double R = 0.05, k = 6 * kPi * 1.8e-5 * R;
  expectVecNear(law.force(R, {1, -2, 3}), k * Vec3{-0.5, 2, -3}, 3 * k * kRel);
}

TEST(Drag, ChowAtLowReynoldsEqualsStokes) {
  DragLaw chow, stokes;
  stokes.model = DragModel::Stokes;
  const double R = 1e-5;
  // Re = 2 R rho |v| / mu = 2e-5 * 1.225 * |v| / 1.8e-5 = 1.3611 |v|: Re <= 1 for |v| <= 0.73.
  for (double speed : {0.0, 1e-6, 0.1, 0.7}) {
    const Vec3 v = speed * Vec3{0.6, 0, -0.8};
    const Vec3 f = chow.force(R, v), s = stokes.force(R, v);
    expectVecNear(f, s, kRel * norm(s) + 1e-300);
    EXPECT_TRUE(isFinite(f)); // no 0/0 at Re = 0
  }
  // Just above Re = 1 the 24/Re^0.646 branch starts at the same value (C_D continuous at 1).
  const double vOne = 1.8e-5 / (2 * R * 1.225);
  const Vec3 v = (vOne * (1 + 1e-10)) * Vec3{1, 0, 0};
  expectVecNear(chow.force(R, v), stokes.force(R, v), 1e-9 * norm(stokes.force(R, v)));
}

TEST(Drag, ChowAtHigherReynoldsIsHalfRhoCdUUPiR2) {
  DragLaw law; // chow by default, v_g = 0
  const double R = 0.05, rho = 1.225, mu = 1.8e-5;
  // Speeds giving Re ~ 68 (mid branch), ~6.8e3 (C_D = 0.5), ~1e6 (high branch), ~7e6 (0.18).
  for (double speed : {0.01, 1.0, 147.0, 1000.0}) {
    const Vec3 v = speed * Vec3{0, 0.6, -0.8};
    const Vec3 u = -v;
    const double re = 2 * R * rho * speed / mu;
    ASSERT_GT(re, 1.0);
    const double cd = re <= 400 ? chowMid(re) : re <= 3e5 ? 0.5 : re <= 2e6 ? chowHigh(re) : 0.18;
    const Vec3 expected = (0.5 * rho * cd * speed * kPi * R * R) * u;
    expectVecNear(law.force(R, v), expected, 1e-13 * norm(expected)); // re, pow: ~10 ulp
    EXPECT_LT(dot(law.force(R, v), v), 0.0);                          // opposes the motion
  }
  // A moving gas: only the relative velocity matters.
  DragLaw wind = law;
  wind.gasVelocity = {3, 0, 0};
  expectVecNear(wind.force(R, {3, 1, 0}), law.force(R, {0, 1, 0}),
                1e-13 * norm(law.force(R, {0, 1, 0})));
}

TEST(Drag, NoneIsZero) {
  DragLaw law;
  law.model = DragModel::None;
  law.gasVelocity = {5, 0, 0};
  EXPECT_EQ(law.force(0.1, {100, 0, 0}), Vec3{});
}

// ------------------------------------------------------------------ thermal softening (4.1)

TEST(ThermalSoftening, LiteralLawStiffensBelowThetaStar) {
  const ThermalSoftening law; // a = 1, Theta* = 500, K_lim = 1e6
  // §12.8: 1e7 exp(-(300/500 - 1)) = 1e7 exp(0.4) = 1.4918e7.
  EXPECT_NEAR(law.stiffness(1e7, 300.0), 1e7 * std::exp(0.4), 1e7 * std::exp(0.4) * kRel);
  EXPECT_NEAR(law.stiffness(1e7, 300.0), 1.4918e7, 0.0001e7);
  EXPECT_NEAR(law.stiffness(1e7, 500.0), 1e7, 1e7 * kRel); // at Theta*
  // Above Theta* it softens: 1e7 exp(-1) at 1000 K.
  EXPECT_NEAR(law.stiffness(1e7, 1000.0), 1e7 * std::exp(-1.0), 1e7 * kRel);
}

TEST(ThermalSoftening, FloorAndDisabled) {
  ThermalSoftening law;
  // 1e7 exp(-(2000/500 - 1)) = 1e7 exp(-3) = 4.98e5 < K_lim = 1e6: floored.
  EXPECT_EQ(law.stiffness(1e7, 2000.0), 1e6);
  EXPECT_EQ(law.stiffness(1e7, 1e5), 1e6);
  law.kLim = 1e5;
  EXPECT_NEAR(law.stiffness(1e7, 2000.0), 1e7 * std::exp(-3.0), 1e7 * kRel);
  law.enabled = false;
  EXPECT_EQ(law.stiffness(1e7, 300.0), 1e7);
  EXPECT_EQ(law.stiffness(1e7, 2000.0), 1e7);
}

// ------------------------------------------------------------------ near field (2.15)

TEST(NearField, MagnitudeFormula) {
  NearFieldLaw law; // abar1 = 0.5, beta1 = 1, abar2 = 0.01, beta2 = 2
  // s_i s_j = 2 * 3 = 6, d = 0.5: 0.5 * 6 / 0.5 - 0.01 * 6 / 0.25 = 6 - 0.24 = 5.76.
  EXPECT_NEAR(law.magnitude(0.5, 2.0, 3.0), 5.76, 5.76 * kRel);
  // Opposite signs c_i c_j = -1: the whole force flips (attraction becomes repulsion).
  EXPECT_NEAR(law.magnitude(0.5, -2.0, 3.0), -5.76, 5.76 * kRel);
  // General exponents go through std::pow: beta1 = 1.5, beta2 = 3.5, d = 2.
  law.beta1 = 1.5;
  law.beta2 = 3.5;
  const double expected = 0.5 * 6 * std::pow(2.0, -1.5) - 0.01 * 6 * std::pow(2.0, -3.5);
  EXPECT_NEAR(law.magnitude(2.0, 2.0, 3.0), expected, expected * 1e-13); // pow(1/d) vs pow(d,-b)
}

TEST(NearField, SignChangeDistance) {
  NearFieldLaw law;
  // d* = (abar2/abar1)^(1/(beta2 - beta1)) = 0.02: repulsive inside, attractive outside.
  EXPECT_NEAR(law.signChangeDistance(), 0.02, 0.02 * kRel);
  EXPECT_NEAR(law.magnitude(0.02, 1.0, 1.0), 0.0, 1e-13); // 25 - 25: a few ulp of 25 (4e-15)
  EXPECT_LT(law.magnitude(0.019, 1.0, 1.0), 0.0);
  EXPECT_GT(law.magnitude(0.021, 1.0, 1.0), 0.0);
  law.abar2 = 0.08;
  law.beta2 = 3.0; // (0.16)^(1/2) = 0.4
  EXPECT_NEAR(law.signChangeDistance(), 0.4, 0.4 * kRel);
  EXPECT_NEAR(law.magnitude(0.4, 1.0, 1.0), 0.0, 1e-14 * 1.25 * 10);
}

TEST(NearField, MeasureForEachBasis) {
  NearFieldLaw law;
  const double R = 0.05, m = 1.7, q = -3e-4;
  law.basis = NearFieldBasis::Charge;
  EXPECT_EQ(law.measure(R, m, q), q);
  law.basis = NearFieldBasis::SurfaceArea;
  EXPECT_NEAR(law.measure(R, m, q), 4 * kPi * R * R, 4 * kPi * R * R * kRel);
  law.basis = NearFieldBasis::Volume;
  EXPECT_NEAR(law.measure(R, m, q), 4.0 / 3.0 * kPi * R * R * R,
              4.0 / 3.0 * kPi * R * R * R * kRel);
  law.basis = NearFieldBasis::Mass;
  EXPECT_EQ(law.measure(R, m, q), m);
  EXPECT_EQ(NearFieldLaw{}.basis, NearFieldBasis::Mass); // the paper's examples (docs/model.md §5)
}

// The scenario defaults (one source): the paper's coefficients, the calibrated
// 0.5 m cut-off with a 0.1 taper.
TEST(NearField, DefaultsAreThePapersWithTheCalibratedCutoff) {
  const NearFieldLaw law;
  EXPECT_FALSE(law.enabled);
  EXPECT_EQ(law.abar1, 0.5);
  EXPECT_EQ(law.beta1, 1.0);
  EXPECT_EQ(law.abar2, 0.01);
  EXPECT_EQ(law.beta2, 2.0);
  EXPECT_EQ(law.cutoff, 0.5);
  EXPECT_EQ(law.taper, 0.1);
  EXPECT_FALSE(law.allPairs());
  NearFieldLaw all = law;
  all.cutoff = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(all.allPairs());
}

// The optional taper of the near-field cut-off: S = 1 inside (1 - taper) r_c, 0 beyond r_c,
// smoothstep between; continuous with zero slope at both ends (what removes the force jump).
TEST(NearFieldTaper, SwitchingIsSmoothAndBounded) {
  NearFieldLaw nf;
  nf.cutoff = 2.0;
  nf.taper = 0.0;
  EXPECT_EQ(nf.switching(1.999), 1.0); // sharp with taper 0 (the default is 0.1)
  EXPECT_EQ(nf.switching(2.0), 0.0);
  nf.taper = 0.25; // switch-off between 1.5 and 2.0
  EXPECT_EQ(nf.switching(1.5), 1.0);
  EXPECT_EQ(nf.switching(1.0), 1.0);
  EXPECT_EQ(nf.switching(2.0), 0.0);
  EXPECT_DOUBLE_EQ(nf.switching(1.75), 0.5); // smoothstep midpoint
  // Slopes vanish at both ends: near an end S deviates by 3 (h/w)^2 (w = taper r_c = 0.5),
  // so the one-sided difference quotient is 3 h / w^2 -> 0, not an O(1) jump. Relative 1e-4
  // covers the cubic term 2 (h/w)^3 and the cancellation in 1 - S.
  const double h = 1e-6, w = 0.5, slope = 3.0 * h / (w * w);
  EXPECT_NEAR((1.0 - nf.switching(1.5 + h)) / h, slope, 1e-4 * slope);
  EXPECT_NEAR(nf.switching(2.0 - h) / h, slope, 1e-4 * slope);
  double prev = 1.0;
  for (double d = 1.5; d <= 2.0; d += 0.01) {
    const double s = nf.switching(d);
    EXPECT_LE(s, prev);
    EXPECT_GE(s, 0.0);
    prev = s;
  }
}
