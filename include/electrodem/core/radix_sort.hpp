#pragma once
// A stable least-significant-digit radix sort of (key, value) pairs by key, for the cell keys
// of the neighbour list build: linear in the count, where std::sort's comparisons were half
// of a build's time (BENCHMARKS.md). Only the bits that differ between the smallest and the
// largest key are sorted on, so keys spanning a few thousand cells take two passes.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace electrodem {

/// Sorts `items` by key (first), keeping the order of equal keys (stable); `scratch` is
/// working memory kept between calls. Sorting pairs inserted in ascending value order thus
/// gives the order of std::sort on (key, value).
template <class Value>
void radixSortByKey(std::vector<std::pair<std::uint64_t, Value>>& items,
                    std::vector<std::pair<std::uint64_t, Value>>& scratch) {
  const std::size_t n = items.size();
  if (n < 2) return;
  std::uint64_t lo = items[0].first, hi = lo;
  for (const auto& it : items) {
    lo = std::min(lo, it.first);
    hi = std::max(hi, it.first);
  }
  std::uint64_t span = hi - lo; // sorting key - lo: the same order, fewer significant bits
  if (span == 0) return;
  constexpr unsigned kBits = 11;
  constexpr std::size_t kBuckets = std::size_t{1} << kBits;
  scratch.resize(n);
  std::array<std::size_t, kBuckets> count;
  for (unsigned shift = 0; shift < 64 && (span >> shift) != 0; shift += kBits) {
    count.fill(0);
    for (const auto& it : items) ++count[((it.first - lo) >> shift) & (kBuckets - 1)];
    std::size_t sum = 0;
    for (std::size_t& c : count) {
      const std::size_t here = c;
      c = sum;
      sum += here;
    }
    for (const auto& it : items) scratch[count[((it.first - lo) >> shift) & (kBuckets - 1)]++] = it;
    items.swap(scratch);
  }
}

} // namespace electrodem
