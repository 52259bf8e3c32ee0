#include "electrodem/neighbor/colouring.hpp"

#include <algorithm>
#include <limits>

namespace electrodem {

void Colouring::build(std::size_t n, std::span<const NeighborList* const> lists) {
  constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
  colour_.assign(n, kNone);
  seenBy_.assign(seenBy_.size(), kNone);
  std::size_t colours = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const auto self = static_cast<std::uint32_t>(i);
    // Mark the colours of the coloured neighbours with i (no clearing between particles).
    for (const NeighborList* list : lists) {
      if (!list) continue;
      for (const std::uint32_t j : list->neighbors(i))
        if (colour_[j] != kNone) seenBy_[colour_[j]] = self;
    }
    std::size_t c = 0;
    while (c < colours && seenBy_[c] == self) ++c;
    if (c == colours) {
      ++colours;
      if (seenBy_.size() < colours) seenBy_.push_back(kNone);
    }
    colour_[i] = static_cast<std::uint32_t>(c);
  }
  // Colour classes by a counting sort in index order: ascending within each class.
  offsets_.assign(colours + 1, 0);
  for (std::size_t i = 0; i < n; ++i) ++offsets_[colour_[i] + 1];
  for (std::size_t c = 0; c < colours; ++c) offsets_[c + 1] += offsets_[c];
  members_.resize(n);
  seenBy_.resize(std::max(seenBy_.size(), colours));
  std::copy(offsets_.begin(), offsets_.end() - 1, seenBy_.begin()); // reused as fill cursors
  for (std::size_t i = 0; i < n; ++i)
    members_[seenBy_[colour_[i]]++] = static_cast<std::uint32_t>(i);
  stamps_.resize(lists.size());
  for (std::size_t k = 0; k < lists.size(); ++k)
    stamps_[k] = lists[k] ? lists[k]->stats().stamp : 0;
  n_ = n;
  ++builds_;
}

bool Colouring::current(std::size_t n, std::span<const NeighborList* const> lists) const {
  if (builds_ == 0 || n != n_ || lists.size() != stamps_.size()) return false;
  for (std::size_t k = 0; k < lists.size(); ++k)
    if ((lists[k] ? lists[k]->stats().stamp : 0) != stamps_[k]) return false;
  return true;
}

} // namespace electrodem
