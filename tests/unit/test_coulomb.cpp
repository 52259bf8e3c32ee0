// Coulomb forces between the particle charges and the images of a grounded plane
// (docs/model.md §5, "Coulomb forces and a grounded substrate"): closed forms for one charge
// over the plane, two charges in open space and over it; Newton's third law in open space;
// the law in a System's forces; the scenario keys and what they refuse.
#include "electrodem/force/models/coulomb.hpp"
#include "electrodem/io/scenario.hpp"
#include "electrodem/system/system.hpp"
#include "support/random.hpp"
#include "support/scenario_text.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

using namespace electrodem;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kEps0 = 8.8541878128e-12;
// Each force is a sum of a few terms of a dozen roundings each: 1e-14 relative is round-off.
constexpr double kRel = 1e-14;

void expectNear(const Vec3& a, const Vec3& b) {
  const double scale = std::max(norm(a), norm(b));
  EXPECT_LE(norm(a - b), kRel * scale) << "(" << a.x << ", " << a.y << ", " << a.z << ") vs ("
                                       << b.x << ", " << b.y << ", " << b.z << ")";
}

CoulombLaw overPlane(double epsR = 1.0) {
  CoulombLaw law;
  law.enabled = true;
  law.relativePermittivity = epsR;
  law.groundedPlane = GroundedPlane{.point = {0.0, 0.0, -1.0}, .normal = {0.0, 0.0, 1.0}};
  return law;
}

} // namespace

// One charge q at height h over a grounded plane feels its image -q at depth h:
// F = q^2 / (16 pi eps h^2) towards the plane, whatever the medium's eps = eps_r eps0.
TEST(Coulomb, OneChargeIsPulledByItsImage) {
  for (const double epsR : {1.0, 3.5}) {
    const CoulombLaw law = overPlane(epsR);
    const double q = 2e-9, h = 0.25;
    const std::vector<Vec3> pos{{0.3, -0.1, -1.0 + h}};
    const std::vector<double> charge{q};
    const double f = q * q / (16.0 * kPi * epsR * kEps0 * h * h);
    expectNear(law.force(0, pos, charge), Vec3{0.0, 0.0, -f});
  }
}

// Two charges in open space: F_12 = k q1 q2 (r1 - r2) / |r1 - r2|^3 (like charges repel),
// and F_21 = -F_12 bit for bit (the same products of the same numbers).
TEST(Coulomb, TwoChargesInOpenSpaceObeyCoulombAndNewton) {
  CoulombLaw law;
  law.enabled = true;
  const std::vector<Vec3> pos{{0.1, 0.2, 0.3}, {-0.4, 0.5, 1.1}};
  const std::vector<double> q{3e-9, -1.5e-9};
  const Vec3 d = pos[0] - pos[1];
  const double k = 1.0 / (4.0 * kPi * kEps0);
  const Vec3 f12 = (k * q[0] * q[1] / std::pow(norm(d), 3)) * d;
  expectNear(law.force(0, pos, q), f12);
  expectNear(law.force(1, pos, q), -1.0 * f12);
  EXPECT_LT(dot(law.force(0, pos, q), d), 0.0); // unlike charges attract
  // No charge, no force; a neutral partner adds nothing.
  EXPECT_EQ(law.force(0, pos, std::vector<double>{0.0, 1e-9}), Vec3{});
}

// Two charges over the plane: each feels the other, its own image and the other's image,
// against the sum written out over the four point charges of the image problem.
TEST(Coulomb, TwoChargesOverAPlaneFeelEveryImage) {
  const CoulombLaw law = overPlane(2.0);
  const std::vector<Vec3> pos{{0.0, 0.0, -0.8}, {0.3, 0.1, -0.5}};
  const std::vector<double> q{1e-9, 4e-9};
  const double k = 1.0 / (4.0 * kPi * 2.0 * kEps0);
  const auto mirror = [](const Vec3& r) { return Vec3{r.x, r.y, -2.0 - r.z}; };
  const auto coulomb = [&](const Vec3& at, const Vec3& from, double qa, double qb) {
    const Vec3 d = at - from;
    return (k * qa * qb / std::pow(norm(d), 3)) * d;
  };
  for (std::size_t i = 0; i < 2; ++i) {
    const std::size_t j = 1 - i;
    const Vec3 expected = coulomb(pos[i], pos[j], q[i], q[j]) +
                          coulomb(pos[i], mirror(pos[i]), q[i], -q[i]) +
                          coulomb(pos[i], mirror(pos[j]), q[i], -q[j]);
    expectNear(law.force(i, pos, q), expected);
  }
  // The plane is the same all along itself: the pair's tangential forces cancel (the
  // image forces of the two mirror each other), its normal ones do not (the plane takes
  // normal momentum: both are pulled towards it).
  const Vec3 total = law.force(0, pos, q) + law.force(1, pos, q);
  EXPECT_LE(std::abs(total.x) + std::abs(total.y), kRel * norm(law.force(1, pos, q)));
  EXPECT_LT(total.z, -0.1 * norm(law.force(1, pos, q)));
}

// In a System the law is a body force: the force on a charged particle over a wall with the
// grounded substrate is the image force plus gravity, with no contact (the particle is
// above the wall).
TEST(Coulomb, ASystemAddsTheImageForceToTheBodyForces) {
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore ps;
  ParticleSpec p;
  p.position = {0.0, 0.0, 0.5};
  p.radius = 0.05;
  p.charge = 1e-6;
  ps.add(p, sp);
  ForceModel m;
  m.gravity.g = {};
  m.drag.model = DragModel::None;
  m.walls.push_back(Wall{.plane = Plane{.point = {0.0, 0.0, 0.0}, .normal = {0.0, 0.0, 1.0}}});
  m.coulomb.enabled = true;
  m.coulomb.groundedPlane = GroundedPlane{.point = {0.0, 0.0, 0.0}, .normal = {0.0, 0.0, 1.0}};
  System sys(std::move(ps), sp, m);
  std::vector<Vec3> f, mo;
  sys.computeForces(1e-6, EvalPoint::Trial, f, mo);
  const double expected = 1e-12 / (16.0 * kPi * kEps0 * 0.25);
  expectNear(f[0], Vec3{0.0, 0.0, -expected});
}

// [coulomb]: read and echoed; images of the substrate wall; refused with a periodic
// [domain], without walls, and a permittivity that is not > 0.
TEST(Coulomb, ScenarioKeysBuildTheLawAndRefuseWhatCannotWork) {
  using namespace io;
  const std::string& base = test_support::kMinimalScenario;
  const std::string wall =
      "\n[[walls]]\npoint = [0.0, 0.0, -1.0]\nnormal = [0.0, 0.0, 1.0]\nspecies = \"a\"\n";
  const std::string on = "\n[coulomb]\nenabled = true\nrelative_permittivity = 2.5\n"
                         "images = \"grounded_substrate\"\n";
  const BuiltScenario b = build(parseScenario(base + wall + on, "in.toml"));
  ASSERT_TRUE(b.model.coulomb.enabled);
  EXPECT_EQ(b.model.coulomb.relativePermittivity, 2.5);
  ASSERT_TRUE(b.model.coulomb.groundedPlane.has_value());
  EXPECT_EQ(b.model.coulomb.groundedPlane->point, (Vec3{0.0, 0.0, -1.0}));
  const std::string echoed = resolvedToml(parseScenario(base + wall + on, "in.toml"));
  EXPECT_NE(echoed.find("[coulomb]\nenabled = true\nrelative_permittivity = 2.5\n"
                        "images = \"grounded_substrate\""),
            std::string::npos)
      << echoed;
  const auto buildError = [](const std::string& text) {
    try {
      build(parseScenario(text, "in.toml"));
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    ADD_FAILURE() << "no ScenarioError for:\n" << text;
    return std::string();
  };
  const std::string noWall = buildError(base + on);
  EXPECT_NE(noWall.find("in.toml:"), std::string::npos) << noWall;
  EXPECT_NE(noWall.find("coulomb: images = \"grounded_substrate\" without a wall"),
            std::string::npos)
      << noWall;
  const std::string periodic =
      buildError(base + "\n[coulomb]\nenabled = true\n" +
                 "\n[domain]\nlo = [-1.0, -1.0, -1.0]\nhi = [1.0, 1.0, 1.0]\n"
                 "periodic = [\"x\"]\n");
  EXPECT_NE(periodic.find("coulomb: enabled = true with a periodic [domain]"), std::string::npos)
      << periodic;
  const std::string bad =
      test_support::scenarioErrorOf(base + "\n[coulomb]\nrelative_permittivity = 0.0\n");
  EXPECT_NE(bad.find("relative_permittivity"), std::string::npos) << bad;
  EXPECT_NE(bad.find("finite and > 0"), std::string::npos) << bad;
}

namespace {

/// n charges of both signs scattered in a column like the examples' (radius 1, length 8 along
/// x) above a grounded plane at x = -1.2 (or in open space), one in five neutral, with the
/// Coulomb sum chosen; the forces of one evaluation and, for the tree, each particle's bound.
struct CoulombRun {
  std::vector<Vec3> force;
  std::vector<double> bound;
};
CoulombRun coulombRun(std::size_t n, CoulombSum sum, double theta, bool plane) {
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore ps;
  test_support::Rng rng{7};
  for (std::size_t i = 0; i < n; ++i) {
    ParticleSpec p;
    p.position = rng.inColumn(-1.0);
    p.radius = 0.02;
    p.charge = i % 5 == 0 ? 0.0 : (i % 3 == 0 ? -2e-9 : 1e-9) * rng.uniform(0.5, 1.5);
    ps.add(p, sp);
  }
  ForceModel m;
  m.gravity.g = {};
  m.contacts = false;
  m.drag.model = DragModel::None;
  m.coulomb.enabled = true;
  m.coulomb.sum = sum;
  m.coulomb.theta = theta;
  if (plane)
    m.coulomb.groundedPlane = GroundedPlane{.point = {-1.2, 0.0, 0.0}, .normal = {1.0, 0.0, 0.0}};
  System sys(std::move(ps), sp, m);
  CoulombRun run;
  std::vector<Vec3> mo;
  sys.computeForces(1e-6, EvalPoint::Trial, run.force, mo);
  for (std::size_t i = 0; i < n; ++i)
    run.bound.push_back(sys.forceField().coulombErrorBound(i, sys.particles()));
  return run;
}

} // namespace

// theta = 0 accepts no group: the tree sums every pair and image, in another order than the
// direct sum, so they agree to the round-off of a sum of ~2n terms (1e-12 relative is
// generous for n = 600 and terms of both signs), and the bound is 0.
TEST(CoulombTree, ThetaZeroIsTheDirectSum) {
  for (const bool plane : {false, true}) {
    const CoulombRun direct = coulombRun(600, CoulombSum::Direct, 0.0, plane);
    const CoulombRun tree = coulombRun(600, CoulombSum::Tree, 0.0, plane);
    for (std::size_t i = 0; i < direct.force.size(); ++i) {
      EXPECT_LE(norm(tree.force[i] - direct.force[i]), 1e-12 * norm(direct.force[i]) + 1e-300)
          << "particle " << i << (plane ? " over the plane" : " in open space");
      EXPECT_EQ(tree.bound[i], 0.0);
    }
  }
}

// Each particle's error against the direct sum stays within the truncation bound the tree
// reports (CoulombLaw::groupErrorBound: the Legendre series' remainder beyond the quadrupole),
// at every opening angle, with images and mixed signs; the bound is not vacuous (it is
// reached within a factor of 1000 somewhere), and the RMS error falls with theta.
TEST(CoulombTree, TheErrorStaysWithinItsBoundAndFallsWithTheta) {
  for (const bool plane : {false, true}) {
    const CoulombRun direct = coulombRun(3000, CoulombSum::Direct, 0.0, plane);
    double previous = 0.0, previousTheta = 0.0;
    for (const double theta : {0.6, 0.35, 0.2}) {
      const CoulombRun tree = coulombRun(3000, CoulombSum::Tree, theta, plane);
      double tightest = 0.0;
      for (std::size_t i = 0; i < direct.force.size(); ++i) {
        const double err = norm(tree.force[i] - direct.force[i]);
        // Round-off of the two sums besides the truncation: 1e-12 of the force.
        EXPECT_LE(err, tree.bound[i] + 1e-12 * norm(direct.force[i]))
            << "particle " << i << ", theta " << theta;
        if (tree.bound[i] > 0.0) tightest = std::max(tightest, err / tree.bound[i]);
      }
      EXPECT_GT(tightest, 1e-2) << "theta " << theta;
      const double rms = test_support::relativeRms(tree.force, direct.force);
      if (previousTheta > 0.0) {
        EXPECT_GT(previous / rms, std::pow(previousTheta / theta, 2.5)) << "theta " << theta;
      }
      previous = rms;
      previousTheta = theta;
    }
  }
}

// [coulomb] sum and theta: read, echoed, and theta outside [0, 1) refused.
TEST(CoulombTree, ScenarioKeysChooseTheTree) {
  using namespace io;
  const std::string& base = test_support::kMinimalScenario;
  const BuiltScenario b = build(parseScenario(
      base + "\n[coulomb]\nenabled = true\nsum = \"tree\"\ntheta = 0.3\n", "in.toml"));
  EXPECT_EQ(b.model.coulomb.sum, CoulombSum::Tree);
  EXPECT_EQ(b.model.coulomb.theta, 0.3);
  const std::string bad =
      test_support::scenarioErrorOf(base + "\n[coulomb]\nenabled = true\ntheta = 1.0\n");
  EXPECT_NE(bad.find("theta"), std::string::npos) << bad;
  EXPECT_NE(bad.find("in [0, 1)"), std::string::npos) << bad;
}

// [coulomb] sum = "ewald_slab": built with a [domain] periodic along two axes and the
// substrate's images; refused, naming what is accepted, with other periodic axes, without
// images, and with the substrate's normal along a periodic axis (as any plane wall is).
TEST(CoulombEwaldSlab, ScenarioKeysBuildTheSlabAndRefuseWhatCannotWork) {
  using namespace io;
  const std::string& base = test_support::kMinimalScenario;
  const auto wall = [](const std::string& normal) {
    return "\n[[walls]]\npoint = [-1.0, 0.0, 0.0]\nnormal = " + normal + "\nspecies = \"a\"\n";
  };
  const auto domain = [](const std::string& axes) {
    return "\n[domain]\nlo = [-1.0, -1.0, -1.0]\nhi = [1.0, 1.0, 1.0]\nperiodic = " + axes + "\n";
  };
  const std::string slab = "\n[coulomb]\nenabled = true\nsum = \"ewald_slab\"\n"
                           "ewald_accuracy = 1e-6\nslab_factor = 4.0\n";
  const std::string images = "images = \"grounded_substrate\"\n";
  const BuiltScenario b = build(parseScenario(
      base + wall("[1.0, 0.0, 0.0]") + domain("[\"y\", \"z\"]") + slab + images, "in.toml"));
  EXPECT_EQ(b.model.coulomb.sum, CoulombSum::EwaldSlab);
  EXPECT_EQ(b.model.coulomb.ewaldAccuracy, 1e-6);
  EXPECT_EQ(b.model.coulomb.slabFactor, 4.0);
  const auto buildError = [](const std::string& text) {
    try {
      build(parseScenario(text, "in.toml"));
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("no ScenarioError");
  };
  const std::string one =
      buildError(base + wall("[1.0, 0.0, 0.0]") + domain("[\"y\"]") + slab + images);
  EXPECT_NE(one.find("sum = \"ewald_slab\" with 1 periodic axes"), std::string::npos) << one;
  const std::string none =
      buildError(base + wall("[1.0, 0.0, 0.0]") + domain("[\"y\", \"z\"]") + slab);
  EXPECT_NE(none.find("accepted: images = \"grounded_substrate\""), std::string::npos) << none;
  const std::string normal =
      buildError(base + wall("[0.0, 1.0, 0.0]") + domain("[\"y\", \"z\"]") + slab + images);
  EXPECT_NE(normal.find("a wall cannot cut the periodic axis y"), std::string::npos) << normal;
  const std::string tree = buildError(base + wall("[1.0, 0.0, 0.0]") + domain("[\"y\", \"z\"]") +
                                      "\n[coulomb]\nenabled = true\nsum = \"tree\"\n");
  EXPECT_NE(tree.find("accepted: sum = \"ewald_slab\""), std::string::npos) << tree;
}
