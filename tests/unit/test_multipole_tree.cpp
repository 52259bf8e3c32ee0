// The Barnes-Hut near-field sum against the direct all-pairs sum: exact at
// theta = 0, and with moments to the quadrupole an error that falls as theta^3.
#include "electrodem/neighbor/multipole_tree.hpp"
#include "electrodem/system/system.hpp"

#include "support/random.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

using namespace electrodem;
using test_support::relativeRms;

namespace {

/// Near-field forces only (no contacts, walls, gravity, drag): the paper's mass-based law over
/// all pairs, on n particles scattered in a column like the examples' (radius 1, length 8).
std::vector<Vec3> nearFieldForces(std::size_t n, NearFieldSum sum, double theta,
                                  bool mixedSigns = false) {
  SpeciesTable sp;
  sp.add(Species{});
  test_support::Rng rng{11};
  ParticleStore ps;
  for (std::size_t i = 0; i < n; ++i) {
    ParticleSpec p;
    p.position = rng.inColumn(-0.5);
    p.radius = i % 20 == 0 ? 0.2 : 0.05;
    p.sign = mixedSigns && i % 3 == 0 ? -1 : 1;
    ps.add(p, sp);
  }
  ForceModel m;
  m.gravity.g = {}; // none (the core default is the paper's -9.81 m/s^2)
  m.contacts = false;
  m.drag.model = DragModel::None;
  m.nearField.enabled = true;
  m.nearField.cutoff = std::numeric_limits<double>::infinity(); // the tree sums all pairs
  m.nearField.taper = 0.0;
  m.nearField.sum = sum;
  m.nearField.theta = theta;
  System sys(std::move(ps), sp, m);
  std::vector<Vec3> f, mom;
  sys.computeForces(1e-4, EvalPoint::Trial, f, mom);
  return f;
}

} // namespace

TEST(MultipoleTree, ThetaZeroIsTheDirectSum) {
  // theta = 0 opens every node: the same pairs as the direct sum, in another order, so they
  // agree to rounding (a few ulps of the largest terms, 1e-12 relative is generous).
  const auto exact = nearFieldForces(600, NearFieldSum::Direct, 0.0);
  const auto tree = nearFieldForces(600, NearFieldSum::Tree, 0.0);
  EXPECT_LT(relativeRms(tree, exact), 1e-12);
}

TEST(MultipoleTree, QuadrupoleErrorFallsAsThetaCubed) {
  const auto exact = nearFieldForces(2000, NearFieldSum::Direct, 0.0);
  const double e50 = relativeRms(nearFieldForces(2000, NearFieldSum::Tree, 0.5), exact);
  const double e25 = relativeRms(nearFieldForces(2000, NearFieldSum::Tree, 0.25), exact);
  // Moments up to the quadrupole make the expansion exact to second order in h/D; the first
  // neglected (octupole) term has relative size ~ (h/D)^3 < theta^3, so halving theta divides
  // the error by about 8. Allow 5 (the set of accepted nodes changes discretely with theta).
  EXPECT_LT(e50, 0.5 * 0.5 * 0.5);
  EXPECT_GT(e50, 0.0);
  EXPECT_LT(e25, e50 / 5.0) << "theta 0.5: " << e50 << ", theta 0.25: " << e25;
}

TEST(MultipoleTree, MixedSignsConvergeToo) {
  // With both signs c_i the |s|-weighted centre leaves a dipole moment, which the expansion
  // carries; the error still falls at least as theta^2 (x16 for theta / 4).
  const auto exact = nearFieldForces(1000, NearFieldSum::Direct, 0.0, true);
  const double e50 = relativeRms(nearFieldForces(1000, NearFieldSum::Tree, 0.5, true), exact);
  const double e12 = relativeRms(nearFieldForces(1000, NearFieldSum::Tree, 0.125, true), exact);
  EXPECT_LT(e12, e50 / 16.0) << e50 << " " << e12;
}

TEST(MultipoleTree, EveryParticleIsSummedOnceAtThetaZero) {
  // Unit measures and a counting "force": the leaves and groups together hold every other
  // particle exactly once.
  test_support::Rng rng{3};
  std::vector<Vec3> pos(300);
  for (Vec3& r : pos) r = rng.inBox(1.0);
  pos[7] = pos[8]; // coincident particles must not break the build
  const std::vector<double> s(pos.size(), 1.0);
  for (double theta : {0.0, 0.7}) {
    MultipoleTree tree(theta, 4);
    tree.build(pos, s);
    for (std::size_t i = 0; i < pos.size(); ++i) {
      double seen = 0.0;
      tree.visit(
          i, pos[i],
          [&](std::span<const std::uint32_t> leaf) {
            for (const std::uint32_t j : leaf) seen += j == i ? 0.0 : 1.0;
          },
          [&](const MultipoleTree::Node& node) { seen += node.measure; });
      ASSERT_EQ(seen, static_cast<double>(pos.size() - 1)) << "theta " << theta << " i " << i;
    }
  }
}
