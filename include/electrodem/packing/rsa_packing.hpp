#pragma once
// Random sequential addition (RSA) packing of non-overlapping spheres (docs/model.md §10; paper
// Sec. 4, Widom's RSA): spheres are placed one at a time, largest first, at uniformly random
// positions that keep them fully inside the region and clear of every sphere already placed.
#include "electrodem/core/vec3.hpp"

#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

namespace electrodem {

/// Where the spheres go: a cylinder with its axis along x, or an axis-aligned box.
struct PackingRegion {
  enum class Kind { CylinderX, Box };
  Kind kind = Kind::CylinderX;
  Vec3 centre;
  double radius = 1.0; ///< CylinderX: radius of the cross-section
  double length = 8.0; ///< CylinderX: extent along x
  Vec3 size;           ///< Box: edge lengths along x, y, z

  /// The paper's domain: radius 1, length 8, centred at (3.5, 0, 0) (docs/model.md §10).
  static PackingRegion cylinderX(const Vec3& centre, double radius, double length);
  /// The 8 x 2 x 2 alternative the paper's parameter list names.
  static PackingRegion box(const Vec3& centre, const Vec3& size);

  double volume() const;
  /// True when the sphere (c, r) lies fully inside (touching the boundary counts as inside).
  bool containsSphere(const Vec3& c, double r) const;
};

struct RsaParams {
  std::uint64_t seed = 1;
  /// Random candidate positions tried for one sphere before giving up.
  std::size_t maxAttemptsPerSphere = 100000;
  /// Candidate positions tried for all spheres together before giving up: the packing's
  /// work is bounded even where every sphere needs almost maxAttemptsPerSphere.
  std::size_t maxTotalAttempts = std::numeric_limits<std::size_t>::max();
};

struct RsaResult {
  std::vector<Vec3> centres; ///< centres[k] belongs to radii[k] (input order)
  double volumeFraction = 0.0;
  std::size_t attempts = 0; ///< candidate positions tried in all
};

/// Packs spheres of the given radii (placed in order of decreasing radius, ties in input
/// order). Deterministic for a given seed on every platform: std::mt19937_64 bits are turned
/// into doubles here, not by a standard distribution. Throws InvalidArgument for a bad radius
/// or region, a sphere that cannot fit the region, or one that found no free spot within
/// maxAttemptsPerSphere tries, or when maxTotalAttempts were tried in all (naming the sphere,
/// the attempts and the volume fraction reached).
RsaResult rsaPack(std::span<const double> radii, const PackingRegion& region,
                  const RsaParams& params = {});

} // namespace electrodem
