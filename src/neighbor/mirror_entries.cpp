#include "electrodem/neighbor/mirror_entries.hpp"

#include "electrodem/core/parallel.hpp"

#include <algorithm>
#include <atomic>
#include <limits>
#include <stdexcept>
#include <string>

namespace electrodem {

void MirrorEntries::build(const NeighborList& list, std::size_t n) {
  mirror_.resize(list.entryCount());
  if (const auto known = list.mirrors(); known.size() == list.entryCount()) {
    // The cell build recorded them: rows 0 ... n - 1's, as the bisection below finds them.
    std::copy(known.begin(), known.begin() + static_cast<std::ptrdiff_t>(list.entryBegin(n)),
              mirror_.begin());
    stamp_ = list.stats().stamp;
    n_ = n;
    ++builds_;
    return;
  }
  std::atomic<bool> missing{false};
  const auto rows = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for schedule(static) if (worthThreads(n))
  for (std::ptrdiff_t ii = 0; ii < rows; ++ii) {
    const auto i = static_cast<std::uint32_t>(ii);
    const auto own = list.neighbors(i);
    std::size_t e = list.entryBegin(i);
    for (const std::uint32_t j : own) {
      // Rows are sorted by partner (NeighborList's contract): i's entry in j's row by bisection.
      const auto row = list.neighbors(j);
      auto at = std::lower_bound(row.begin(), row.end(), i);
      if (at != row.end() && *at != i) at = row.end();
      if (at == row.end()) {
        missing.store(true, std::memory_order_relaxed);
        mirror_[e++] = std::numeric_limits<std::uint32_t>::max();
        continue;
      }
      mirror_[e++] = static_cast<std::uint32_t>(list.entryBegin(j) +
                                                static_cast<std::size_t>(at - row.begin()));
    }
  }
  if (missing)
    throw std::logic_error("MirrorEntries: a neighbour list entry has no mirror entry (the "
                           "list is not symmetric)");
  stamp_ = list.stats().stamp;
  n_ = n;
  ++builds_;
}

} // namespace electrodem
