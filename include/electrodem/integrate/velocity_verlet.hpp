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

private:
  double dt_;
  double forcesDt_ = 0.0; ///< dt the cached forces were computed with
  std::vector<Vec3> f_, m_;
  bool haveForces_ = false;
};

} // namespace electrodem
