#pragma once
// The benchmarks' particle cloud: n particles (5% large, radius 0.2 m; the others 0.05 m)
// scattered in a column at the density of the paper's examples (2000 in radius 1, length 8
// along x), the column scaled with n.
#include "electrodem/state/particles.hpp"

#include <cmath>
#include <random>

namespace electrodem::bench {

/// The column's scale factor (cbrt(n / 2000)): its half-length is 4 times it.
inline double columnScale(std::size_t n) {
  return std::cbrt(static_cast<double>(n) / 2000.0);
}

/// The column's particles, species 0 of sp; charge(radius) gives each one's charge.
template <class Charge>
ParticleStore columnParticles(std::size_t n, const SpeciesTable& sp, Charge charge) {
  const double scale = columnScale(n);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  ParticleStore ps;
  for (std::size_t i = 0; i < n; ++i) {
    double y, z;
    do {
      y = u(rng);
      z = u(rng);
    } while (y * y + z * z > 1.0);
    ParticleSpec p;
    p.position = scale * Vec3{4.0 * u(rng), y, z};
    p.radius = i % 20 == 0 ? 0.2 : 0.05;
    p.charge = charge(p.radius);
    ps.add(p, sp);
  }
  return ps;
}

} // namespace electrodem::bench
