#include "electrodem/force/pair_history.hpp"

namespace electrodem {

std::size_t PairHistory::bondCount() const {
  std::size_t n = 0;
  for (const auto& kv : pairs_) n += kv.second.bonded ? 1 : 0;
  for (const auto& kv : walls_) n += kv.second.bonded ? 1 : 0;
  return n;
}

} // namespace electrodem
