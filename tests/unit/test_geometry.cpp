// Unit tests of the pair and plane contact geometry (docs/model.md §2, §7, §12.11; paper (2.4),
// (A.1)).
#include "electrodem/geometry/contact_geometry.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace electrodem;

namespace {

constexpr double kPi = std::numbers::pi;

// Every quantity below is a handful of (+, -, *, /, sqrt) operations on O(1) numbers, so
// 1e-14 relative (about 50 ulp) covers the round-off with a wide margin while still failing on
// any formula error.
constexpr double kRel = 1e-14;

void expectFiniteGeometry(const ContactGeometry& g) {
  EXPECT_TRUE(isFinite(g.n));
  EXPECT_TRUE(std::isfinite(g.d));
  EXPECT_TRUE(std::isfinite(g.delta));
  EXPECT_TRUE(std::isfinite(g.eps));
  EXPECT_TRUE(std::isfinite(g.area));
  EXPECT_TRUE(std::isfinite(g.li));
  EXPECT_TRUE(std::isfinite(g.lj));
}

} // namespace

// ------------------------------------------------------------------ pair geometry

TEST(PairGeometry, EqualRadiiAreaMatchesHandComputation) {
  // R = 1, d = 1.5: L = d/2 = 0.75, a^2 = 1 - 0.5625 = 0.4375, A = 0.4375 pi.
  const ContactGeometry g = pairGeometry({0, 0, 0}, 1.0, {1.5, 0, 0}, 1.0);
  ASSERT_TRUE(g.touching);
  EXPECT_NEAR(g.d, 1.5, kRel);
  EXPECT_NEAR(g.delta, 0.5, kRel);
  EXPECT_NEAR(g.eps, 0.25, kRel); // (2.4): 0.5 / 2
  EXPECT_NEAR(g.li, 0.75, kRel);
  EXPECT_NEAR(g.lj, 0.75, kRel);
  EXPECT_NEAR(g.area, 0.4375 * kPi, kRel * kPi);
  EXPECT_EQ(g.n, (Vec3{1, 0, 0}));
}

TEST(PairGeometry, UnequalRadiiAreaMatchesHandComputation) {
  // R_i = 1, R_j = 0.5, d = 1.2 along a diagonal:
  // L_i = (1.2 + 0.75/1.2)/2 = 0.9125, L_j = 0.2875,
  // a^2 = 1 - 0.9125^2 = 0.16734375 = 0.25 - 0.2875^2 (both spheres agree).
  const Vec3 dir = Vec3{1, 2, -2} / 3.0;
  const Vec3 ri{0.3, -0.1, 0.7};
  const ContactGeometry g = pairGeometry(ri, 1.0, ri + 1.2 * dir, 0.5);
  ASSERT_TRUE(g.touching);
  EXPECT_NEAR(g.d, 1.2, kRel);
  EXPECT_NEAR(g.delta, 0.3, kRel);
  EXPECT_NEAR(g.eps, 0.2, kRel);
  EXPECT_NEAR(g.li, 0.9125, kRel);
  EXPECT_NEAR(g.lj, 0.2875, kRel);
  EXPECT_NEAR(g.area, 0.16734375 * kPi, kRel * kPi);
  EXPECT_NEAR(norm(g.n - dir), 0.0, kRel);
  // Seen from j, the same circle: same area, lever arms swapped, normal reversed.
  const ContactGeometry h = pairGeometry(ri + 1.2 * dir, 0.5, ri, 1.0);
  EXPECT_NEAR(h.area, g.area, kRel * kPi);
  EXPECT_NEAR(h.li, g.lj, kRel);
  EXPECT_NEAR(h.lj, g.li, kRel);
  EXPECT_NEAR(norm(h.n + g.n), 0.0, kRel);
}

TEST(PairGeometry, LeverArmsSumToCentreDistance) {
  // L_i + L_j = d for every overlap, including the clamped regime past the smaller centre.
  const double ri = 1.0, rj = 0.37;
  for (double d = 1.36; d > 1e-6; d *= 0.9) {
    const ContactGeometry g = pairGeometry({0, 0, 0}, ri, {0, d, 0}, rj);
    ASSERT_TRUE(g.touching) << "d = " << d;
    // L_j = d - L_i is one subtraction: 1 ulp of d (absolute 1e-15 * d is ample).
    EXPECT_NEAR(g.li + g.lj, d, 4e-16 * d + 1e-300) << "d = " << d;
    EXPECT_GE(g.li, 0.0);
    EXPECT_GE(g.lj, 0.0);
  }
}

TEST(PairGeometry, SeparatedAndJustTouching) {
  const ContactGeometry far = pairGeometry({0, 0, 0}, 1.0, {2.5, 0, 0}, 1.0);
  EXPECT_FALSE(far.touching);
  EXPECT_EQ(far.area, 0.0);
  EXPECT_LT(far.delta, 0.0);
  const ContactGeometry kiss = pairGeometry({0, 0, 0}, 1.0, {2.0, 0, 0}, 1.0);
  EXPECT_FALSE(kiss.touching); // delta = 0 exactly: contact needs delta > 0
  EXPECT_EQ(kiss.area, 0.0);
}

TEST(PairGeometry, CoincidentCentresGiveNoContactAndNoNaN) {
  for (double rj : {1.0, 0.4}) {
    const ContactGeometry g = pairGeometry({0.2, 0.2, 0.2}, 1.0, {0.2, 0.2, 0.2}, rj);
    expectFiniteGeometry(g);
    EXPECT_FALSE(g.touching);
    EXPECT_EQ(g.area, 0.0);
    EXPECT_EQ(g.n, Vec3{});
  }
}

TEST(PairGeometry, NearlyCoincidentCentresStayFinite) {
  // d -> 0 just above the coincidence threshold: (R_i^2 - R_j^2)/d is huge but must not leak.
  for (double d : {1e-3, 1e-6, 1e-9, 1e-11}) {
    for (double rj : {1.0, 0.4}) {
      const ContactGeometry g = pairGeometry({0, 0, 0}, 1.0, {0, 0, d}, rj);
      expectFiniteGeometry(g);
      ASSERT_TRUE(g.touching) << "d = " << d;
      EXPECT_LE(g.area, kPi * rj * rj * (1 + kRel));
      if (rj < 1.0)
        EXPECT_NEAR(g.area, kPi * rj * rj, kRel * kPi) << "inside: d = " << d;
      else
        EXPECT_NEAR(g.area, kPi * (1.0 - 0.25 * d * d), kRel * kPi) << "equal: d = " << d;
    }
  }
}

TEST(PairGeometry, SphereFullyInsideHasSmallerCrossSection) {
  // R_j = 0.3 sits inside R_i = 1 (d = 0.5 < R_i - R_j). Both orders give pi R_small^2.
  const ContactGeometry g = pairGeometry({0, 0, 0}, 1.0, {0.5, 0, 0}, 0.3);
  const ContactGeometry h = pairGeometry({0.5, 0, 0}, 0.3, {0, 0, 0}, 1.0);
  for (const auto& c : {g, h}) {
    expectFiniteGeometry(c);
    ASSERT_TRUE(c.touching);
    EXPECT_NEAR(c.area, kPi * 0.09, kRel * kPi);
    EXPECT_NEAR(c.li + c.lj, 0.5, kRel);
  }
  // The contact plane is held at the small sphere's centre: its lever arm is zero.
  EXPECT_EQ(g.lj, 0.0);
  EXPECT_EQ(h.li, 0.0);
}

TEST(PairGeometry, AreaContinuousAndMonotoneThroughSmallerCentre) {
  // With R_i = 1, R_j = 0.5 the contact plane reaches j's centre at d* = sqrt(R_i^2 - R_j^2).
  const double ri = 1.0, rj = 0.5;
  const double dStar = std::sqrt(ri * ri - rj * rj);
  // Continuity at d*: A -> pi R_j^2 from both sides. A(d) is flat there (dA/dd =
  // -2 pi L_i dL_i/dd and dL_i/dd = (1 - (R_i^2 - R_j^2)/d^2)/2 = 0 at d*), so a step of 1e-9
  // moves A by O(1e-18): what remains is the round-off of R_i^2 - L_i^2.
  const double below = pairGeometry({0, 0, 0}, ri, {std::nextafter(dStar, 0.0), 0, 0}, rj).area;
  const double above = pairGeometry({0, 0, 0}, ri, {dStar + 1e-9, 0, 0}, rj).area;
  EXPECT_NEAR(below, kPi * rj * rj, kRel * kPi);
  EXPECT_NEAR(above, kPi * rj * rj, kRel * kPi);
  EXPECT_LE(above, below);

  // Non-decreasing in the overlap over the whole range, from first touch to full inclusion,
  // and no jump larger than the local slope allows.
  double previous = 0.0;
  const int n = 20000;
  const double dStep = (ri + rj) / n;
  for (int k = 1; k < n; ++k) { // k = n is d = 0: coincident, no contact by design
    const double d = ri + rj - k * dStep;
    const double a = pairGeometry({0, 0, 0}, ri, {d, 0, 0}, rj).area;
    ASSERT_GE(a, previous - 1e-15) << "area decreased at d = " << d; // round-off only
    // |dA/dd| = 2 pi L_i |dL_i/dd| <= 2 pi R_i * 1/2 = pi: a jump of 2 pi dStep would be a gap.
    ASSERT_LE(a - previous, 2.0 * kPi * dStep * 1.01) << "area jumped at d = " << d;
    previous = a;
  }
  EXPECT_NEAR(previous, kPi * rj * rj, kRel * kPi);
}

// ------------------------------------------------------------------ plane geometry

TEST(PlaneGeometry, ShallowContact) {
  // Sphere R = 1 at x = 0.8 against the plane x = 0 (normal +x): delta = 0.2.
  const Plane p{{0, 3, -1}, {1, 0, 0}};
  const ContactGeometry g = planeGeometry({0.8, 5, 7}, 1.0, p);
  ASSERT_TRUE(g.touching);
  EXPECT_NEAR(g.delta, 0.2, kRel);
  EXPECT_NEAR(g.eps, 0.2, kRel); // eps = delta / R (§7)
  // A = pi (R^2 - (R - delta)^2) = pi (1 - 0.64) = 0.36 pi.
  EXPECT_NEAR(g.area, 0.36 * kPi, kRel * kPi);
  EXPECT_NEAR(g.li, 1.0 - 0.2, kRel); // lever arm L = R - delta (§12.7)
  EXPECT_EQ(g.lj, 0.0);
  EXPECT_EQ(g.n, (Vec3{-1, 0, 0})); // from the sphere towards the plane
}

TEST(PlaneGeometry, TiltedPlane) {
  const Vec3 nrm = Vec3{0, 3, 4} / 5.0;
  const Plane p{{1, 1, 1}, nrm};
  const double R = 0.05, delta = 0.01;
  const ContactGeometry g = planeGeometry(p.point + (R - delta) * nrm + Vec3{0, 4, -3}, R, p);
  ASSERT_TRUE(g.touching);
  EXPECT_NEAR(g.delta, delta, kRel * 10 * R); // positions O(10): absolute round-off ~1e-15
  EXPECT_NEAR(g.eps, delta / R, 1e-13);       // 5e-15 / R
  EXPECT_NEAR(g.area, kPi * (R * R - (R - delta) * (R - delta)), 1e-15);
  EXPECT_NEAR(g.li, R - delta, 1e-14);
}

TEST(PlaneGeometry, NotTouchingAtOrAboveOneRadius) {
  const Plane p{{0, 0, 0}, {0, 0, 1}};
  EXPECT_FALSE(planeGeometry({0, 0, 1.0}, 1.0, p).touching); // delta = 0
  EXPECT_FALSE(planeGeometry({0, 0, 1.5}, 1.0, p).touching);
  EXPECT_EQ(planeGeometry({0, 0, 1.5}, 1.0, p).area, 0.0);
}

TEST(PlaneGeometry, AreaHeldAtCrossSectionOnceCentrePassesPlane) {
  const Plane p{{0, 0, 0}, {1, 0, 0}};
  const double R = 0.2;
  // Exactly at the plane and beyond: A = pi R^2; the contact point r + li n stays on the
  // plane, so the lever arm is the signed distance x (it was clamped to 0: no friction
  // moment behind the wall).
  for (double x : {0.0, -1e-12, -0.1, -0.2, -0.5}) {
    const ContactGeometry g = planeGeometry({x, 0, 0}, R, p);
    expectFiniteGeometry(g);
    ASSERT_TRUE(g.touching);
    EXPECT_NEAR(g.area, kPi * R * R, kRel * kPi * R * R) << "x = " << x;
    EXPECT_EQ(g.li, x) << "x = " << x;
    EXPECT_EQ((Vec3{x, 0, 0} + g.li * g.n).x, 0.0) << "contact point off the plane, x = " << x;
  }
  // Non-decreasing and continuous as the centre approaches the plane.
  double previous = 0.0;
  for (int k = 1000; k >= 0; --k) {
    const double x = R * k / 1000.0;
    const double a = planeGeometry({x, 0, 0}, R, p).area;
    ASSERT_GE(a, previous - 1e-17) << "x = " << x; // round-off of pi (R^2 - x^2) ~ 1e-17
    ASSERT_LE(a - previous, 2.0 * kPi * R * (R / 1000.0) * 1.01) << "x = " << x; // |dA/dx|=2 pi x
    previous = a;
  }
  EXPECT_NEAR(previous, kPi * R * R, 1e-16);
}
