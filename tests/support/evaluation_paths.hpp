#pragma once
// Test support: a dense random cloud of particles, and the forces and moments on every particle by
// the two evaluation paths of the force field: all at once (System::computeForces: the half- or
// full-list gather) and one particle at a time (System::forceOn, as the Gauss-Seidel sweep
// evaluates).
#include "electrodem/system/system.hpp"
#include "support/random.hpp"

#include <vector>

namespace electrodem::test_support {

/// n polydisperse particles (R in [0.03, 0.08]) scattered in the box [-h, h]^3, moving and
/// spinning at random, every third of species 1 (else 0), every fifth of sign -1: with h small
/// most of them overlap several others.
inline ParticleStore denseCloud(const SpeciesTable& sp, std::size_t n, double h,
                                std::uint64_t seed) {
  Rng rng{seed};
  ParticleStore ps;
  for (std::size_t i = 0; i < n; ++i) {
    ParticleSpec p;
    p.position = rng.inBox(h);
    p.velocity = 0.5 * rng.inBox(1.0);
    p.angularVelocity = 5.0 * rng.inBox(1.0);
    p.radius = rng.uniform(0.03, 0.08);
    p.species = i % 3 == 0 ? 1 : 0;
    p.sign = i % 5 == 0 ? -1 : +1;
    ps.add(p, sp);
  }
  return ps;
}

struct Forces {
  std::vector<Vec3> f, m;
};

inline Forces allAtOnce(System& sys, double dt = 2e-5) {
  Forces out;
  sys.computeForces(dt, EvalPoint::Trial, out.f, out.m);
  return out;
}

inline Forces perParticle(System& sys, double dt = 2e-5) {
  sys.updateLists();
  Forces out;
  for (std::size_t i = 0; i < sys.particles().size(); ++i) {
    const ParticleForce pf = sys.forceOn(i, dt, EvalPoint::Trial);
    out.f.push_back(pf.force);
    out.m.push_back(pf.moment);
  }
  return out;
}

} // namespace electrodem::test_support
