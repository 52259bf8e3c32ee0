#pragma once
// A vector field sampled on a regular grid and interpolated trilinearly
// (docs/fields.md): a field computed elsewhere (an electrostatics code: a nozzle electrode
// over a grounded substrate) drives the Lorentz force. No I/O here: io/field_map.hpp reads
// VTK image data (.vti) and CSV files into one.
#include "electrodem/core/vec3.hpp"

#include <array>
#include <cstddef>
#include <vector>

namespace electrodem {

struct FieldMap {
  /// Outside the grid: Zero gives no field; Clamp gives the value at the nearest grid point
  /// of the boundary (each coordinate clamped into the grid).
  enum class Outside { Zero, Clamp };
  Vec3 origin;                              ///< position of grid point (0, 0, 0) [m]
  Vec3 spacing{1.0, 1.0, 1.0};              ///< > 0 along each axis [m]
  std::array<std::size_t, 3> dims{2, 2, 2}; ///< points per axis, each >= 2
  std::vector<Vec3> values;                 ///< x fastest: values[i + nx (j + ny k)]
  Outside outside = Outside::Zero;

  /// Throws InvalidArgument naming what is wrong (a dimension < 2, a spacing <= 0 or not
  /// finite, a value count other than nx ny nz, a non-finite value or origin).
  void validate() const;

  /// The trilinear interpolant at r. Each step is a + t (b - a): exact for a constant field
  /// (b - a = 0) and, to rounding, for any field linear in each coordinate (docs/model.md §5 note
  /// in docs/fields.md). No allocation, no virtual call: the per-particle hot loop calls it.
  Vec3 at(const Vec3& r) const {
    std::size_t c[3];
    double t[3];
    bool inside[3];
    if (!locate(r, c, t, inside)) return {};
    const std::size_t nx = dims[0], nxy = dims[0] * dims[1];
    const Vec3* p = values.data() + c[0] + nx * c[1] + nxy * c[2];
    auto lerp = [](const Vec3& a, const Vec3& b, double s) { return a + s * (b - a); };
    const Vec3 c00 = lerp(p[0], p[1], t[0]);
    const Vec3 c10 = lerp(p[nx], p[nx + 1], t[0]);
    const Vec3 c01 = lerp(p[nxy], p[nxy + 1], t[0]);
    const Vec3 c11 = lerp(p[nxy + nx], p[nxy + nx + 1], t[0]);
    return lerp(lerp(c00, c10, t[1]), lerp(c01, c11, t[1]), t[2]);
  }

  /// The interpolant at r and its partial derivatives d/dx, d/dy, d/dz (the trilinear
  /// interpolant's own: constant along an axis within a cell, 0 along an axis clamped outside
  /// the grid, all 0 outside with Outside::Zero).
  struct Gradient {
    Vec3 value, ddx, ddy, ddz;
  };
  Gradient gradientAt(const Vec3& r) const {
    std::size_t c[3];
    double t[3];
    bool inside[3];
    if (!locate(r, c, t, inside)) return {};
    const double h[3] = {spacing.x, spacing.y, spacing.z};
    const std::size_t nx = dims[0], nxy = dims[0] * dims[1];
    const Vec3* p = values.data() + c[0] + nx * c[1] + nxy * c[2];
    // The cell's corners v[a + 2b + 4c] and the products of the weights.
    const Vec3 v[8] = {p[0],   p[1],       p[nx],       p[nx + 1],
                       p[nxy], p[nxy + 1], p[nxy + nx], p[nxy + nx + 1]};
    Gradient g;
    for (int k = 0; k < 8; ++k) {
      const int a = k & 1, b = (k >> 1) & 1, cc = (k >> 2) & 1;
      const double wx = a ? t[0] : 1.0 - t[0], wy = b ? t[1] : 1.0 - t[1],
                   wz = cc ? t[2] : 1.0 - t[2];
      g.value += (wx * wy * wz) * v[k];
      g.ddx += ((a ? 1.0 : -1.0) * wy * wz / h[0]) * v[k];
      g.ddy += ((b ? 1.0 : -1.0) * wx * wz / h[1]) * v[k];
      g.ddz += ((cc ? 1.0 : -1.0) * wx * wy / h[2]) * v[k];
    }
    if (!inside[0]) g.ddx = {};
    if (!inside[1]) g.ddy = {};
    if (!inside[2]) g.ddz = {};
    return g;
  }

private:
  /// The cell c of r (its low corner's indices), r's coordinates t in it, and along which axes
  /// r is inside the grid; false: outside with Outside::Zero (no field). Outside with Clamp,
  /// each coordinate is clamped into the grid (a NaN coordinate to 0).
  bool locate(const Vec3& r, std::size_t (&c)[3], double (&t)[3], bool (&inside)[3]) const {
    const double rr[3] = {r.x, r.y, r.z};
    const double o[3] = {origin.x, origin.y, origin.z};
    const double h[3] = {spacing.x, spacing.y, spacing.z};
    for (int d = 0; d < 3; ++d) {
      double u = (rr[d] - o[d]) / h[d];
      const double top = static_cast<double>(dims[d] - 1);
      inside[d] = u >= 0.0 && u <= top;
      if (!inside[d]) {
        if (outside == Outside::Zero) return false;
        u = u > 0.0 ? top : 0.0;
      }
      std::size_t k = static_cast<std::size_t>(u);
      if (k > dims[d] - 2) k = dims[d] - 2; // u == top: the last cell, t = 1
      c[d] = k;
      t[d] = u - static_cast<double>(k);
    }
    return true;
  }
};

} // namespace electrodem
