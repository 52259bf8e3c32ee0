#include "electrodem/force/pair_history.hpp"

#include "electrodem/core/error.hpp"

#include <algorithm>
#include <cassert>
#include <limits>

namespace electrodem {

namespace {

constexpr std::uint64_t kLow = 0xffffffffull;

/// The rows of a key sequence: rows up to the largest lower particle.
std::size_t rowsFor(std::uint64_t lastKey) {
  return static_cast<std::size_t>(lastKey >> 32) + 1;
}

/// Throws InvalidArgument naming the first key that is not a pair key (a < b) in strictly
/// increasing order.
void requirePairKeys(std::span<const std::pair<std::uint64_t, ContactHistory>> sorted) {
  for (std::size_t k = 0; k < sorted.size(); ++k) {
    const std::uint64_t key = sorted[k].first;
    require((key >> 32) < (key & kLow), "contact history pair key", key,
            "a key (a << 32) | b of a pair of particles a < b");
    require(k == 0 || sorted[k - 1].first < key, "contact history pair key", key,
            "keys in strictly increasing order, each pair once");
  }
}

} // namespace

const ContactHistory* PairHistory::findPair(std::size_t i, std::size_t j) const {
  const std::size_t a = i < j ? i : j, b = i < j ? j : i;
  const auto row = partners(a);
  const auto it = std::lower_bound(row.begin(), row.end(), static_cast<std::uint32_t>(b));
  if (it == row.end() || *it != b) return nullptr;
  return &pairs_.entries[pairs_.offsets[a] + static_cast<std::size_t>(it - row.begin())];
}

ContactHistory& PairHistory::pair(std::size_t i, std::size_t j) {
  changed();
  mayHoldBonds_ = true; // the caller may bond it
  if (const ContactHistory* found = findPair(i, j)) return const_cast<ContactHistory&>(*found);
  const std::pair<std::uint64_t, ContactHistory> one{pairKey(i, j), ContactHistory{}};
  storePairs(std::span(&one, 1));
  return const_cast<ContactHistory&>(*findPair(i, j));
}

void PairHistory::erasePair(std::size_t i, std::size_t j) {
  changed();
  const ContactHistory* found = findPair(i, j);
  if (!found) return;
  const auto e = static_cast<std::size_t>(found - pairs_.entries.data());
  pairs_.entries.erase(pairs_.entries.begin() + static_cast<std::ptrdiff_t>(e));
  pairs_.partners.erase(pairs_.partners.begin() + static_cast<std::ptrdiff_t>(e));
  for (std::size_t r = std::min(i, j) + 1; r < pairs_.offsets.size(); ++r) --pairs_.offsets[r];
}

std::size_t PairHistory::bondCount() const {
  std::size_t n = 0;
  for (const ContactHistory& h : pairs_.entries) n += h.bonded ? 1 : 0;
  for (const auto& kv : walls_) n += kv.second.bonded ? 1 : 0;
  return n;
}

std::vector<std::pair<std::uint64_t, ContactHistory>> PairHistory::pairEntries() const {
  std::vector<std::pair<std::uint64_t, ContactHistory>> out;
  out.reserve(pairCount());
  forEachPair([&](std::uint64_t key, const ContactHistory& h) { out.emplace_back(key, h); });
  return out;
}

void PairHistory::assignPairs(std::span<const std::pair<std::uint64_t, ContactHistory>> sorted) {
  requirePairKeys(sorted);
  changed();
  PairRows rows;
  rows.offsets.assign(sorted.empty() ? 1 : rowsFor(sorted.back().first) + 1, 0);
  rows.partners.reserve(sorted.size());
  rows.entries.reserve(sorted.size());
  for (const auto& [key, h] : sorted) {
    ++rows.offsets[static_cast<std::size_t>(key >> 32) + 1];
    rows.partners.push_back(static_cast<std::uint32_t>(key & kLow));
    rows.entries.push_back(h);
    mayHoldBonds_ = mayHoldBonds_ || h.bonded;
  }
  for (std::size_t r = 1; r < rows.offsets.size(); ++r) rows.offsets[r] += rows.offsets[r - 1];
  pairs_ = std::move(rows);
}

void PairHistory::storePairs(std::span<const std::pair<std::uint64_t, ContactHistory>> sorted) {
  if (sorted.empty()) return;
  requirePairKeys(sorted);
  for (const auto& e : sorted) mayHoldBonds_ = mayHoldBonds_ || e.second.bonded;
  changed();
  // Both sequences are in key order: one merge, the new entry winning on equal keys.
  PairRows rows;
  const std::size_t n = std::max(pairs_.rows(), rowsFor(sorted.back().first));
  rows.offsets.assign(n + 1, 0);
  rows.partners.reserve(pairs_.partners.size() + sorted.size());
  rows.entries.reserve(pairs_.entries.size() + sorted.size());
  std::size_t k = 0;
  for (std::size_t a = 0; a < n; ++a) {
    const auto old = partners(a);
    const auto oldEntries = entries(a);
    std::size_t p = 0;
    auto emit = [&](std::uint32_t b, const ContactHistory& h) {
      rows.partners.push_back(b);
      rows.entries.push_back(h);
    };
    while (k < sorted.size() && (sorted[k].first >> 32) == a) {
      const auto b = static_cast<std::uint32_t>(sorted[k].first & kLow);
      while (p < old.size() && old[p] < b) {
        emit(old[p], oldEntries[p]);
        ++p;
      }
      if (p < old.size() && old[p] == b) ++p; // replaced
      emit(b, sorted[k].second);
      ++k;
    }
    for (; p < old.size(); ++p) emit(old[p], oldEntries[p]);
    rows.offsets[a + 1] = static_cast<std::uint32_t>(rows.partners.size());
  }
  pairs_ = std::move(rows);
}

void PairHistory::swapPairs(PairRows& rows, bool anyBonded) {
  assert(rows.offsets.size() >= 1 && rows.partners.size() == rows.entries.size() &&
         rows.offsets.back() == rows.partners.size());
  changed();
  mayHoldBonds_ = mayHoldBonds_ || anyBonded;
  std::swap(pairs_, rows);
}

void PairHistory::removeParticles(std::span<const std::size_t> removed) {
  if (removed.empty()) return;
  constexpr std::uint64_t kGone = std::numeric_limits<std::uint64_t>::max();
  // The new index of old index i, or kGone: i minus the number of removed indices below it.
  auto remap = [&](std::uint64_t i) -> std::uint64_t {
    const auto below = std::lower_bound(removed.begin(), removed.end(), i);
    if (below != removed.end() && *below == i) return kGone;
    return i - static_cast<std::uint64_t>(below - removed.begin());
  };
  // Removal keeps the order, so a < b still holds and the rows stay sorted.
  std::vector<std::pair<std::uint64_t, ContactHistory>> kept;
  kept.reserve(pairCount());
  forEachPair([&](std::uint64_t key, const ContactHistory& h) {
    const std::uint64_t a = remap(key >> 32), b = remap(key & kLow);
    if (a != kGone && b != kGone) kept.emplace_back((a << 32) | b, h);
  });
  Map walls;
  walls.reserve(walls_.size());
  for (const auto& [key, h] : walls_) {
    const std::uint64_t i = remap(key >> 32);
    if (i != kGone) walls.emplace((i << 32) | (key & kLow), h);
  }
  const bool mayHold = mayHoldBonds_;
  assignPairs(kept);
  mayHoldBonds_ = mayHold;
  walls_ = std::move(walls);
}

void PairHistory::permuteParticles(std::span<const std::size_t> order) {
  std::vector<std::uint64_t> newOf(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) newOf[order[k]] = k;
  auto remap = [&](std::uint64_t i) {
    require(i < newOf.size(), "particle index of a contact history entry", i,
            detail::concat("< the particle count ", newOf.size()).c_str());
    return newOf[i];
  };
  std::vector<std::pair<std::uint64_t, ContactHistory>> moved;
  moved.reserve(pairCount());
  forEachPair([&](std::uint64_t key, const ContactHistory& h) {
    const std::uint64_t a = remap(key >> 32), b = remap(key & kLow);
    if (a < b) {
      moved.emplace_back((a << 32) | b, h);
    } else {
      ContactHistory flipped = h;
      flipped.spring = -h.spring;
      moved.emplace_back((b << 32) | a, flipped);
    }
  });
  std::sort(moved.begin(), moved.end(),
            [](const auto& x, const auto& y) { return x.first < y.first; });
  Map walls;
  walls.reserve(walls_.size());
  for (const auto& [key, h] : walls_) walls.emplace((remap(key >> 32) << 32) | (key & kLow), h);
  const bool mayHold = mayHoldBonds_;
  assignPairs(moved);
  mayHoldBonds_ = mayHold;
  walls_ = std::move(walls);
}

} // namespace electrodem
