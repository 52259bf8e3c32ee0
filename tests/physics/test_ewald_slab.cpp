// The Ewald sum of a slab periodic along two axes (docs/model.md §5, "The periodic slab"),
// with the images of a grounded substrate: against the lattice sum of one charge over the
// plane written out, translation invariance along the periodic axes, and its convergence
// with the accuracy and the slab factor.
#include "electrodem/force/models/coulomb.hpp"
#include "electrodem/system/system.hpp"

#include "support/random.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace electrodem;

namespace {

constexpr double kPi = std::numbers::pi;

/// Charges over a grounded plane z = 0 in a box periodic along x and y (period L).
System slabSystem(const std::vector<Vec3>& positions, const std::vector<double>& charges, double L,
                  double accuracy, double slabFactor = 3.0) {
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore ps;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    ParticleSpec p;
    p.position = positions[i];
    p.radius = 1e-3;
    p.charge = charges[i];
    ps.add(p, sp);
  }
  ForceModel m;
  m.gravity.g = {};
  m.contacts = false;
  m.drag.model = DragModel::None;
  m.coulomb.enabled = true;
  m.coulomb.sum = CoulombSum::EwaldSlab;
  m.coulomb.ewaldAccuracy = accuracy;
  m.coulomb.slabFactor = slabFactor;
  m.coulomb.groundedPlane = GroundedPlane{.point = {0, 0, 0}, .normal = {0, 0, 1}};
  NeighborSettings ns;
  ns.periodic.axes = {true, true, false};
  ns.periodic.lo = {0.0, 0.0, -1.0};
  ns.periodic.hi = {L, L, 1.0};
  return System(std::move(ps), sp, m, ns);
}

std::vector<Vec3> forces(System& sys) {
  std::vector<Vec3> f, mo;
  sys.computeForces(1e-6, EvalPoint::Trial, f, mo);
  return f;
}

} // namespace

// One charge q at height h over the plane, periodic with period L: its image pulls it down by
// k q^2 / (4 h^2), and every copy of the pair (q at h, -q at -h) at the lattice points R adds
// the field of the copy of the image, k q 2h / (R^2 + 4h^2)^(3/2) towards the plane (a copy
// of the charge, at the same height, pulls along the plane only, and those cancel). Summed
// out to |m| <= 400 with the rest as its integral (the tail of 1/R^3 is smooth: its error is
// below 1e-9 of the force); the Ewald sum at accuracy 1e-12 agrees to 1e-9 relative. Also
// the force along the plane vanishes (symmetry) to 1e-12 of it.
TEST(EwaldSlab, OneChargeOverThePlaneIsTheImageLatticeSum) {
  const double L = 1.0, h = 0.05, q = 1e-9;
  System sys = slabSystem({{0.3, 0.4, h}}, {q}, L, 1e-12);
  const Vec3 f = forces(sys)[0];
  const double k = 1.0 / (4.0 * kPi * kVacuumPermittivity);
  double lattice = 0.0;
  const int M = 400;
  for (int a = -M; a <= M; ++a)
    for (int b = -M; b <= M; ++b) {
      if (a == 0 && b == 0) continue;
      if (a * a + b * b > M * M) continue;
      const double r2 = (a * a + b * b) * L * L;
      lattice += 2.0 * h / std::pow(r2 + 4.0 * h * h, 1.5);
    }
  // The tail beyond R = M L: integral of 2 pi R dR / L^2 * 2h / R^3 = 4 pi h / (M L^3).
  lattice += 4.0 * kPi * h / (M * L * L * L);
  const double expected = k * q * q * (1.0 / (4.0 * h * h) + lattice);
  EXPECT_NEAR(f.z, -expected, 1e-9 * expected);
  EXPECT_LE(std::hypot(f.x, f.y), 1e-12 * expected);
  // The copies add 9.0 (2h / L^3) (the square lattice's sum of 1/|m|^3) to 1/(4 h^2): 0.9%.
  EXPECT_NEAR(lattice * 4.0 * h * h, 9.0336 * 2.0 * h * 4.0 * h * h, 2e-4);
}

// A random neutral slab (charges and their images): the sum is invariant under a translation
// along the periodic axes, so the forces along them sum to zero (1e-10 of the largest force:
// the truncations are the same for every charge, round-off of a few thousand terms each). The
// forces converge with the accuracy (RMS relative difference to the 1e-12 sum below 10x the
// accuracy) and with the slab factor (3 against 6: the gap's residual coupling, 1e-3).
TEST(EwaldSlab, ARandomSlabIsTranslationInvariantAndConverges) {
  test_support::Rng rng{3};
  const double L = 1.0;
  std::vector<Vec3> pos;
  std::vector<double> q;
  for (int i = 0; i < 60; ++i) {
    pos.push_back({rng.uniform(0.0, L), rng.uniform(0.0, L), rng.uniform(0.02, 0.4)});
    q.push_back((i % 3 == 0 ? -1.0 : 1.0) * rng.uniform(0.5, 1.5) * 1e-9);
  }
  System exact = slabSystem(pos, q, L, 1e-12);
  const std::vector<Vec3> fe = forces(exact);
  Vec3 along;
  double largest = 0.0;
  for (const Vec3& f : fe) {
    along += f;
    largest = std::max(largest, norm(f));
  }
  EXPECT_LE(std::hypot(along.x, along.y), 1e-10 * largest);
  for (const double accuracy : {1e-4, 1e-6}) {
    System s = slabSystem(pos, q, L, accuracy);
    const double rms = test_support::relativeRms(forces(s), fe);
    EXPECT_LT(rms, 10.0 * accuracy) << "accuracy " << accuracy;
  }
  System wide = slabSystem(pos, q, L, 1e-12, 6.0);
  EXPECT_LT(test_support::relativeRms(forces(wide), fe), 1e-3);
}
