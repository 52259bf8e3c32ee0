#pragma once
// The scenario's [domain]: the box every particle centre must stay in, and what happens to a
// particle that leaves it.
#include "electrodem/core/vec3.hpp"

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <span>
#include <vector>

namespace electrodem {

class ParticleStore;
struct PeriodicBox;

/// What happens to a particle whose centre leaves the domain ([domain] on_exit).
enum class OnExit {
  Error, ///< a numerical failure (the default)
  Remove ///< the particle is removed after the step and counted as lost
};

/// Which particles far from the print go ([domain] far_removes).
enum class FarRemoval {
  InFlight, ///< only those not deposited (overspray drifting away); the deposit stays whole
  All       ///< every one, deposited or not: bounds the particle count of a long print
};

/// The axis-aligned box every particle centre must stay in ([domain] of a scenario): a centre
/// outside [lo, hi] (or non-finite) after an accepted step is a numerical failure, or with
/// OnExit::Remove the particle is removed. Along a periodic axis nothing leaves: that axis is
/// exempt from the test (the core wraps positions into the box there).
struct DomainBox {
  Vec3 lo, hi;
  std::array<bool, 3> periodic{false, false, false}; ///< x, y, z
  OnExit onExit = OnExit::Error;
  /// Removal far from the print (docs/printing.md "Long prints"):
  /// every farEvery-th step, a particle whose centre is farther than farDistance from every
  /// feed's nozzle (minimum image along periodic axes) is removed and counted as lost (and as
  /// lost far); farRemoves says which. Infinite: off.
  double farDistance = std::numeric_limits<double>::infinity();
  FarRemoval farRemoves = FarRemoval::InFlight;
  std::size_t farEvery = 10;
  bool removesFar() const { return std::isfinite(farDistance); }
  /// Particles can be removed (and the outputs carry ids and a lost count).
  bool removes() const { return onExit == OnExit::Remove || removesFar(); }
  bool anyPeriodic() const { return periodic[0] || periodic[1] || periodic[2]; }
  bool contains(const Vec3& r) const {
    const double c[3] = {r.x, r.y, r.z}, l[3] = {lo.x, lo.y, lo.z}, h[3] = {hi.x, hi.y, hi.z};
    for (int d = 0; d < 3; ++d)
      if (!periodic[d] && !(c[d] >= l[d] && c[d] <= h[d])) return false;
    return true;
  }
};

/// How many ids of lost particles (on_exit = "remove") a run keeps: run.json and checkpoints
/// list the first ones.
inline constexpr std::size_t kLostIdsKept = 10;

/// The lowest index of a particle whose centre is outside box (none: all inside).
std::optional<std::size_t> firstOutside(const ParticleStore& particles, const DomainBox& box);
/// The indices of every particle whose centre is outside box, increasing.
std::vector<std::size_t> allOutside(const ParticleStore& particles, const DomainBox& box);
/// Whether r is farther than `distance` from each of `points` (none: true), by the minimum
/// image along the periodic axes of `box` (null: none).
bool farFromAll(const Vec3& r, std::span<const Vec3> points, double distance,
                const PeriodicBox* box = nullptr);
/// The indices, increasing, of every particle whose centre is farther than `distance` from
/// each of `points` (none: every particle), by the minimum image along the periodic axes of
/// `box` (null: none).
std::vector<std::size_t> allFarFrom(const ParticleStore& particles, std::span<const Vec3> points,
                                    double distance, const PeriodicBox* box = nullptr);

} // namespace electrodem
