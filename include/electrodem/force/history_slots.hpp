#pragma once
// A cache of contact-history lookups: for every entry of the contact list, the pair's
// history entry (or null). The history is a hash map keyed by pair; a Gauss-Seidel step
// evaluates each contact K + 1 times, and the lookup was a sixth of the sweep's time
// (BENCHMARKS.md). The cache is refreshed when the list is rebuilt or the history changes,
// i.e. about once per accepted step, and is otherwise read-only (safe in parallel loops).
#include "electrodem/force/pair_history.hpp"
#include "electrodem/neighbor/neighbor_list.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace electrodem {

class HistorySlots {
public:
  HistorySlots() = default;
  // Copies hold pointers into another map: a copy starts invalid and refreshes itself.
  HistorySlots(const HistorySlots&) {}
  HistorySlots& operator=(const HistorySlots&) {
    invalidate();
    return *this;
  }

  /// Whether the cached pointers match this list build and this history version.
  bool current(const NeighborList& list, const PairHistory& h) const {
    return valid_ && stamp_ == list.stats().stamp && version_ == h.version() &&
           slots_.size() == list.entryCount();
  }
  /// Looks up every entry of the list (particle i's entries against pair {i, j}).
  void refresh(const NeighborList& list, const PairHistory& h, std::size_t particles);
  void invalidate() { valid_ = false; }

  /// The slots of particle i's list entries, in list order.
  std::span<const ContactHistory* const> of(const NeighborList& list, std::size_t i) const {
    return {slots_.data() + list.entryBegin(i), slots_.data() + list.entryBegin(i + 1)};
  }

private:
  std::vector<const ContactHistory*> slots_;
  std::uint64_t stamp_ = 0; ///< the list build (NeighborStats::stamp) the slots are for
  std::uint64_t version_ = 0;
  bool valid_ = false;
};

} // namespace electrodem
