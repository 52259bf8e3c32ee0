#pragma once
// Integrators advance a System by one accepted step, never past a time limit (so output
// times and the end time are hit exactly, §12.10).
#include "electrodem/core/vec3.hpp"
#include "electrodem/integrate/step_record.hpp"

#include <cstddef>
#include <span>
#include <vector>

namespace electrodem {

class System;

/// Whether a step of size dt should end exactly on the time limit, `remaining` ahead: also
/// when dt falls short of it by up to 1e-6 dt, so that the rounding accumulated in t + dt
/// (~1e-8 dt after thousands of steps) never leaves a sliver step before an output time.
inline bool landsOnLimit(double dt, double remaining) {
  return dt * (1.0 + 1e-6) >= remaining;
}

/// What an integrator carries from one step to the next, for checkpoints: with it restored
/// (and the System's state), the next step gives the same bits as without the interruption.
struct IntegratorState {
  double dt = 0.0; ///< currentDt()
  /// Forces and moments cached from the end of the last step (velocity Verlet), or the start
  /// forces of the last step (the implicit scheme's extrapolated predictor); empty when none
  /// are cached; and the step size they were computed with.
  std::vector<Vec3> force, moment;
  double forceDt = 0.0;
  /// The step controller's memory: e_{n-1} of the PI rule (0 when none or not used).
  double controllerMemory = 0.0;
};

class Integrator {
public:
  virtual ~Integrator() = default;
  /// Advances by one accepted step of size <= tLimit - time; returns its record.
  virtual StepRecord step(System& sys, double tLimit) = 0;
  /// Step size the next step will try (before shortening to tLimit).
  virtual double currentDt() const = 0;
  /// The state carried between steps (see IntegratorState).
  virtual IntegratorState state() const = 0;
  /// Restores a state from state() of an integrator built with the same parameters. Throws
  /// InvalidArgument for a step size that is not finite and > 0.
  virtual void restore(const IntegratorState& st) = 0;
  /// Whether, when step() throws SolverError, the System and the integrator still hold the
  /// state of the last accepted step (the implicit scheme restores it before giving up;
  /// velocity Verlet updates in place, so a caller that needs that state keeps a copy).
  virtual bool keepsStateOnFailure() const { return false; }
  /// Tells the integrator that the particles at `removed` (strictly increasing indices as
  /// they were before) left the System between two steps (System::removeParticles; the free
  /// removeParticles() of sim/run.hpp calls both). Every per-particle cache is compacted like
  /// the store, keeping the values of the remaining particles: velocity Verlet's cached
  /// forces then give the same bits as a run that never had the removed particles, provided
  /// they acted on none of the others (recomputing them would see v(n+1) instead of v(n+1/2)).
  virtual void particlesRemoved(std::span<const std::size_t> removed) = 0;
  /// Tells the integrator that `count` particles were appended to the System between two steps
  /// (System::addParticles; the free addParticles() of sim/run.hpp calls both). Caches that hold no
  /// value for them are dropped and taken again at the next step: velocity Verlet recomputes its
  /// start forces (the new particles act on the old ones through the near field), the implicit
  /// scheme's extrapolated predictor starts afresh.
  virtual void particlesAdded(std::size_t count) = 0;
  /// Tells the integrator that the System's particles were reordered between two steps
  /// (System::reorderParticles: the particle at order[k] is now at k; the free
  /// reorderParticles() of sim/run.hpp calls both). Every per-particle cache is reordered
  /// the same way, so it keeps each particle's values; caches tied to index sets (the
  /// implicit scheme's colouring) are dropped and rebuilt at the next step.
  virtual void particlesReordered(std::span<const std::size_t> order) = 0;
};

} // namespace electrodem
