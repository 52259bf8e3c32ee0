// Unit tests of the species table (pair combination rule) and the particle store
// (docs/model.md §1, §5, §8; paper Sec. 2, (4.2)).
#include "electrodem/state/particles.hpp"
#include "electrodem/state/species.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace electrodem;

namespace {

constexpr double kPi = std::numbers::pi;
// Each derived value is a handful of multiplications/additions: 1e-14 relative is round-off.
constexpr double kRel = 1e-14;

Species speciesA() {
  Species s;
  s.name = "binder";
  s.density = 2000;
  s.kp0 = 1e7;
  s.pp = 2;
  s.damping = 1e5;
  s.kf = 1e7;
  s.muS = 0.4;
  s.muD = 0.3;
  s.knb = 1e6;
  s.pb = 2;
  s.ktb = 1e3;
  s.youngs = 1e7;
  s.poisson = 0.3;
  s.kt = 1e5;
  return s;
}

Species speciesB() {
  Species s;
  s.name = "functional";
  s.density = 5000;
  s.kp0 = 3e7;
  s.pp = 3;
  s.damping = 3e5;
  s.kf = 2e7;
  s.muS = 0.6;
  s.muD = 0.5;
  s.knb = 3e6;
  s.pb = 1;
  s.ktb = 2e3;
  s.youngs = 2e7;
  s.poisson = 0.25;
  s.kt = 3e5;
  return s;
}

} // namespace

// ------------------------------------------------------------------ species table

TEST(SpeciesTable, CombinationIsArithmeticMeanExceptHertzModulus) {
  SpeciesTable t;
  const std::size_t a = t.add(speciesA());
  const std::size_t b = t.add(speciesB());
  EXPECT_EQ(a, 0u);
  EXPECT_EQ(b, 1u);
  EXPECT_EQ(t.size(), 2u);
  EXPECT_EQ(t[1].name, "functional");
  const PairParams& p = t.pair(a, b);
  EXPECT_NEAR(p.pp, 2.5, 2.5 * kRel);
  EXPECT_NEAR(p.damping, 2e5, 2e5 * kRel);
  EXPECT_NEAR(p.kf, 1.5e7, 1.5e7 * kRel);
  EXPECT_NEAR(p.muS, 0.5, 0.5 * kRel);
  EXPECT_NEAR(p.muD, 0.4, 0.4 * kRel);
  EXPECT_NEAR(p.knb, 2e6, 2e6 * kRel);
  EXPECT_NEAR(p.pb, 1.5, 1.5 * kRel);
  EXPECT_NEAR(p.ktb, 1.5e3, 1.5e3 * kRel);
  EXPECT_NEAR(p.kt, 2e5, 2e5 * kRel);
  // 1/E* = (1 - 0.09)/1e7 + (1 - 0.0625)/2e7 = 9.1e-8 + 4.6875e-8 = 1.37875e-7.
  EXPECT_NEAR(p.youngsStar, 1.0 / 1.37875e-7, 1.0 / 1.37875e-7 * kRel);
  // Like pairs: the mean of equal values is the value; E* = E / (2 (1 - nu^2)).
  const PairParams& aa = t.pair(a, a);
  EXPECT_EQ(aa.damping, 1e5);
  EXPECT_EQ(aa.muS, 0.4);
  EXPECT_NEAR(aa.youngsStar, 1e7 / (2 * 0.91), 1e7 / 1.82 * kRel);
  // Symmetric.
  const PairParams& ba = t.pair(b, a);
  EXPECT_EQ(ba.damping, p.damping);
  EXPECT_EQ(ba.youngsStar, p.youngsStar);
  EXPECT_EQ(ba.muD, p.muD);
}

TEST(SpeciesTable, CombineIsTheStaticRule) {
  const PairParams p = SpeciesTable::combine(speciesA(), speciesB());
  SpeciesTable t;
  t.add(speciesA());
  t.add(speciesB());
  EXPECT_EQ(p.kf, t.pair(0, 1).kf);
  EXPECT_EQ(p.youngsStar, t.pair(0, 1).youngsStar);
}

TEST(SpeciesTable, SetPairOverridesSymmetricallyAndSurvivesLaterAdds) {
  SpeciesTable t;
  t.add(speciesA());
  t.add(speciesB());
  const PairParams custom{.pp = 2.0,
                          .damping = 42.0,
                          .kf = 43.0,
                          .muS = 0.9,
                          .muD = 0.8,
                          .knb = 44.0,
                          .pb = 2.0,
                          .ktb = 45.0,
                          .kt = 46.0,
                          .youngsStar = 47.0};
  t.setPair(1, 0, custom);
  for (auto [i, j] : {std::pair<std::size_t, std::size_t>{0, 1}, {1, 0}}) {
    EXPECT_EQ(t.pair(i, j).damping, 42.0);
    EXPECT_EQ(t.pair(i, j).kf, 43.0);
    EXPECT_EQ(t.pair(i, j).muS, 0.9);
    EXPECT_EQ(t.pair(i, j).youngsStar, 47.0);
  }
  // The like pairs are untouched.
  EXPECT_EQ(t.pair(0, 0).damping, 1e5);
  EXPECT_EQ(t.pair(1, 1).damping, 3e5);
  // A third species rebuilds the matrix; the override must persist.
  Species c = speciesA();
  c.name = "third";
  c.damping = 7e5;
  t.add(c);
  EXPECT_EQ(t.pair(0, 1).damping, 42.0);
  EXPECT_EQ(t.pair(1, 0).damping, 42.0);
  EXPECT_NEAR(t.pair(0, 2).damping, 4e5, 4e5 * kRel);
  EXPECT_NEAR(t.pair(2, 1).damping, 5e5, 5e5 * kRel);
}

// ------------------------------------------------------------------ particle store

TEST(ParticleStore, AddDerivesMassAndInertia) {
  SpeciesTable t;
  t.add(speciesA()); // rho = 2000
  t.add(speciesB()); // rho = 5000
  ParticleStore s;
  ParticleSpec small;
  small.position = {1, 2, 3};
  small.velocity = {-1, 0, 0};
  small.angularVelocity = {0, 0, 5};
  small.radius = 0.05;
  small.species = 0;
  small.charge = 1e-3;
  small.sign = -1;
  small.temperature = 350;
  ParticleSpec large;
  large.radius = 0.2;
  large.species = 1;
  EXPECT_EQ(s.add(small, t), 0u);
  EXPECT_EQ(s.add(large, t), 1u);
  ASSERT_EQ(s.size(), 2u);
  // m = rho (4/3) pi R^3: 2000 * 4/3 pi * 1.25e-4 = pi/3; I = (2/5) m R^2.
  EXPECT_NEAR(s.mass(0), kPi / 3.0, kPi / 3.0 * kRel);
  EXPECT_NEAR(s.inertia(0), 0.4 * (kPi / 3.0) * 0.0025, kPi * 1e-3 * kRel);
  // 5000 * 4/3 pi * 8e-3 = 160 pi / 3.
  EXPECT_NEAR(s.mass(1), 160.0 * kPi / 3.0, 160.0 * kPi / 3.0 * kRel);
  EXPECT_NEAR(s.inertia(1), 0.4 * 160.0 * kPi / 3.0 * 0.04, 3 * kRel);
  // The rest of the spec is stored as given.
  EXPECT_EQ(s.position(0), (Vec3{1, 2, 3}));
  EXPECT_EQ(s.velocity(0), (Vec3{-1, 0, 0}));
  EXPECT_EQ(s.angularVelocity(0), (Vec3{0, 0, 5}));
  EXPECT_EQ(s.radius(0), 0.05);
  EXPECT_EQ(s.species(1), 1u);
  EXPECT_EQ(s.charge(0), 1e-3);
  EXPECT_EQ(s.sign(0), -1);
  EXPECT_EQ(s.sign(1), +1);
  EXPECT_EQ(s.temperature(0), 350.0);
  EXPECT_EQ(s.temperature(1), 300.0); // default Theta (docs/model.md §8)
  EXPECT_EQ(s.radii().size(), 2u);
  EXPECT_EQ(s.masses()[1], s.mass(1));
}

TEST(ParticleStore, ExplicitMassOverridesDensity) {
  SpeciesTable t;
  t.add(speciesA());
  ParticleStore s;
  ParticleSpec p;
  p.radius = 0.1;
  p.mass = 2.5;
  s.add(p, t);
  EXPECT_EQ(s.mass(0), 2.5);
  EXPECT_NEAR(s.inertia(0), 0.4 * 2.5 * 0.01, 0.01 * kRel);
}

TEST(ParticleStore, AssignChargesForEachRule) {
  SpeciesTable t;
  t.add(speciesA());
  ParticleStore s;
  for (double r : {0.05, 0.2}) {
    ParticleSpec p;
    p.radius = r;
    s.add(p, t);
  }
  assignCharges(s, ChargeRule::PerParticle, 1e-4);
  EXPECT_EQ(s.charge(0), 1e-4);
  EXPECT_EQ(s.charge(1), 1e-4);
  assignCharges(s, ChargeRule::PerUnitMass, 100.0);
  EXPECT_NEAR(s.charge(0), 100.0 * s.mass(0), 100.0 * s.mass(0) * kRel);
  EXPECT_NEAR(s.charge(1), 100.0 * s.mass(1), 100.0 * s.mass(1) * kRel);
  // The paper's default: per unit surface area, qbar = 100 (docs/model.md §5): q = 100 * 4 pi R^2.
  assignCharges(s, ChargeRule::PerUnitArea, 100.0);
  EXPECT_NEAR(s.charge(0), kPi, kPi * kRel);           // 100 * 4 pi * 0.0025
  EXPECT_NEAR(s.charge(1), 16 * kPi, 16 * kPi * kRel); // 100 * 4 pi * 0.04
}

TEST(ParticleStore, EnergyAndMomentumHelpers) {
  SpeciesTable t;
  t.add(speciesA());
  ParticleStore s;
  ParticleSpec a;
  a.position = {1, 0, 0};
  a.velocity = {0, 2, 0};
  a.angularVelocity = {0, 0, 3};
  a.radius = 0.1;
  a.mass = 2.0;
  ParticleSpec b;
  b.position = {0, 0, 2};
  b.velocity = {1, -1, 1};
  b.angularVelocity = {1, 0, 0};
  b.radius = 0.2;
  b.mass = 0.5;
  s.add(a, t);
  s.add(b, t);
  const double ia = 0.4 * 2.0 * 0.01, ib = 0.4 * 0.5 * 0.04; // both 0.008
  // KE = 1/2 (2 * 4 + 0.5 * 3) = 4.75; rotational = 1/2 (0.008 * 9 + 0.008 * 1) = 0.04.
  EXPECT_NEAR(translationalKineticEnergy(s), 4.75, 4.75 * kRel);
  EXPECT_NEAR(rotationalKineticEnergy(s), 0.5 * (ia * 9 + ib), 0.04 * kRel);
  EXPECT_NEAR(rotationalKineticEnergy(s), 0.04, 0.04 * kRel);
  // The energies are exact sums: shares in either order give the same bits.
  ExactSum ta, ra, tb, rb;
  addKineticEnergies(s, std::vector<std::uint8_t>{0, 1}, ta, ra);
  addKineticEnergies(s, std::vector<std::uint8_t>{1, 0}, ta, ra);
  addKineticEnergies(s, {}, tb, rb);
  EXPECT_EQ(ta.value(), translationalKineticEnergy(s));
  EXPECT_EQ(tb.value(), translationalKineticEnergy(s));
  EXPECT_EQ(ra.value(), rotationalKineticEnergy(s));
  EXPECT_EQ(rb.value(), rotationalKineticEnergy(s));
  // p = 2 (0, 2, 0) + 0.5 (1, -1, 1) = (0.5, 3.5, 0.5).
  const Vec3 p = linearMomentum(s);
  EXPECT_NEAR(p.x, 0.5, kRel);
  EXPECT_NEAR(p.y, 3.5, 4 * kRel);
  EXPECT_NEAR(p.z, 0.5, kRel);
  // L = r_a x m v_a + I_a w_a + r_b x m v_b + I_b w_b
  //   = (1,0,0) x (0,4,0) + (0,0,0.024) + (0,0,2) x (0.5,-0.5,0.5) + (0.008,0,0)
  //   = (0,0,4) + (0,0,0.024) + (1,1,0) + (0.008,0,0) = (1.008, 1, 4.024).
  const Vec3 l = angularMomentum(s);
  EXPECT_NEAR(l.x, 1.008, 4 * kRel);
  EXPECT_NEAR(l.y, 1.0, 4 * kRel);
  EXPECT_NEAR(l.z, 4.024, 16 * kRel);
}

TEST(ParticleStore, EmptyStoreHasZeroObservables) {
  const ParticleStore s;
  EXPECT_EQ(s.size(), 0u);
  EXPECT_EQ(translationalKineticEnergy(s), 0.0);
  EXPECT_EQ(rotationalKineticEnergy(s), 0.0);
  EXPECT_EQ(linearMomentum(s), Vec3{});
  EXPECT_EQ(angularMomentum(s), Vec3{});
}
