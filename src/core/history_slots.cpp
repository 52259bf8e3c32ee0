#include "electrodem/force/history_slots.hpp"

namespace electrodem {

void HistorySlots::refresh(const NeighborList& list, const PairHistory& h, std::size_t particles) {
  slots_.assign(list.entryCount(), nullptr);
  if (!h.pairs().empty()) {
    const auto n = static_cast<std::ptrdiff_t>(particles);
    // Read-only lookups into distinct slots: the result is the same for any thread count.
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
      const auto i = static_cast<std::size_t>(ii);
      std::size_t k = list.entryBegin(i);
      for (const std::uint32_t j : list.neighbors(i)) slots_[k++] = h.findPair(i, j);
    }
  }
  builds_ = list.stats().builds;
  version_ = h.version();
  valid_ = true;
}

} // namespace electrodem
