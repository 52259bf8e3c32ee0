#pragma once
// Explicit velocity Verlet with a fixed step, for comparison and benchmarks. Velocity-
// dependent forces (damping, friction, drag, v x B) see the half-step velocity.
#include "electrodem/core/vec3.hpp"
#include "electrodem/integrate/integrator.hpp"

#include <vector>

namespace electrodem {

class VelocityVerlet : public Integrator {
public:
  explicit VelocityVerlet(double dt);
  StepRecord step(System& sys, double tLimit) override;
  double currentDt() const override { return dt_; }
  /// The cached forces are part of the state: recomputing them after a restore would see
  /// v(n+1) and the committed history instead of v(n+1/2) and the history before the commit.
  IntegratorState state() const override;
  void restore(const IntegratorState& st) override;
  /// Compacts the cached forces and moments (kept: see Integrator::particlesRemoved).
  void particlesRemoved(std::span<const std::size_t> removed) override;
  /// Drops the cached forces: the next step evaluates them with the new particles.
  void particlesAdded(std::size_t count) override;
  void particlesReordered(std::span<const std::size_t> order) override;

private:
  double dt_;
  double forcesDt_ = 0.0; ///< dt the cached forces were computed with
  std::vector<Vec3> f_, m_;
  bool haveForces_ = false;
};

} // namespace electrodem
