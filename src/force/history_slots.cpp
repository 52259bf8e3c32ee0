#include "electrodem/force/history_slots.hpp"

#include "electrodem/core/parallel.hpp"

#include <algorithm>
#include <utility>

namespace electrodem {

void HistorySlots::refresh(const NeighborList& list, const PairHistory& h, std::size_t particles) {
  // Same list build and the history's log reaches back to our version: only the pairs
  // inserted or erased since then change their slots (a contact list's rows are sorted by
  // partner, so each pair's two entries are found by bisection).
  if (valid_ && stamp_ == list.stats().stamp && slots_.size() == list.entryCount())
    if (const auto changes = h.pairChangesSince(version_)) {
      for (const std::uint64_t key : *changes) {
        const auto a = static_cast<std::size_t>(key >> 32);
        const auto b = static_cast<std::size_t>(key & 0xffffffffu);
        const ContactHistory* now = h.findPair(a, b);
        for (const auto& [x, y] : {std::pair{a, b}, std::pair{b, a}}) {
          if (x >= particles) continue;
          const auto row = list.neighbors(x);
          const auto it = std::lower_bound(row.begin(), row.end(), static_cast<std::uint32_t>(y));
          if (it != row.end() && *it == y)
            slots_[list.entryBegin(x) + static_cast<std::size_t>(it - row.begin())] = now;
        }
      }
      version_ = h.version();
      return;
    }
  slots_.assign(list.entryCount(), nullptr);
  if (!h.pairs().empty()) {
    const auto n = static_cast<std::ptrdiff_t>(particles);
    // Read-only lookups into distinct slots: the result is the same for any thread count.
    // With the list's mirrors, each pair is looked up once, from its lower particle, and
    // written to both of its entries (the mirror belongs to this pair alone).
    const auto mirrors = list.mirrors();
    const bool halve = mirrors.size() == list.entryCount();
#pragma omp parallel for schedule(static) if (worthThreads(particles))
    for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
      const auto i = static_cast<std::size_t>(ii);
      std::size_t k = list.entryBegin(i);
      for (const std::uint32_t j : list.neighbors(i)) {
        if (!halve) {
          slots_[k++] = h.findPair(i, j);
        } else if (j > i) {
          const ContactHistory* found = h.findPair(i, j);
          slots_[k] = found;
          slots_[mirrors[k++]] = found;
        } else {
          ++k;
        }
      }
    }
  }
  stamp_ = list.stats().stamp;
  version_ = h.version();
  valid_ = true;
}

} // namespace electrodem
