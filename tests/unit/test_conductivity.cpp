// Unit tests of the effective conductivity (docs/analysis.md
// "Effective conductivity"): lattices, chains and a random packing against hand-computed
// resistor networks with Holm's constriction conductance g = 4 a / (1/sigma_i + 1/sigma_j).
#include "electrodem/core/error.hpp"
#include "electrodem/sim/conductivity.hpp"
#include "electrodem/system/system.hpp"

#include "support/random.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

using namespace electrodem;

namespace {

struct Ball {
  Vec3 r;
  double radius;
  std::uint32_t species = 0;
};

/// Particles of the given species conductivities, optionally above the wall z = 0 (+z).
System makeSystem(const std::vector<Ball>& balls, const std::vector<double>& sigma,
                  bool wall = false) {
  SpeciesTable sp;
  for (std::size_t k = 0; k < sigma.size(); ++k) {
    Species s;
    s.name = "s"; // appended: GCC 12's -Wrestrict misfires on "s" + std::string
    s.name += std::to_string(k);
    s.conductivity = sigma[k];
    sp.add(s);
  }
  ParticleStore ps;
  for (const Ball& b : balls)
    ps.add({.position = b.r,
            .velocity = {},
            .angularVelocity = {},
            .radius = b.radius,
            .species = b.species},
           sp);
  ForceModel m;
  m.gravity.g = {};
  if (wall)
    m.walls.push_back(Wall{.plane = Plane{.point = {0.0, 0.0, 0.0}, .normal = {0.0, 0.0, 1.0}}});
  return System(std::move(ps), sp, m);
}

ConductivityOptions boxAlongZ(Vec3 lo, Vec3 hi, double tol = 1e-12) {
  ConductivityOptions o;
  o.axis = ConductivityAxis::Z;
  o.electrodes = ElectrodeLayout::Box;
  o.boxLo = lo;
  o.boxHi = hi;
  o.cgTolerance = tol;
  return o;
}

// The error of the current is at most ||b|| ||K^-1|| ||r|| = cond-like factor x tol. The
// networks below have at most a few hundred nodes with conductances within a factor 10 of one
// another, so K's condition number is below 1e4 (it grows as the squared path length, <= 36
// here); with tol = 1e-12 a relative 1e-7 holds with a wide margin.
constexpr double kRel = 1e-7;

} // namespace

TEST(Conductivity, HolmConductanceIsTwoConstrictionsInSeries) {
  // 1/g = 1/(4 a sigma_i) + 1/(4 a sigma_j); a perfect conductor adds nothing.
  EXPECT_DOUBLE_EQ(holmConductance(0.1, 2.0, 2.0), 2.0 * 0.1 * 2.0);
  EXPECT_DOUBLE_EQ(1.0 / holmConductance(0.1, 1.0, 4.0), 1.0 / 0.4 + 1.0 / 1.6);
  EXPECT_DOUBLE_EQ(holmConductance(0.1, 3.0, std::numeric_limits<double>::infinity()), 1.2);
}

TEST(Conductivity, SimpleCubicLatticeBetweenBoxPlanes) {
  // n x n columns of m equal spheres (radius R, pitch s = 2R - delta) in a simple cubic
  // lattice, the electrode planes through the centres of the end layers. By symmetry every
  // layer is one potential: the lateral contacts carry nothing and the columns are in
  // parallel. A column is m - 1 contacts of radius a = sqrt(R^2 - s^2/4) (the contact plane
  // halfway, A.1), g = 2 a sigma each, in series with two electrode contacts cutting the
  // sphere through its centre (a = R, g_e = 4 R sigma). So
  //   G = n^2 / ((m - 1)/(2 a sigma) + 2/(4 R sigma)),  L = (m - 1) s,  A = (n s)^2,
  //   sigma* = G L / A  ->  2 a sigma / s for long columns.
  const int n = 3, m = 5;
  const double R = 0.05, delta = 0.002, s = 2 * R - delta, sigma = 7.0;
  std::vector<Ball> balls;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < m; ++k) balls.push_back({{(i + 0.5) * s, (j + 0.5) * s, k * s}, R});
  const System sys = makeSystem(balls, {sigma});
  const ConductivityResult c =
      computeConductivity(sys, boxAlongZ({0, 0, 0}, {n * s, n * s, (m - 1) * s}));
  const double a = std::sqrt(R * R - s * s / 4);
  const double G = n * n / ((m - 1) / (2 * a * sigma) + 2 / (4 * R * sigma));
  const double L = (m - 1) * s, A = n * s * n * s;
  ASSERT_TRUE(c.connected);
  EXPECT_TRUE(c.converged);
  EXPECT_EQ(c.particles, std::size_t(n * n * m));
  EXPECT_EQ(c.percolating, std::size_t(n * n * m));
  EXPECT_DOUBLE_EQ(c.percolatingFraction, 1.0);
  EXPECT_EQ(c.touchingLo, std::size_t(n * n));
  EXPECT_EQ(c.touchingHi, std::size_t(n * n));
  // Contacts: 3 n^2 m minus the faces: n n (m-1) vertical, 2 n (n-1) m lateral.
  EXPECT_EQ(c.contacts, std::size_t(n * n * (m - 1) + 2 * n * (n - 1) * m));
  EXPECT_DOUBLE_EQ(c.gap, L);
  EXPECT_DOUBLE_EQ(c.crossSection, A);
  EXPECT_NEAR(c.conductance, G, kRel * G);
  EXPECT_NEAR(c.sigmaStar, G * L / A, kRel * G * L / A);
  EXPECT_LE(c.residual, 1e-12);
}

TEST(Conductivity, SimpleCubicLatticeOnTheSubstrate) {
  // The same lattice resting on the wall z = 0 with overlap dw, the top electrode a depth t
  // below the top layer's summit. Contact radii: the wall a_w^2 = R^2 - (R - dw)^2, the top
  // a_t^2 = R^2 - (R - t)^2 (a sphere against a plane, docs/model.md §7); perfect electrodes:
  //   1/G_col = 1/(4 a_w sigma) + (m - 1)/(2 a sigma) + 1/(4 a_t sigma),
  //   L = the top plane's height, A = the given cross-section.
  const int n = 2, m = 4;
  const double R = 0.05, delta = 0.003, s = 2 * R - delta, dw = 0.001, t = 0.002, sigma = 0.5;
  std::vector<Ball> balls;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < m; ++k)
        balls.push_back({{(i + 0.5) * s, (j + 0.5) * s, R - dw + k * s}, R});
  // A particle in flight (no contact with the deposit) is not part of it.
  balls.push_back({{0.0, 0.0, 1.0}, R});
  const System sys = makeSystem(balls, {sigma}, true);
  ConductivityOptions o;
  o.topDepth = t;
  o.crossSection = n * s * n * s;
  o.cgTolerance = 1e-12;
  const ConductivityResult c = computeConductivity(sys, o);
  const double a = std::sqrt(R * R - s * s / 4);
  const double aw = std::sqrt(R * R - (R - dw) * (R - dw));
  const double at = std::sqrt(R * R - (R - t) * (R - t));
  const double G =
      n * n / (1 / (4 * aw * sigma) + (m - 1) / (2 * a * sigma) + 1 / (4 * at * sigma));
  const double L = R - dw + (m - 1) * s + R - t;
  ASSERT_TRUE(c.connected);
  EXPECT_EQ(c.particles, std::size_t(n * n * m)); // the one in flight is left out
  EXPECT_EQ(c.percolating, std::size_t(n * n * m));
  EXPECT_NEAR(c.gap, L, 1e-15);
  EXPECT_NEAR(c.axis.z, 1.0, 0.0);
  EXPECT_NEAR(c.conductance, G, kRel * G);
  EXPECT_NEAR(c.sigmaStar, G * L / (n * s * n * s), kRel * G * L / (n * s * n * s));
  // Without a given cross-section, A is the deposit's footprint (computeDeposit): n^2 disks.
  o.crossSection.reset();
  const ConductivityResult f = computeConductivity(sys, o);
  EXPECT_GT(f.crossSection, 0.5 * n * n * 3.14159 * R * R);
  EXPECT_LT(f.crossSection, 1.5 * n * n * 3.14159 * R * R);
  EXPECT_NEAR(f.sigmaStar, f.conductance * f.gap / f.crossSection, 1e-15 * f.sigmaStar);
}

TEST(Conductivity, SeriesChainOfThreeSpecies) {
  // Spheres of radius 1 at z = 0, 1.8, 3.7 with conductivities 1, 2, 5; electrodes through the
  // end centres (a = 1), perfect. Contact radii a12^2 = 1 - 0.9^2 = 0.19,
  // a23^2 = 1 - 0.95^2 = 0.0975. By hand:
  //   R = 1/(4*1) + (1/1 + 1/2)/(4 sqrt 0.19) + (1/2 + 1/5)/(4 sqrt 0.0975) + 1/(4*5)
  const System sys = makeSystem({{{0, 0, 0}, 1.0, 0}, {{0, 0, 1.8}, 1.0, 1}, {{0, 0, 3.7}, 1.0, 2}},
                                {1.0, 2.0, 5.0});
  const ConductivityResult c = computeConductivity(sys, boxAlongZ({-1, -1, 0}, {1, 1, 3.7}));
  const double Rtot = 0.25 + 1.5 / (4 * std::sqrt(0.19)) + 0.7 / (4 * std::sqrt(0.0975)) + 0.05;
  ASSERT_TRUE(c.connected);
  EXPECT_NEAR(c.conductance, 1 / Rtot, kRel / Rtot);
  EXPECT_NEAR(c.sigmaStar, 3.7 / (4 * Rtot), kRel * 3.7 / (4 * Rtot));
  // Potentials fall monotonically from the V = 1 electrode to the V = 0 one.
  EXPECT_GT(c.potential[0], c.potential[1]);
  EXPECT_GT(c.potential[1], c.potential[2]);
  // A finite electrode conductivity 3 adds its constriction 1/(4 a 3) at both ends.
  ConductivityOptions o = boxAlongZ({-1, -1, 0}, {1, 1, 3.7});
  o.electrodeConductivity = 3.0;
  const ConductivityResult e = computeConductivity(sys, o);
  const double Re = Rtot + 2.0 / 12.0;
  EXPECT_NEAR(e.conductance, 1 / Re, kRel / Re);
}

TEST(Conductivity, ParallelChainsAdd) {
  // The chain above, and beside it (x = 3, not touching) three spheres of conductivity 3 at
  // z = 0, 1.85, 3.7 (a^2 = 1 - 0.925^2): G = 1/R1 + 1/R2, A = 5 x 2.
  const System sys = makeSystem({{{0, 0, 0}, 1.0, 0},
                                 {{0, 0, 1.8}, 1.0, 1},
                                 {{0, 0, 3.7}, 1.0, 2},
                                 {{3, 0, 0}, 1.0, 3},
                                 {{3, 0, 1.85}, 1.0, 3},
                                 {{3, 0, 3.7}, 1.0, 3}},
                                {1.0, 2.0, 5.0, 3.0});
  const ConductivityResult c = computeConductivity(sys, boxAlongZ({-1, -1, 0}, {4, 1, 3.7}));
  const double R1 = 0.25 + 1.5 / (4 * std::sqrt(0.19)) + 0.7 / (4 * std::sqrt(0.0975)) + 0.05;
  const double R2 = 1.0 / 12 + 2 * (2.0 / 3) / (4 * std::sqrt(1 - 0.925 * 0.925)) + 1.0 / 12;
  const double G = 1 / R1 + 1 / R2;
  EXPECT_NEAR(c.conductance, G, kRel * G);
  EXPECT_DOUBLE_EQ(c.crossSection, 10.0);
  EXPECT_NEAR(c.sigmaStar, G * 3.7 / 10.0, kRel * G * 3.7 / 10.0);
  EXPECT_EQ(c.contacts, 4u);
}

TEST(Conductivity, DisconnectedSetConductsNothing) {
  // Two spheres each touching one electrode, not each other; and a floating third one.
  const System sys =
      makeSystem({{{0, 0, 0}, 1.0}, {{0, 0, 3.7}, 1.0}, {{0.5, 0, 1.85}, 0.5}}, {1.0});
  const ConductivityResult c = computeConductivity(sys, boxAlongZ({-1, -1, 0}, {1, 1, 3.7}));
  EXPECT_FALSE(c.connected);
  EXPECT_TRUE(c.converged);
  EXPECT_EQ(c.particles, 3u);
  EXPECT_EQ(c.percolating, 0u);
  EXPECT_EQ(c.percolatingFraction, 0.0);
  EXPECT_EQ(c.conductance, 0.0);
  EXPECT_EQ(c.sigmaStar, 0.0);
  EXPECT_EQ(c.iterations, 0u);
  EXPECT_TRUE(std::isnan(c.potential[0]));
  // Nothing on a substrate at all: no deposit, nothing connected.
  const System air = makeSystem({{{0, 0, 5}, 1.0}}, {1.0}, true);
  const ConductivityResult d = computeConductivity(air, ConductivityOptions{});
  EXPECT_FALSE(d.connected);
  EXPECT_EQ(d.particles, 0u);
  EXPECT_EQ(d.sigmaStar, 0.0);
}

namespace {

/// A jittered 7 x 7 x 7 lattice of pitch 1 with radii in [0.49, 0.6]: random overlaps, some
/// pairs apart, a connected network with high probability.
System randomPacking() {
  test_support::Rng rng{12345};
  std::vector<Ball> balls;
  for (int i = 0; i < 7; ++i)
    for (int j = 0; j < 7; ++j)
      for (int k = 0; k < 7; ++k)
        balls.push_back({Vec3{double(i), double(j), double(k)} + rng.inBox(0.05),
                         rng.uniform(0.49, 0.6), static_cast<std::uint32_t>(rng.uniform() * 3)});
  return makeSystem(balls, {1.0, 10.0, 0.3});
}

} // namespace

TEST(Conductivity, ResidualMeetsToleranceAndCurrentBalances) {
  const System sys = randomPacking();
  const double tol = 1e-10;
  const ConductivityResult c = computeConductivity(sys, boxAlongZ({0, 0, 0}, {6, 6, 6}, tol));
  ASSERT_TRUE(c.connected);
  ASSERT_TRUE(c.converged);
  EXPECT_GT(c.iterations, 1u);
  EXPECT_LE(c.residual, tol);
  EXPECT_GT(c.percolatingFraction, 0.5);
  EXPECT_LE(c.percolatingFraction, 1.0);
  // Kirchhoff: the Laplacian's columns sum to zero, so I_lo - I_hi = sum_i r_i and
  // |I_lo - I_hi| <= sqrt(N) ||r|| = sqrt(N) residual ||b|| (Cauchy-Schwarz), plus rounding
  // of the sums (N terms of relative 1e-16).
  const double bound = std::sqrt(double(c.unknowns)) * c.residual * c.rhsNorm + 1e-13 * c.current;
  EXPECT_LE(std::abs(c.currentLo - c.currentHi), bound);
  EXPECT_LT(c.currentImbalance, 1e-6);
  // Every potential lies between the electrodes' (the discrete maximum principle).
  for (const double v : c.potential)
    if (!std::isnan(v)) {
      EXPECT_GE(v, -1e-8);
      EXPECT_LE(v, 1.0 + 1e-8);
    }
  // A tighter tolerance changes sigma* by no more than the looser one's error.
  const ConductivityResult t = computeConductivity(sys, boxAlongZ({0, 0, 0}, {6, 6, 6}, 1e-13));
  EXPECT_NEAR(t.sigmaStar, c.sigmaStar, 1e-6 * c.sigmaStar);
}

TEST(Conductivity, UnconvergedSolveIsReportedNotThrown) {
  const System sys = randomPacking();
  ConductivityOptions o = boxAlongZ({0, 0, 0}, {6, 6, 6}, 1e-10);
  o.cgMaxIterations = 2;
  const ConductivityResult c = computeConductivity(sys, o);
  EXPECT_TRUE(c.connected);
  EXPECT_FALSE(c.converged);
  EXPECT_EQ(c.iterations, 2u);
  EXPECT_GT(c.residual, 1e-10);
}

TEST(Conductivity, OptionsThatDoNotFitAreRefused) {
  const System noWall = makeSystem({{{0, 0, 0}, 1.0}}, {1.0});
  EXPECT_THROW(computeConductivity(noWall, ConductivityOptions{}), InvalidArgument);
  const System sys = makeSystem({{{0, 0, 0.9}, 1.0}}, {1.0}, true);
  ConductivityOptions o;
  o.axis = ConductivityAxis::X; // not the substrate's normal
  EXPECT_THROW(computeConductivity(sys, o), InvalidArgument);
  o.axis = ConductivityAxis::Z; // along it: fine
  EXPECT_NO_THROW(computeConductivity(sys, o));
  ConductivityOptions b = boxAlongZ({0, 0, 1}, {1, 1, 1});
  EXPECT_THROW(computeConductivity(sys, b), InvalidArgument); // an empty slab
}
