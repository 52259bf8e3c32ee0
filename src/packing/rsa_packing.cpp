#include "electrodem/packing/rsa_packing.hpp"

#include "electrodem/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <random>
#include <string>

namespace electrodem {

PackingRegion PackingRegion::cylinderX(const Vec3& centre, double radius, double length) {
  PackingRegion r;
  r.kind = Kind::CylinderX;
  r.centre = centre;
  r.radius = radius;
  r.length = length;
  return r;
}

PackingRegion PackingRegion::box(const Vec3& centre, const Vec3& size) {
  PackingRegion r;
  r.kind = Kind::Box;
  r.centre = centre;
  r.size = size;
  return r;
}

double PackingRegion::volume() const {
  if (kind == Kind::CylinderX) return std::numbers::pi * radius * radius * length;
  return size.x * size.y * size.z;
}

bool PackingRegion::containsSphere(const Vec3& c, double r) const {
  const Vec3 d = c - centre;
  if (kind == Kind::CylinderX) {
    const double rho = radius - r;
    return rho >= 0.0 && std::abs(d.x) + r <= 0.5 * length && d.y * d.y + d.z * d.z <= rho * rho;
  }
  return std::abs(d.x) + r <= 0.5 * size.x && std::abs(d.y) + r <= 0.5 * size.y &&
         std::abs(d.z) + r <= 0.5 * size.z;
}

namespace {

void validateRegion(const PackingRegion& g) {
  if (!isFinite(g.centre))
    throw InvalidArgument(detail::concat("packing region centre must be finite, got (", g.centre.x,
                                         ", ", g.centre.y, ", ", g.centre.z, ")"));
  if (g.kind == PackingRegion::Kind::CylinderX) {
    require(std::isfinite(g.radius) && g.radius > 0.0, "packing cylinder radius", g.radius,
            "finite and > 0");
    require(std::isfinite(g.length) && g.length > 0.0, "packing cylinder length", g.length,
            "finite and > 0");
  } else {
    require(std::isfinite(g.size.x) && g.size.x > 0.0, "packing box size x", g.size.x,
            "finite and > 0");
    require(std::isfinite(g.size.y) && g.size.y > 0.0, "packing box size y", g.size.y,
            "finite and > 0");
    require(std::isfinite(g.size.z) && g.size.z > 0.0, "packing box size z", g.size.z,
            "finite and > 0");
  }
}

/// Largest sphere radius the region can hold.
double largestFit(const PackingRegion& g) {
  if (g.kind == PackingRegion::Kind::CylinderX) return std::min(g.radius, 0.5 * g.length);
  return 0.5 * std::min({g.size.x, g.size.y, g.size.z});
}

/// Uniform double in [0, 1) from the top 53 bits: portable, unlike the standard distributions.
double unit(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

/// Uniform candidate centre that keeps the sphere of radius r inside the region.
Vec3 sample(const PackingRegion& g, double r, std::mt19937_64& rng) {
  if (g.kind == PackingRegion::Kind::CylinderX) {
    const double x = g.centre.x - 0.5 * g.length + r + unit(rng) * (g.length - 2.0 * r);
    const double rho = g.radius - r;
    // Rejection in the square: uniform in the disc without trigonometry (portable).
    for (;;) {
      const double y = (2.0 * unit(rng) - 1.0) * rho, z = (2.0 * unit(rng) - 1.0) * rho;
      if (y * y + z * z <= rho * rho) return {x, g.centre.y + y, g.centre.z + z};
    }
  }
  auto axis = [&](double c, double s) { return c - 0.5 * s + r + unit(rng) * (s - 2.0 * r); };
  const double x = axis(g.centre.x, g.size.x);
  const double y = axis(g.centre.y, g.size.y);
  return {x, y, axis(g.centre.z, g.size.z)};
}

/// Uniform grid over the region's bounding box; cells >= the largest diameter, so a candidate
/// overlaps only spheres in the 27 cells around its own.
class Grid {
public:
  Grid(const PackingRegion& g, double rmax, std::size_t n) {
    const Vec3 ext = g.kind == PackingRegion::Kind::CylinderX
                         ? Vec3{g.length, 2.0 * g.radius, 2.0 * g.radius}
                         : g.size;
    lo_ = g.centre - 0.5 * ext;
    // Cap the cell count near 4 per sphere so tiny spheres in a big region cost no memory.
    const double cap = 4.0 * static_cast<double>(n) + 64.0;
    double h = std::max(2.0 * rmax, std::cbrt(ext.x * ext.y * ext.z / cap));
    for (;;) {
      for (int k = 0; k < 3; ++k) dims_[k] = static_cast<std::size_t>(std::floor(ext[k] / h)) + 1;
      if (static_cast<double>(dims_[0]) * static_cast<double>(dims_[1]) *
              static_cast<double>(dims_[2]) <=
          cap)
        break;
      h *= 1.25;
    }
    inv_ = 1.0 / h;
    head_.assign(dims_[0] * dims_[1] * dims_[2], kNone);
    next_.assign(n, kNone);
  }

  void insert(std::uint32_t id, const Vec3& c) {
    const std::size_t cell = index(coord(c, 0), coord(c, 1), coord(c, 2));
    next_[id] = head_[cell];
    head_[cell] = id;
  }

  /// True if the sphere (c, r) overlaps any sphere inserted so far.
  bool overlaps(const Vec3& c, double r, const std::vector<Vec3>& centres,
                std::span<const double> radii) const {
    const std::size_t cx = coord(c, 0), cy = coord(c, 1), cz = coord(c, 2);
    for (std::size_t z = cz > 0 ? cz - 1 : 0; z <= std::min(cz + 1, dims_[2] - 1); ++z)
      for (std::size_t y = cy > 0 ? cy - 1 : 0; y <= std::min(cy + 1, dims_[1] - 1); ++y)
        for (std::size_t x = cx > 0 ? cx - 1 : 0; x <= std::min(cx + 1, dims_[0] - 1); ++x)
          for (std::uint32_t j = head_[index(x, y, z)]; j != kNone; j = next_[j]) {
            const double s = r + radii[j];
            if (norm2(centres[j] - c) < s * s) return true; // touching is allowed
          }
    return false;
  }

private:
  static constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
  std::size_t coord(const Vec3& c, int k) const {
    const double u = std::max(0.0, (c[k] - lo_[k]) * inv_);
    return std::min(static_cast<std::size_t>(u), dims_[k] - 1);
  }
  std::size_t index(std::size_t x, std::size_t y, std::size_t z) const {
    return (z * dims_[1] + y) * dims_[0] + x;
  }
  Vec3 lo_;
  double inv_ = 1.0;
  std::size_t dims_[3] = {1, 1, 1};
  std::vector<std::uint32_t> head_, next_;
};

} // namespace

RsaResult rsaPack(std::span<const double> radii, const PackingRegion& region,
                  const RsaParams& params) {
  validateRegion(region);
  require(params.maxAttemptsPerSphere >= 1, "RSA attempts per sphere", params.maxAttemptsPerSphere,
          ">= 1");
  const std::size_t n = radii.size();
  require(n < std::numeric_limits<std::uint32_t>::max(), "RSA sphere count", n, "< 2^32 - 1");
  const double fit = largestFit(region);
  double rmax = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const std::string what = "RSA sphere " + std::to_string(k) + " radius";
    require(std::isfinite(radii[k]) && radii[k] > 0.0, what.c_str(), radii[k], "finite and > 0");
    require(radii[k] <= fit, what.c_str(), radii[k],
            detail::concat("<= ", fit, ", the largest sphere the region holds").c_str());
    rmax = std::max(rmax, radii[k]);
  }

  // Largest first: big spheres would rarely find room among many small ones.
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return radii[a] > radii[b]; });

  RsaResult res;
  res.centres.assign(n, Vec3{});
  Grid grid(region, rmax, n);
  std::mt19937_64 rng(params.seed);
  const double regionVolume = region.volume();
  double placedVolume = 0.0;
  for (std::size_t rank = 0; rank < n; ++rank) {
    const std::uint32_t k = order[rank];
    const double r = radii[k];
    bool placed = false;
    for (std::size_t a = 0; a < params.maxAttemptsPerSphere && !placed; ++a) {
      if (res.attempts >= params.maxTotalAttempts)
        throw InvalidArgument(detail::concat(
            "RSA packing: stopped after ", res.attempts, " attempts in all, with ", rank, " of ", n,
            " spheres placed (volume fraction ", placedVolume / regionVolume,
            "); the packing would not finish in reasonable time. Use fewer or smaller spheres "
            "or a larger region"));
      const Vec3 c = sample(region, r, rng);
      ++res.attempts;
      if (grid.overlaps(c, r, res.centres, radii)) continue;
      res.centres[k] = c;
      grid.insert(k, c);
      placed = true;
    }
    if (!placed)
      throw InvalidArgument(detail::concat(
          "RSA packing: no free position for sphere ", k, " (radius ", r, ", number ", rank + 1,
          " of ", n, " in placement order) after ", params.maxAttemptsPerSphere,
          " attempts; volume fraction reached ", placedVolume / regionVolume, " with ", rank,
          " spheres placed. Use fewer or smaller spheres, a larger region or more attempts"));
    placedVolume += (4.0 / 3.0) * std::numbers::pi * r * r * r;
  }
  res.volumeFraction = placedVolume / regionVolume;
  return res;
}

} // namespace electrodem
