// Physics test: bonding (docs/model.md §4, paper (2.12)-(2.13); history rule §12.4). A bond is
// made on an accepted state with eps > eps_crit, persists while the pair stays in contact
// (delta > 0, also below eps_crit) and across interaction-list rebuilds, adds the adhesive
// force K_nb eps^p_b A n (towards the partner), and breaks once delta <= 0. Walls bond alike.
#include "electrodem/integrate/implicit_staggered.hpp"
#include "electrodem/sim/run.hpp"
#include "support/solver_variant.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

using namespace electrodem;
using electrodem::test_support::testImplicitParams;

namespace {

constexpr double kR = 0.05;      // radius of the bonding particles
constexpr double kEpsCrit = 0.1; // the default critical strain (docs/model.md §4)
constexpr double kDt = 2.5e-6;   // dt_0
// K_p,ij after thermal softening at 300 K, taken literally (§12.8): 1e7 exp(0.4).
const double kKp = 1.0e7 * std::exp(-1.0 * (300.0 / 500.0 - 1.0));
constexpr double kKnb = 1.0e6; // the default K_nb (docs/model.md §10)

ForceModel quietModel() {
  ForceModel m;
  m.drag.model = DragModel::None; // internal forces only, unless a test adds a field
  m.gravity.g = {};               // (the core default is the paper's -9.81 m/s^2)
  return m;
}

/// Pair 0-1 along x at the given strain eps = delta / (2R), plus `extra` bystanders far away.
System pairAt(double eps, const Vec3& v0, const Vec3& v1, const ForceModel& m = quietModel(),
              NeighborSettings nb = {}, int extra = 0, double charge = 0.0) {
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore ps;
  const double d = 2 * kR * (1 - eps);
  ps.add({{0.0, 0.0, 0.0}, v0, {}, kR, 0, charge}, sp);
  ps.add({{d, 0.0, 0.0}, v1, {}, kR, 0, -charge}, sp);
  for (int k = 0; k < extra; ++k) ps.add({{5.0 + 0.3 * k, 2.0, 0.0}, {0.0, 1.0, 0.0}, {}, kR}, sp);
  return System(std::move(ps), sp, m, nb);
}

ContactGeometry geometry(const System& sys, std::size_t a = 0, std::size_t b = 1) {
  const auto& s = sys.particles();
  return pairGeometry(s.position(a), s.radius(a), s.position(b), s.radius(b));
}

bool bonded(const System& sys, std::size_t a = 0, std::size_t b = 1) {
  const ContactHistory* h = sys.history().findPair(a, b);
  return h && h->bonded;
}

bool wallBonded(const System& sys, std::size_t i = 0, std::size_t w = 0) {
  const ContactHistory* h = sys.history().findWall(i, w);
  return h && h->bonded;
}

/// Runs a head-on collision of two particles (speed each) and checks the bond rule on every
/// accepted state; returns the largest strain seen.
struct CollisionLog {
  double maxEps = 0.0;
  int bondedSteps = 0, bondedBelowCrit = 0, separatedSteps = 0;
  bool everBonded = false, brokeAfterBond = false;
};

CollisionLog collide(double speed, double tEnd) {
  // Start 5 mm apart, approaching along x; spins and an oblique offset would only add friction.
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore ps;
  ps.add({{0.0, 0.0, 0.0}, {speed, 0.0, 0.0}, {}, kR}, sp);
  ps.add({{2 * kR + 0.005, 0.0, 0.0}, {-speed, 0.0, 0.0}, {}, kR}, sp);
  System sys(std::move(ps), sp, quietModel());
  ImplicitStaggered integ(testImplicitParams());
  CollisionLog log;
  bool wasBonded = false, madeAlready = false;
  advanceTo(sys, integ, tEnd, [&](const System& s, const StepRecord& r) {
    const ContactGeometry g = geometry(s);
    log.maxEps = std::max(log.maxEps, g.eps);
    const bool b = bonded(s);
    // Made on the first accepted state with eps > eps_crit (not before).
    if (g.eps > kEpsCrit) {
      EXPECT_TRUE(b) << "t = " << r.t << ", eps = " << g.eps;
    }
    if (!madeAlready && g.eps <= kEpsCrit) {
      EXPECT_FALSE(b) << "bond before eps_crit, t = " << r.t;
    }
    madeAlready = madeAlready || b;
    // Persists while in contact, also below eps_crit; broken (forgotten) once delta <= 0.
    if (wasBonded && g.delta > 0) {
      EXPECT_TRUE(b) << "bond lost in contact, t = " << r.t;
    }
    if (g.delta <= 0) {
      EXPECT_EQ(s.history().findPair(0, 1), nullptr) << "t = " << r.t;
      ++log.separatedSteps;
      if (wasBonded) log.brokeAfterBond = true;
    }
    if (b) {
      ++log.bondedSteps;
      if (g.eps < kEpsCrit) ++log.bondedBelowCrit;
    }
    log.everBonded = log.everBonded || b;
    wasBonded = b;
  });
  return log;
}

} // namespace

// ---------------------------------------------------------------- activation

TEST(Bonds, ActivationThresholdOnAcceptedState) {
  // Static pairs just above and just below eps_crit (1e-3 relative margin; one step of dt_0
  // moves them apart by ~F dt^2/m ~ 1e-9 m, i.e. ~1e-8 in eps, far inside the margin).
  for (const double eps : {kEpsCrit * 1.001, kEpsCrit * 0.999, 0.5 * kEpsCrit}) {
    System sys = pairAt(eps, {}, {});
    // The initial state counts as accepted: a pair that starts above eps_crit is
    // bonded in the first step already.
    EXPECT_EQ(bonded(sys), eps > kEpsCrit) << "before the first step, eps = " << eps;
    ImplicitStaggered integ(testImplicitParams());
    integ.step(sys, 1.0);
    const double after = geometry(sys).eps;
    EXPECT_NEAR(after, eps, 1e-6);
    EXPECT_EQ(bonded(sys), eps > kEpsCrit) << "eps = " << eps;
    EXPECT_EQ(sys.history().bondCount(), eps > kEpsCrit ? 1u : 0u);
  }
}

TEST(Bonds, FastCollisionBondsThenBreaksOnSeparation) {
  // 2 x 3 m/s head on: the kinetic energy (~9 J) is far above the ~0.6 J of contact work to
  // reach eps = 0.1 (with dissipation), so the strain passes eps_crit.
  const CollisionLog log = collide(3.0, 0.03);
  std::printf("fast: max eps %.4f, bonded steps %d (below eps_crit %d), separated steps %d\n",
              log.maxEps, log.bondedSteps, log.bondedBelowCrit, log.separatedSteps);
  EXPECT_GT(log.maxEps, kEpsCrit);
  EXPECT_TRUE(log.everBonded);
  // Since K_nb < K_p the bonded contact still repels (by (K_p - K_nb) eps^2 A): the pair
  // rebounds, passes below eps_crit still bonded, and the bond breaks when they separate.
  EXPECT_GT(log.bondedBelowCrit, 0);
  EXPECT_TRUE(log.brokeAfterBond);
}

TEST(Bonds, SlowCollisionStaysBelowEpsCritAndDoesNotBond) {
  // 2 x 0.3 m/s: ~0.1 J, far below the work needed to reach eps_crit.
  const CollisionLog log = collide(0.3, 0.03);
  std::printf("slow: max eps %.4f\n", log.maxEps);
  EXPECT_GT(log.maxEps, 0.01); // they did collide
  EXPECT_LT(log.maxEps, kEpsCrit);
  EXPECT_FALSE(log.everBonded);
  EXPECT_GT(log.separatedSteps, 0); // and rebounded
}

// ---------------------------------------------------------------- adhesive force

TEST(Bonds, AdhesiveForceMatchesHandComputation) {
  // At rest (no dissipation, no friction): F on 0 along n = (-K_p + K_nb) eps^2 A (2.3), (2.12).
  // Round-off: a few products and one sum, ~1e-15 relative; 1e-12 is far from any wrong factor.
  const double eps = 0.12;
  System sys = pairAt(eps, {}, {});
  sys.commitHistory(kDt); // the accepted-state rule, applied to this state
  ASSERT_TRUE(bonded(sys));
  const ContactGeometry g = geometry(sys);
  const double a2 = kR * g.delta - 0.25 * g.delta * g.delta; // equal spheres: L = d/2 (A.1)
  EXPECT_NEAR(g.area, std::numbers::pi * a2, 1e-14);
  const double expected = (-kKp + kKnb) * g.eps * g.eps * g.area;
  const Vec3 f = sys.forceOn(0, kDt, EvalPoint::Trial).force;
  EXPECT_NEAR(f.x, expected, 1e-12 * std::abs(expected));
  EXPECT_EQ(f.y, 0.0);
  EXPECT_EQ(f.z, 0.0);
  // The same pair unbonded feels the repulsion alone: the difference is the adhesion.
  System plain = pairAt(eps, {}, {});
  plain.history().clear(); // bonded from the start: unbond it by hand
  ASSERT_FALSE(bonded(plain));
  const Vec3 fp = plain.forceOn(0, kDt, EvalPoint::Trial).force;
  EXPECT_NEAR(f.x - fp.x, kKnb * g.eps * g.eps * g.area, 1e-12 * kKp * g.eps * g.eps * g.area);
}

// ---------------------------------------------------------------- persistence

TEST(Bonds, PersistsAcrossInteractionListRebuilds) {
  // A bonded pair held together by opposite charges in a uniform field (zero net external
  // force) translates at 1 m/s with a tiny skin (1 mm), so the lists rebuild every ~0.5 mm of
  // travel; bystanders move too. The bond must survive every rebuild and keep acting.
  const double eps0 = 0.12;
  ForceModel m = quietModel();
  m.lorentz.electric = {100.0, 0.0, 0.0};
  // Equilibrium of the bonded pair at eps0: (K_p - K_nb) eps0^2 A(eps0) = q E.
  const double delta0 = 2 * kR * eps0;
  const double area0 = std::numbers::pi * (kR * delta0 - 0.25 * delta0 * delta0);
  const double q = (kKp - kKnb) * eps0 * eps0 * area0 / 100.0;
  const Vec3 v{1.0, 0.5, 0.0};
  System sys = pairAt(eps0, v, v, m, {NeighborMethod::CellList, 0.001}, 10, q);
  sys.commitHistory(kDt);
  ASSERT_TRUE(bonded(sys));
  // Force a rebuild right away by moving the bystanders far: the bond is untouched.
  const std::size_t builds0 = sys.interactions().contacts().stats().builds;
  for (std::size_t i = 2; i < sys.particles().size(); ++i) sys.particles().position(i).z += 50.0;
  sys.updateLists();
  EXPECT_EQ(sys.interactions().contacts().stats().builds, builds0 + 1);
  EXPECT_TRUE(bonded(sys));

  ImplicitStaggered integ(testImplicitParams());
  int steps = 0;
  advanceTo(sys, integ, 0.05, [&](const System& s, const StepRecord& r) {
    ++steps;
    EXPECT_TRUE(bonded(s)) << "bond lost at t = " << r.t;
  });
  const std::size_t builds = sys.interactions().contacts().stats().builds - builds0;
  // The pair travelled ~0.056 m: >= 50 rebuilds with skin/2 = 0.5 mm.
  EXPECT_GE(builds, 50u);
  // Still at the bonded equilibrium: without the adhesion the equilibrium strain would be
  // (K_p / (K_p - K_nb))^(1/3) ~ 1.023 times larger (F ~ eps^3 at small eps), so a lost
  // adhesion would show as a 2% shift. Tolerance: the start is the equilibrium, the solver
  // error per step is ~TOL = 1e-5 relative in the displacement; 1e-3 is 20x below the shift.
  const double eps = geometry(sys).eps;
  std::printf("rebuilds %zu in %d steps, eps %.6f (bonded equilibrium %.6f)\n", builds, steps, eps,
              eps0);
  EXPECT_NEAR(eps, eps0, 1e-3 * eps0);
  EXPECT_EQ(sys.history().bondCount(), 1u);
}

TEST(Bonds, SeparatingPairBreaksOnceDeltaNonPositive) {
  // Bonded at eps = 0.12, then pulled apart at 2 x 1 m/s.
  System sys = pairAt(0.12, {-1.0, 0.0, 0.0}, {1.0, 0.0, 0.0});
  sys.commitHistory(kDt);
  ASSERT_TRUE(bonded(sys));
  ImplicitStaggered integ(testImplicitParams());
  bool broke = false;
  int bondedInContact = 0;
  advanceTo(sys, integ, 0.02, [&](const System& s, const StepRecord& r) {
    const ContactGeometry g = geometry(s);
    if (g.delta > 0) {
      EXPECT_TRUE(bonded(s)) << "broken while still in contact, t = " << r.t << ", eps " << g.eps;
      ++bondedInContact;
    } else {
      EXPECT_EQ(s.history().findPair(0, 1), nullptr) << "t = " << r.t;
      broke = true;
    }
  });
  EXPECT_GT(bondedInContact, 0);
  EXPECT_TRUE(broke);
  EXPECT_EQ(sys.history().bondCount(), 0u);
}

// ---------------------------------------------------------------- walls

TEST(Bonds, WallBondActivationAndAdhesion) {
  // Particle pressed into the plane x = 0 (normal +x): eps = delta / R (§7).
  for (const double eps : {0.12, 0.08}) {
    SpeciesTable sp;
    sp.add(Species{});
    ParticleStore ps;
    ps.add({{kR * (1 - eps), 0.0, 0.0}, {}, {}, kR}, sp);
    ForceModel m = quietModel();
    m.walls.push_back(Wall{.plane = Plane{.point = {0.0, 0.0, 0.0}, .normal = {1.0, 0.0, 0.0}}});
    System sys(std::move(ps), sp, m);
    // Bonded before the first step: at rest the force is already the bonded one,
    // (K_p - K_nb) eps^2 A; unbonded it is K_p eps^2 A.
    EXPECT_EQ(wallBonded(sys), eps > kEpsCrit) << "before the first step, eps = " << eps;
    {
      const ContactGeometry g0 = planeGeometry(sys.particles().position(0), kR, m.walls[0].plane);
      const double k = eps > kEpsCrit ? kKp - kKnb : kKp;
      EXPECT_NEAR(sys.forceOn(0, kDt, EvalPoint::Trial).force.x, k * g0.eps * g0.eps * g0.area,
                  1e-12 * kKp * g0.eps * g0.eps * g0.area);
    }
    ImplicitStaggered integ(testImplicitParams());
    integ.step(sys, 1.0);
    EXPECT_EQ(wallBonded(sys), eps > kEpsCrit) << "eps = " << eps;
    if (eps > kEpsCrit) {
      // F along +x (away from the wall) = (K_p - K_nb) eps^2 A, A = pi (R^2 - (R - delta)^2).
      const ContactGeometry g = planeGeometry(sys.particles().position(0), kR, m.walls[0].plane);
      const double area = std::numbers::pi * (kR * kR - (kR - g.delta) * (kR - g.delta));
      EXPECT_NEAR(g.area, area, 1e-14);
      const Vec3 f = sys.forceOn(0, kDt, EvalPoint::Trial).force;
      // The particle now moves (velocity from one step): dissipation c A |v| adds to the force;
      // subtract it by hand (c = 1e5, contact-point velocity = v since the wall is at rest).
      const double vx = sys.particles().velocity(0).x;
      const double expected = (kKp - kKnb) * g.eps * g.eps * area - 1.0e5 * area * vx;
      EXPECT_NEAR(f.x, expected, 1e-12 * kKp * g.eps * g.eps * area);
    }
  }
}

TEST(Bonds, WallBondPersistsWhilePressedAndBreaksOnLeaving) {
  // A particle hits the wall at 4 m/s: the strain passes eps_crit, a wall bond forms, the
  // (net repulsive) contact throws it back, the bond persists in contact and breaks on leaving.
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore ps;
  ps.add({{kR + 0.002, 0.0, 0.0}, {-4.0, 0.0, 0.0}, {}, kR}, sp);
  ForceModel m = quietModel();
  m.walls.push_back(Wall{.plane = Plane{.point = {0.0, 0.0, 0.0}, .normal = {1.0, 0.0, 0.0}}});
  System sys(std::move(ps), sp, m);
  ImplicitStaggered integ(testImplicitParams());
  double maxEps = 0.0;
  bool was = false, everBonded = false, broke = false;
  advanceTo(sys, integ, 0.03, [&](const System& s, const StepRecord& r) {
    const ContactGeometry g = planeGeometry(s.particles().position(0), kR, m.walls[0].plane);
    maxEps = std::max(maxEps, g.eps);
    const bool b = wallBonded(s);
    if (g.eps > kEpsCrit) {
      EXPECT_TRUE(b) << "t = " << r.t;
    }
    if (was && g.delta > 0) {
      EXPECT_TRUE(b) << "wall bond lost in contact, t = " << r.t;
    }
    if (g.delta <= 0) {
      EXPECT_EQ(s.history().findWall(0, 0), nullptr);
      broke = broke || was;
    }
    everBonded = everBonded || b;
    was = b;
  });
  std::printf("wall impact: max eps %.4f\n", maxEps);
  EXPECT_GT(maxEps, kEpsCrit);
  EXPECT_TRUE(everBonded);
  EXPECT_TRUE(broke);
  EXPECT_GT(sys.particles().velocity(0).x, 0.0); // rebounded
}
