// The radix sort of the list build against std::stable_sort: the same permutation, equal
// keys in their input order, on keys with few and with all 64 bits in use.
#include "electrodem/core/radix_sort.hpp"
#include "electrodem/core/splitmix.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

using namespace electrodem;

namespace {

std::vector<std::pair<std::uint64_t, std::uint32_t>>
randomItems(std::size_t n, std::uint64_t mask, std::uint64_t offset, std::uint64_t seed) {
  std::vector<std::pair<std::uint64_t, std::uint32_t>> v(n);
  for (std::size_t k = 0; k < n; ++k)
    v[k] = {offset + (splitmix64(seed * 1000003 + k) & mask), static_cast<std::uint32_t>(k)};
  return v;
}

void expectSortedAsStable(std::vector<std::pair<std::uint64_t, std::uint32_t>> v) {
  auto expected = v;
  std::stable_sort(expected.begin(), expected.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::pair<std::uint64_t, std::uint32_t>> scratch;
  radixSortByKey(v, scratch);
  EXPECT_EQ(v, expected);
}

} // namespace

TEST(RadixSort, MatchesStableSortOnNarrowKeysWithManyTies) {
  // 16 distinct keys among 5000 items: every bucket holds ties, whose order must be kept.
  expectSortedAsStable(randomItems(5000, 0xf, 0, 1));
  // Keys far from zero but close together (one pass of the span, not of the key).
  expectSortedAsStable(randomItems(5000, 0x3ff, (1ull << 62) + 12345, 2));
}

TEST(RadixSort, MatchesStableSortOnKeysUsingAllBits) {
  expectSortedAsStable(randomItems(3000, ~0ull, 0, 3));
  // Cell keys of the list build: three 21-bit coordinates.
  expectSortedAsStable(randomItems(3000, (1ull << 63) - 1, 0, 4));
}

TEST(RadixSort, TrivialInputsAreLeftAsTheyAre) {
  expectSortedAsStable({});
  expectSortedAsStable({{7, 0}});
  expectSortedAsStable({{7, 0}, {7, 1}, {7, 2}}); // all keys equal: no pass at all
  expectSortedAsStable({{~0ull, 0}, {0, 1}});     // the widest span
}
