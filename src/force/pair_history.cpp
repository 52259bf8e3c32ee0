#include "electrodem/force/pair_history.hpp"

#include <algorithm>
#include <limits>

namespace electrodem {

std::size_t PairHistory::bondCount() const {
  std::size_t n = 0;
  for (const auto& kv : pairs_) n += kv.second.bonded ? 1 : 0;
  for (const auto& kv : walls_) n += kv.second.bonded ? 1 : 0;
  return n;
}

void PairHistory::removeParticles(std::span<const std::size_t> removed) {
  if (removed.empty()) return;
  constexpr std::uint64_t kGone = std::numeric_limits<std::uint64_t>::max();
  constexpr std::uint64_t kLow = 0xffffffffull;
  // The new index of old index i, or kGone: i minus the number of removed indices below it.
  auto remap = [&](std::uint64_t i) -> std::uint64_t {
    const auto below = std::lower_bound(removed.begin(), removed.end(), i);
    if (below != removed.end() && *below == i) return kGone;
    return i - static_cast<std::uint64_t>(below - removed.begin());
  };
  Map pairs, walls;
  pairs.reserve(pairs_.size());
  walls.reserve(walls_.size());
  for (const auto& [key, h] : pairs_) {
    const std::uint64_t a = remap(key >> 32), b = remap(key & kLow);
    // Removal keeps the order, so a < b still holds and the key stays canonical.
    if (a != kGone && b != kGone) pairs.emplace((a << 32) | b, h);
  }
  for (const auto& [key, h] : walls_) {
    const std::uint64_t i = remap(key >> 32);
    if (i != kGone) walls.emplace((i << 32) | (key & kLow), h);
  }
  pairs_ = std::move(pairs);
  walls_ = std::move(walls);
  unlogged();
}

} // namespace electrodem
