#pragma once
// Periodic boundaries: the box, its periodic axes, and the integer image
// shifts that the interaction lists attach to a pair found across a periodic face. A pair
// entry (i -> j, image m) means the partner sits at r_j + (m_x L_x, m_y L_y, m_z L_z).
#include "electrodem/core/vec3.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace electrodem {

/// Integer image offset of a partner, in periods along x, y, z (0 along non-periodic axes).
struct PeriodicImage {
  std::int8_t x = 0, y = 0, z = 0;
  bool zero() const { return x == 0 && y == 0 && z == 0; }
  PeriodicImage operator-() const {
    return {static_cast<std::int8_t>(-x), static_cast<std::int8_t>(-y),
            static_cast<std::int8_t>(-z)};
  }
  friend bool operator==(const PeriodicImage&, const PeriodicImage&) = default;
};

struct PeriodicBox {
  std::array<bool, 3> axes{false, false, false}; ///< periodic along x, y, z
  Vec3 lo, hi;                                   ///< the box (only its periodic axes matter)

  bool any() const { return axes[0] || axes[1] || axes[2]; }
  double length(int axis) const { return component(hi, axis) - component(lo, axis); }
  /// The shift an image stands for: exact (an integer times the period), so the shift of -m
  /// is bitwise the negative of the shift of m.
  Vec3 shift(const PeriodicImage& m) const {
    return {m.x * length(0), m.y * length(1), m.z * length(2)};
  }
  /// The image m that brings `to` + shift(m) nearest to `from` along the periodic axes
  /// (minimum image; unique for pairs closer than half a period).
  PeriodicImage nearest(const Vec3& from, const Vec3& to) const {
    auto k = [&](int a) -> std::int8_t {
      if (!axes[static_cast<std::size_t>(a)]) return 0;
      const double q = std::round((component(from, a) - component(to, a)) / length(a));
      return static_cast<std::int8_t>(std::clamp(q, -127.0, 127.0));
    };
    return {k(0), k(1), k(2)};
  }
  static double component(const Vec3& v, int axis) {
    return axis == 0 ? v.x : axis == 1 ? v.y : v.z;
  }
};

} // namespace electrodem
