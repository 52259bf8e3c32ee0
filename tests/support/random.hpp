#pragma once
// Test support: a portable random generator (the standard distributions are implementation
// defined, so configurations built with them would differ between standard libraries).
#include "electrodem/core/vec3.hpp"

#include <cstdint>

namespace electrodem::test_support {

/// splitmix64: fully specified, so a seed gives the same configuration everywhere.
struct Rng {
  std::uint64_t s;
  double uniform() { // [0, 1)
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-53;
  }
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  Vec3 inBox(double h) { return {uniform(-h, h), uniform(-h, h), uniform(-h, h)}; }
};

} // namespace electrodem::test_support
