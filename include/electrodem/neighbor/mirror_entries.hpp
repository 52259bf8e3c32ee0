#pragma once
// The mirror of every entry of a full neighbour list: for entry e of particle i with partner
// j, the index of the entry of i in j's row. A half-list force evaluation computes each pair
// once, at the entry of its lower particle, and the higher one reads it through the mirror.
#include "electrodem/neighbor/neighbor_list.hpp"

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace electrodem {

class MirrorEntries {
public:
  /// Finds the mirror of every entry of the list's rows 0 ... n - 1: copied from the list when
  /// its build recorded them (NeighborList::mirrors), else in parallel by bisection (rows are
  /// in ascending partner order; the result does not depend on the thread count). Throws
  /// std::logic_error when an entry has no mirror (the list is not symmetric, which a full list
  /// always is). The buffer is kept between calls.
  void build(const NeighborList& list, std::size_t n);
  /// Whether the mirrors are for this build of the list (its stamp) and n particles.
  bool current(const NeighborList& list, std::size_t n) const {
    return stamp_ != 0 && stamp_ == list.stats().stamp && n == n_;
  }
  /// The mirror of entry e (a flat index, NeighborList::entryBegin).
  std::uint32_t operator[](std::size_t e) const { return mirror_[e]; }
  /// The mirrors of particle i's entries, in list order.
  std::span<const std::uint32_t> of(const NeighborList& list, std::size_t i) const {
    return {mirror_.data() + list.entryBegin(i), mirror_.data() + list.entryBegin(i + 1)};
  }
  /// Number of build() calls (tests).
  std::size_t builds() const { return builds_; }

private:
  std::vector<std::uint32_t> mirror_;
  std::uint64_t stamp_ = 0;
  std::size_t n_ = 0, builds_ = 0;
};

} // namespace electrodem
