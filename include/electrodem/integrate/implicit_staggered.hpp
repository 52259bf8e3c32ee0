#pragma once
// The implicit phi-scheme (MODEL.md §9, paper (3.1)-(3.5)) solved by staggered Gauss-Seidel
// fixed-point sweeps with the error-controlled adaptive step of Appendix C.
#include "electrodem/core/vec3.hpp"
#include "electrodem/integrate/integrator.hpp"
#include "electrodem/integrate/step_controller.hpp"

#include <vector>

namespace electrodem {

struct ImplicitParams {
  double phi = 0.5; ///< 0 explicit, 0.5 trapezoidal, 1 backward Euler
  StepControlParams control;
};

void validate(const ImplicitParams& p);

class ImplicitStaggered : public Integrator {
public:
  explicit ImplicitStaggered(ImplicitParams p);
  StepRecord step(System& sys, double tLimit) override;
  double currentDt() const override { return dt_; }
  const ImplicitParams& params() const { return p_; }

private:
  // Phases of one attempt, each readable on its own.
  void saveStartState(const System& sys);
  void restoreStartState(System& sys) const;
  void startForces(System& sys, double dt);
  /// One Gauss-Seidel sweep; returns the error w_K of (3.5).
  double sweep(System& sys, double dt);

  ImplicitParams p_;
  StepController controller_;
  double dt_;
  std::vector<Vec3> r0_, v0_, w0_, f0_, m0_; ///< state and forces at the start of the step
};

} // namespace electrodem
