#include "electrodem/neighbor/multipole_tree.hpp"

#include "electrodem/core/error.hpp"

#include <algorithm>
#include <limits>

namespace electrodem {

void MultipoleTree::build(std::span<const Vec3> positions, std::span<const double> measures) {
  require(positions.size() == measures.size(), "near-field tree measures", measures.size(),
          detail::concat("one per particle (", positions.size(), ")").c_str());
  require(std::isfinite(theta_) && theta_ >= 0.0, "near-field tree theta", theta_,
          "finite and >= 0");
  const std::size_t n = positions.size();
  require(n < std::numeric_limits<std::uint32_t>::max(), "particle count", n, "< 2^32 - 1");
  pos_ = positions;
  s_ = measures;
  nodes_.clear();
  order_.resize(n);
  slot_.resize(n);
  scratch_.resize(n);
  if (n == 0) return;
  Vec3 lo = positions[0], hi = positions[0];
  for (const Vec3& r : positions) {
    if (!isFinite(r))
      throw SolverError("near-field tree: a particle has a non-finite position",
                        FailureKind::NonFinite);
    lo = {std::min(lo.x, r.x), std::min(lo.y, r.y), std::min(lo.z, r.z)};
    hi = {std::max(hi.x, r.x), std::max(hi.y, r.y), std::max(hi.z, r.z)};
  }
  const double size = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z, 1e-300}) * (1.0 + 1e-12);
  for (std::size_t i = 0; i < n; ++i) order_[i] = static_cast<std::uint32_t>(i);
  nodes_.reserve(2 * n / std::max<std::uint32_t>(leafSize_, 1) + 16);
  buildNode(0, static_cast<std::uint32_t>(n), lo, size, 0);
  for (std::size_t k = 0; k < n; ++k) slot_[order_[k]] = static_cast<std::uint32_t>(k);
}

std::int32_t MultipoleTree::buildNode(std::uint32_t first, std::uint32_t count, const Vec3& lo,
                                      double size, int depth) {
  const auto id = static_cast<std::int32_t>(nodes_.size());
  nodes_.emplace_back();
  // Monopole: S = sum s_j at the |s|-weighted centre (the centre of mass for one sign).
  double S = 0.0, W = 0.0;
  Vec3 c;
  for (std::uint32_t k = first; k < first + count; ++k) {
    const std::uint32_t j = order_[k];
    S += s_[j];
    W += std::abs(s_[j]);
    c += std::abs(s_[j]) * pos_[j];
  }
  if (W > 0.0) {
    c = c / W;
  } else { // all measures zero: any point will do, the node exerts no force
    c = lo + Vec3{0.5 * size, 0.5 * size, 0.5 * size};
  }
  Vec3 D;
  std::array<double, 6> Q{};
  double reach2 = 0.0;
  for (std::uint32_t k = first; k < first + count; ++k) {
    const std::uint32_t j = order_[k];
    const Vec3 y = pos_[j] - c;
    const double sj = s_[j];
    reach2 = std::max(reach2, norm2(y));
    D += sj * y;
    Q[0] += sj * y.x * y.x;
    Q[1] += sj * y.y * y.y;
    Q[2] += sj * y.z * y.z;
    Q[3] += sj * y.x * y.y;
    Q[4] += sj * y.x * y.z;
    Q[5] += sj * y.y * y.z;
  }
  {
    Node& node = nodes_[static_cast<std::size_t>(id)];
    node.centre = c;
    node.measure = S;
    node.absMeasure = W;
    node.reach = std::sqrt(reach2);
    node.dipole = D;
    node.quad = Q;
    node.size = size;
    node.first = first;
    node.count = count;
  }
  if (count <= leafSize_ || depth >= 63) return id;
  // Partition the node's particles into its 8 octants (a counting sort through scratch_).
  const double h = 0.5 * size;
  const Vec3 mid = lo + Vec3{h, h, h};
  auto octant = [&](std::uint32_t j) {
    const Vec3& r = pos_[j];
    return (r.x >= mid.x ? 1 : 0) | (r.y >= mid.y ? 2 : 0) | (r.z >= mid.z ? 4 : 0);
  };
  std::array<std::uint32_t, 9> start{};
  for (std::uint32_t k = first; k < first + count; ++k) ++start[octant(order_[k]) + 1];
  for (int o = 0; o < 8; ++o) start[o + 1] += start[o];
  std::array<std::uint32_t, 8> fill{};
  for (int o = 0; o < 8; ++o) fill[o] = start[o];
  for (std::uint32_t k = first; k < first + count; ++k) {
    const std::uint32_t j = order_[k];
    scratch_[first + fill[octant(j)]++] = j;
  }
  std::copy(scratch_.begin() + first, scratch_.begin() + first + count, order_.begin() + first);
  std::array<std::int32_t, 8> children{-1, -1, -1, -1, -1, -1, -1, -1};
  for (int o = 0; o < 8; ++o) {
    const std::uint32_t cnt = start[o + 1] - start[o];
    if (cnt == 0) continue;
    const Vec3 clo{(o & 1) ? mid.x : lo.x, (o & 2) ? mid.y : lo.y, (o & 4) ? mid.z : lo.z};
    children[o] = buildNode(first + start[o], cnt, clo, h, depth + 1);
  }
  Node& node = nodes_[static_cast<std::size_t>(id)]; // emplace_back may have moved it
  node.leaf = false;
  for (int o = 0; o < 8; ++o) node.child[o] = children[o];
  return id;
}

} // namespace electrodem
