#pragma once
// splitmix64's output function and its 53-bit uniform (Steele, Lea and Flood 2014): the one
// portable generator of the core's seeded draws (feeds, charge spreads), the same bits on
// every platform and compiler.
#include <cstdint>

namespace electrodem {

/// The splitmix64 finaliser of a counter value z.
constexpr std::uint64_t splitmix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

/// A uniform in [0, 1) from the top 53 bits of splitmix64(z).
constexpr double splitmixUniform(std::uint64_t z) {
  return static_cast<double>(splitmix64(z) >> 11) * 0x1.0p-53;
}

} // namespace electrodem
