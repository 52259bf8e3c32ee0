#pragma once
// Impact speeds: the speed of each particle at its first substrate
// contact, recorded after every accepted step. Pure computation, no I/O; docs/analysis.md
// ("Impact speed").
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace electrodem {

class System;

/// One particle's first contact with a wall.
struct Impact {
  std::uint64_t id = 0;      ///< persistent particle id
  std::uint32_t species = 0; ///< species index
  double t = 0.0;            ///< end of the first step at which it touches a wall [s]
  double speed = 0.0;        ///< |v| then [m/s]
  double normalSpeed = 0.0;  ///< -v . n_w (towards the wall > 0) [m/s]
};

/// Records first wall contacts. observe() is O(N W) (W walls) and allocates only when it
/// records an impact or meets a larger particle id than any before.
class ImpactRecorder {
public:
  /// Particles touching a wall in `initial` (the run's first state) have no impact.
  explicit ImpactRecorder(const System& initial);
  /// After an accepted step: every particle without an earlier contact that touches a wall
  /// (delta > 0, docs/model.md §7) now gets its impact, with the first such wall's normal.
  void observe(const System& sys);
  /// observe() over the particles with counted[i] != 0 alone (a process's own share of a
  /// distributed run; all when empty), returning the impacts it recorded, in index order.
  std::vector<Impact> observe(const System& sys, std::span<const std::uint8_t> counted);
  /// Records the impacts found elsewhere (each process's share of a step's, merged in id
  /// order), in the order given, except those of particles already done.
  void record(std::span<const Impact> found);
  /// The impacts so far, in the order they happened (by time, then particle index).
  std::span<const Impact> impacts() const { return impacts_; }
  /// Continues an interrupted run: its impacts up to the checkpoint (those particles are done).
  void resume(std::vector<Impact> earlier);
  /// Forgets the impacts after t (the run went back to a kept state at t).
  void rewindTo(double t);

private:
  void mark(std::uint64_t id);
  std::vector<std::uint8_t> done_; ///< by particle id: touched a wall (or started touching)
  std::vector<Impact> impacts_;
};

/// Summary of a set of speeds: count, mean, the median, the 10th and 90th percentiles (linear
/// between order statistics: p at rank p (n - 1)) and the maximum; all 0 when empty.
struct SpeedStats {
  std::size_t count = 0;
  double mean = 0.0, median = 0.0, p10 = 0.0, p90 = 0.0, max = 0.0;
};

/// Per species (nSpecies entries) the statistics of the impacts' speeds (normal: the normal
/// speeds).
std::vector<SpeedStats> impactStats(std::span<const Impact> impacts, std::size_t nSpecies,
                                    bool normal = false);

} // namespace electrodem
