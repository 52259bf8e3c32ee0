#pragma once
// Barnes-Hut octree for a sum over all pairs of a central pair force f(d) s_i s_j (the
// near-field law (2.15), Coulomb): O(N log N) instead of O(N^2), with one accuracy
// parameter theta. The force is linear in s_j, so a distant group of sources is replaced by
// its multipole moments about the group's centre c: the measure S = sum s_j, the dipole
// D = sum s_j y_j and the quadrupole Q = sum s_j y_j y_j^T (y_j = r_j - c), which
// multipoleForce (force/models/multipole.hpp) turns into the Taylor expansion of the pair
// force to second order. theta = 0: exact, the direct sum. The centre is weighted by |s_j|:
// for same-sign measures it is the centre of mass, D vanishes and the error falls as theta^3
// (theta^2 with mixed signs).
//
// Two opening rules: a node is accepted when its cube's edge / distance < theta (CubeSize,
// the near field's), or when its reach b = max |y_j| / distance < theta (Reach, Salmon &
// Warren's b_max rule): every accepted group then has t = b / d <= theta < 1, which bounds
// the truncation error of each group (the Coulomb law's error bound).
#include "electrodem/core/vec3.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

namespace electrodem {

class MultipoleTree {
public:
  struct Node {
    Vec3 centre;                        ///< |s|-weighted centre of the node's particles
    double measure = 0;                 ///< S = sum of the signed measures
    double absMeasure = 0;              ///< sum of |s_j|
    double reach = 0;                   ///< b = max |r_j - c| over the node's particles
    Vec3 dipole;                        ///< D = sum s_j (r_j - c)
    std::array<double, 6> quad{};       ///< Q = sum s_j y y^T: xx, yy, zz, xy, xz, yz
    double size = 0;                    ///< edge of the node's cube
    std::uint32_t first = 0, count = 0; ///< the node's particles in order_[first, first+count)
    std::int32_t child[8] = {-1, -1, -1, -1, -1, -1, -1, -1};
    bool leaf = true;
  };

  enum class Opening { CubeSize, Reach };

  explicit MultipoleTree(double theta = 0.5, std::uint32_t leafSize = 8,
                         Opening opening = Opening::CubeSize)
      : theta_(theta), leafSize_(leafSize), opening_(opening) {}

  /// Builds the tree over positions with signed measures s_i c_i (allocation-free once the
  /// capacity has grown to the particle count).
  void build(std::span<const Vec3> positions, std::span<const double> measures);

  /// Calls leaf(particles) with the particles of each leaf that must be summed directly (a
  /// span of indices; i may be among them, and a pair law skips it by its zero distance),
  /// and group(node) for each accepted node (which does not contain i). Every particle other
  /// than i is reached exactly once.
  template <class Leaf, class Group>
  void visit(std::size_t i, const Vec3& ri, Leaf&& leaf, Group&& group) const {
    if (nodes_.empty()) return;
    const double theta2 = theta_ * theta_;
    std::array<std::int32_t, 8 * 64> stack; // depth <= 64 (build() stops there), 8 per level
    std::size_t top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& node = nodes_[static_cast<std::size_t>(stack[--top])];
      if (node.measure == 0.0 && node.count == 0) continue;
      const double d2 = norm2(node.centre - ri);
      // Accept: the node is small seen from i and i is not inside it (its own cube).
      const double extent = opening_ == Opening::Reach ? node.reach : node.size;
      if (extent * extent < theta2 * d2 && !contains(node, i)) {
        group(node);
        continue;
      }
      if (node.leaf) {
        leaf(std::span<const std::uint32_t>(order_.data() + node.first, node.count));
        continue;
      }
      for (std::int32_t c : node.child)
        if (c >= 0) stack[top++] = c;
    }
  }

  double theta() const { return theta_; }
  Opening opening() const { return opening_; }
  std::size_t nodeCount() const { return nodes_.size(); }

private:
  bool contains(const Node& node, std::size_t i) const {
    return slot_[i] >= node.first && slot_[i] < node.first + node.count;
  }
  std::int32_t buildNode(std::uint32_t first, std::uint32_t count, const Vec3& lo, double size,
                         int depth);

  double theta_;
  std::uint32_t leafSize_;
  Opening opening_;
  std::vector<Node> nodes_;
  std::vector<std::uint32_t> order_, slot_, scratch_; ///< particle order, its inverse
  std::span<const Vec3> pos_;
  std::span<const double> s_;
};

} // namespace electrodem
