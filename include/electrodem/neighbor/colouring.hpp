#pragma once
// Greedy graph colouring of the particles over the union of interaction lists: particles of
// one colour share no list entry, so a coloured Gauss-Seidel sweep (docs/model.md §9) can update
// them in parallel and each sees the same state whatever the thread count.
#include "electrodem/neighbor/neighbor_list.hpp"

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace electrodem {

class Colouring {
public:
  /// Colours particles 0 ... n - 1 in index order, each with the smallest colour that no
  /// already-coloured neighbour in any of the lists has (deterministic). Null lists are
  /// skipped. The buffers are kept between calls.
  void build(std::size_t n, std::span<const NeighborList* const> lists);
  /// Whether the colouring was built for n particles and these builds of the lists (their
  /// stamps; a null list must still be null).
  bool current(std::size_t n, std::span<const NeighborList* const> lists) const;

  std::size_t colourCount() const { return offsets_.size() - 1; }
  /// The particles of colour c, ascending.
  std::span<const std::uint32_t> members(std::size_t c) const {
    return {members_.data() + offsets_[c], members_.data() + offsets_[c + 1]};
  }
  std::uint32_t colourOf(std::size_t i) const { return colour_[i]; }
  /// Number of build() calls (tests, run statistics).
  std::size_t builds() const { return builds_; }

private:
  std::vector<std::uint32_t> colour_;               ///< per particle
  std::vector<std::uint32_t> offsets_{0}, members_; ///< colour classes as CSR
  std::vector<std::uint32_t> seenBy_; ///< per colour: last particle that saw it on a neighbour
  std::vector<std::uint64_t> stamps_; ///< list build stamps the colouring is for (0: null)
  std::size_t n_ = 0, builds_ = 0;
};

} // namespace electrodem
