#include "electrodem/neighbor/cell_order.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/core/radix_sort.hpp"
#include "electrodem/state/particles.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>

namespace electrodem {

std::vector<std::size_t> cellOrder(const ParticleStore& s, double cell) {
  require(std::isfinite(cell) && cell > 0.0, "cell size of the particle order", cell,
          "finite and > 0");
  const std::size_t n = s.size();
  Vec3 lo{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
          std::numeric_limits<double>::max()};
  Vec3 hi = -lo;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& r = s.position(i);
    if (!isFinite(r)) continue;
    lo = {std::min(lo.x, r.x), std::min(lo.y, r.y), std::min(lo.z, r.z)};
    hi = {std::max(hi.x, r.x), std::max(hi.y, r.y), std::max(hi.z, r.z)};
  }
  constexpr double kCells = 2097151.0; // 2^21 - 1 cells per axis at most
  const double extent = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z, 0.0});
  const double side = std::max(cell, extent / kCells);
  auto coord = [&](double x, double x0) {
    return static_cast<std::uint64_t>(std::clamp(std::floor((x - x0) / side), 0.0, kCells));
  };
  std::vector<std::pair<std::uint64_t, std::size_t>> keyed(n), scratch;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& r = s.position(i);
    keyed[i] = {isFinite(r) ? coord(r.x, lo.x) << 42 | coord(r.y, lo.y) << 21 | coord(r.z, lo.z)
                            : std::numeric_limits<std::uint64_t>::max(),
                i};
  }
  radixSortByKey(keyed, scratch); // stable: ties in index order
  std::vector<std::size_t> order(n);
  for (std::size_t k = 0; k < n; ++k) order[k] = keyed[k].second;
  return order;
}

double sortCellSize(const ParticleStore& s) {
  const auto radii = s.radii();
  if (radii.empty()) return 1.0;
  return 2.0 * *std::min_element(radii.begin(), radii.end());
}

} // namespace electrodem
