// Periodic boundaries (deliverables 4 and 7). A periodic system is an
// infinite lattice of copies of the box: the force on a particle must be the force it feels
// in a large explicit replica of the box (3 x 3 copies across the two periodic axes, so every
// partner within half a period is present), and with no external force the total momentum of
// a periodic run is conserved (every pair force is applied as an exactly opposite pair).
//
// Tolerances: the periodic and the replica systems evaluate the same pair terms; only the
// canonical pair order (which of the two is "a") and the order of a particle's sum differ,
// i.e. a few roundings per term. Relative 1e-11 on the force of a particle with ~10 partners
// leaves orders of magnitude for cancellation; a missing or doubled partner is O(1e-1).
// Momentum: every pair force and its opposite are bitwise negatives, so the sum over the
// particles is zero up to the rounding of the sum itself, ~N eps max|F| per step; after S
// steps |P| <= S N eps max|F| dt, far below the 1e-9 relative bound used.
#include "electrodem/integrate/velocity_verlet.hpp"
#include "electrodem/sim/run.hpp"
#include "electrodem/system/system.hpp"
#include "support/random.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

using namespace electrodem;
using electrodem::test_support::Rng;

namespace {

constexpr double kHalf = 0.5; // the box is [-0.5, 0.5]^3

SpeciesTable twoSpecies() {
  SpeciesTable t;
  Species a, b;
  a.density = 2000;
  b.density = 5000;
  t.add(a);
  t.add(b);
  return t;
}

/// Particles filling the box at random (overlapping: contacts of every depth, some across
/// the faces), with random velocities and spins, radii 0.02 and 0.04.
ParticleStore boxParticles(const SpeciesTable& species, std::size_t n, std::uint64_t seed) {
  ParticleStore s;
  Rng rng{seed};
  for (std::size_t k = 0; k < n; ++k) {
    ParticleSpec p;
    p.radius = k % 5 == 0 ? 0.04 : 0.02;
    p.species = k % 5 == 0 ? 1 : 0;
    p.position = rng.inBox(kHalf);
    p.velocity = rng.inBox(0.5);
    p.angularVelocity = rng.inBox(5.0);
    p.sign = rng.uniform() < 0.3 ? -1 : 1;
    s.add(p, species);
  }
  return s;
}

ForceModel model(bool nearField) {
  ForceModel m;
  m.gravity.g = {0, 0, 0};
  m.drag.model = DragModel::None; // no external force: momentum is conserved
  m.bond.enabled = true;          // bonds from the initial overlaps: history across the faces too
  m.nearField.enabled = nearField;
  m.nearField.basis = NearFieldBasis::Mass;
  m.nearField.abar1 = 1e-3;
  m.nearField.abar2 = 1e-5;
  m.nearField.cutoff = 0.2;
  m.nearField.taper = 0.1;
  return m;
}

NeighborSettings periodicYZ() {
  NeighborSettings st;
  st.skin = 0.01;
  st.periodic.axes = {false, true, true};
  st.periodic.lo = {-kHalf, -kHalf, -kHalf};
  st.periodic.hi = {kHalf, kHalf, kHalf};
  return st;
}

class PeriodicAgainstReplica : public ::testing::TestWithParam<bool> {};

TEST_P(PeriodicAgainstReplica, ForcesEqualThoseInAnExplicitReplica) {
  const bool nearField = GetParam();
  const SpeciesTable species = twoSpecies();
  const ParticleStore box = boxParticles(species, 600, 11);
  System periodic(box, species, model(nearField), periodicYZ());
  // The replica: the box and its 8 neighbours across y and z; the central copy comes first.
  ParticleStore replica = box;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dz = -1; dz <= 1; ++dz) {
      if (dy == 0 && dz == 0) continue;
      for (std::size_t i = 0; i < box.size(); ++i) {
        ParticleSpec p;
        p.radius = box.radius(i);
        p.species = box.species(i);
        p.position = box.position(i) + Vec3{0.0, dy * 2 * kHalf, dz * 2 * kHalf};
        p.velocity = box.velocity(i);
        p.angularVelocity = box.angularVelocity(i);
        p.sign = box.sign(i);
        replica.add(p, species);
      }
    }
  NeighborSettings open;
  open.skin = 0.01;
  System explicitCopies(replica, species, model(nearField), open);
  std::size_t across = 0;
  for (std::size_t i = 0; i < box.size(); ++i)
    for (const PeriodicImage& m : periodic.interactions().contacts().images(i))
      across += m.zero() ? 0 : 1;
  ASSERT_GT(across, 10u); // the test must see contacts across the faces
  double worst = 0.0;
  for (std::size_t i = 0; i < box.size(); ++i) {
    const ParticleForce a = periodic.forceOn(i, 1e-4, EvalPoint::Trial);
    const ParticleForce b = explicitCopies.forceOn(i, 1e-4, EvalPoint::Trial);
    // A particle with no partner feels exactly nothing in both systems.
    auto rel = [](const Vec3& x, const Vec3& y) {
      return norm(y) > 0 ? norm(x - y) / norm(y) : (norm(x) > 0 ? 1.0 : 0.0);
    };
    worst = std::max({worst, rel(a.force, b.force), rel(a.moment, b.moment)});
  }
  EXPECT_LE(worst, 1e-11);
}

INSTANTIATE_TEST_SUITE_P(Forces, PeriodicAgainstReplica, ::testing::Values(false, true),
                         [](const auto& info) {
                           return info.param ? "WithNearField" : "Contacts";
                         });

TEST(Periodic, MomentumIsConservedInAFullyPeriodicRun) {
  const SpeciesTable species = twoSpecies();
  NeighborSettings st = periodicYZ();
  st.periodic.axes = {true, true, true};
  System sys(boxParticles(species, 200, 12), species, model(true), st);
  auto momentum = [&] {
    Vec3 p;
    for (std::size_t i = 0; i < sys.particles().size(); ++i)
      p += sys.particles().mass(i) * sys.particles().velocity(i);
    return p;
  };
  double scale = 0.0; // sum of |m v|: the size the rounding is relative to
  for (std::size_t i = 0; i < sys.particles().size(); ++i)
    scale += sys.particles().mass(i) * norm(sys.particles().velocity(i));
  const Vec3 p0 = momentum();
  VelocityVerlet vv(1e-5);
  advanceTo(sys, vv, 0.02);
  const Vec3 p1 = momentum();
  EXPECT_LE(norm(p1 - p0), 1e-9 * scale);
  // Particles crossed the faces (the run went through the periodic images) and were
  // wrapped back into the box, their image counts recording the crossings.
  std::size_t crossed = 0;
  for (std::size_t i = 0; i < sys.particles().size(); ++i) {
    const Vec3& r = sys.particles().position(i);
    const double slack = 1e-4; // wrapped at each step's start; the last step moves < 1e-5 m
    EXPECT_LE(std::max({std::abs(r.x), std::abs(r.y), std::abs(r.z)}), kHalf + slack);
    const auto& m = sys.particles().image(i);
    crossed += m[0] != 0 || m[1] != 0 || m[2] != 0;
  }
  EXPECT_GT(crossed, 0u);
}

} // namespace
