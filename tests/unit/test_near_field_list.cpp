// The cut-off near-field list sum (two pairs per SSE2 instruction, a closed form for the
// paper's exponents) against the law itself, NearFieldLaw::magnitude and ::switching, summed
// pair by pair over every particle: the same force up to the rounding of a reordered sum.
#include "electrodem/system/system.hpp"

#include "support/random.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using namespace electrodem;

namespace {

struct Case {
  double beta1, beta2, taper;
  bool mixedSigns;
};

void compareWithLaw(const Case& c) {
  SpeciesTable sp;
  sp.add(Species{});
  test_support::Rng rng{5};
  ParticleStore ps;
  // 301 particles (odd neighbour counts occur) in a 1.2 m cube, near field cut-off 0.4 m.
  for (std::size_t i = 0; i < 301; ++i) {
    ParticleSpec p;
    p.position = {rng.uniform(0, 1.2), rng.uniform(0, 1.2), rng.uniform(0, 1.2)};
    p.radius = i % 20 == 0 ? 0.02 : 0.01;
    p.sign = c.mixedSigns && i % 3 == 0 ? -1 : 1;
    ps.add(p, sp);
  }
  ForceModel m;
  m.gravity.g = {}; // none (the core default is the paper's -9.81 m/s^2)
  m.contacts = false;
  m.drag.model = DragModel::None;
  m.nearField.enabled = true;
  m.nearField.cutoff = 0.4;
  m.nearField.taper = c.taper;
  m.nearField.beta1 = c.beta1;
  m.nearField.beta2 = c.beta2;
  System sys(ps, sp, m);
  std::vector<Vec3> f, mom;
  sys.computeForces(1e-4, EvalPoint::Trial, f, mom);
  const NearFieldLaw& law = sys.forceField().model().nearField;
  const auto s = sys.forceField().nearFieldMeasures();
  std::size_t pairsInRange = 0, tapered = 0;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    Vec3 ref;
    double scale = 0.0; // sum of |term|: bounds the rounding of any summation order
    for (std::size_t j = 0; j < ps.size(); ++j) {
      const Vec3 dr = ps.position(j) - ps.position(i);
      const double d = norm(dr);
      if (j == i || d >= law.cutoff) continue;
      ++pairsInRange;
      if (d > (1.0 - law.taper) * law.cutoff) ++tapered;
      const Vec3 term = (law.magnitude(d, s[i], s[j]) * law.switching(d) / d) * dr;
      ref += term;
      scale += norm(term);
    }
    // Each term carries a few ulps from sqrt, the division and the closed form; a sum of n
    // terms adds n ulps of the running total: 64 eps times the sum of |term| covers both.
    const double tol = 64.0 * 2.2e-16 * scale + 1e-300;
    EXPECT_NEAR(f[i].x, ref.x, tol) << "particle " << i;
    EXPECT_NEAR(f[i].y, ref.y, tol) << "particle " << i;
    EXPECT_NEAR(f[i].z, ref.z, tol) << "particle " << i;
  }
  EXPECT_GT(pairsInRange, 5000u); // the comparison covers many pairs
  if (c.taper > 0.0) {
    EXPECT_GT(tapered, 1000u); // and the tapered band
  }
}

} // namespace

TEST(NearFieldList, PaperExponentsSharpCutoffMatchTheLaw) {
  compareWithLaw({1.0, 2.0, 0.0, false});
}
TEST(NearFieldList, PaperExponentsTaperedMixedSignsMatchTheLaw) {
  compareWithLaw({1.0, 2.0, 0.25, true});
}
TEST(NearFieldList, OtherExponentsMatchTheLaw) {
  compareWithLaw({1.5, 3.0, 0.1, true});
}
