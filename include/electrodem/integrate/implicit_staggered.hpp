#pragma once
// The implicit phi-scheme (MODEL.md §9, paper (3.1)-(3.5)) solved by staggered Gauss-Seidel
// fixed-point sweeps with the error-controlled adaptive step of Appendix C.
#include "electrodem/core/vec3.hpp"
#include "electrodem/integrate/integrator.hpp"
#include "electrodem/integrate/step_controller.hpp"
#include "electrodem/neighbor/colouring.hpp"

#include <vector>

namespace electrodem {

/// Order of the particle updates within one fixed-point sweep (issue #4).
enum class SweepOrdering {
  /// The paper's staggered scheme (§12.1): particles in index order, each seeing the others'
  /// latest iterate. Sequential.
  GaussSeidel,
  /// Every particle from the previous sweep's iterate: parallel (OpenMP) and thread-count
  /// independent; the same fixed point, usually reached in more sweeps.
  Jacobi,
  /// Gauss-Seidel colour by colour (Colouring): the particles of one colour share no list
  /// entry and are updated in parallel, each seeing the latest iterate of the earlier colours.
  /// Thread-count independent. An all-pairs near field reads the sweep's start positions.
  Coloured
};

struct ImplicitParams {
  double phi = 0.5; ///< 0 explicit, 0.5 trapezoidal, 1 backward Euler
  /// The paper's Gauss-Seidel, also the scenario default (measured faster over the whole of
  /// Example 4, BENCHMARKS.md).
  SweepOrdering ordering = SweepOrdering::GaussSeidel;
  StepControlParams control;
};

void validate(const ImplicitParams& p);

class ImplicitStaggered : public Integrator {
public:
  explicit ImplicitStaggered(ImplicitParams p);
  StepRecord step(System& sys, double tLimit) override;
  double currentDt() const override { return dt_; }
  IntegratorState state() const override { return {dt_, {}, {}, 0.0}; }
  void restore(const IntegratorState& st) override;
  bool keepsStateOnFailure() const override { return true; } ///< a failed attempt is undone
  const ImplicitParams& params() const { return p_; }
  /// The coloured ordering's current colouring (empty for the others).
  const Colouring& colouring() const { return colouring_; }
  /// Coloured: passes cut short by a list rebuild within a sweep, since construction.
  std::size_t colouredRebuilds() const { return colouredRebuilds_; }

private:
  // Phases of one attempt, each readable on its own.
  void saveStartState(const System& sys);
  void restoreStartState(System& sys) const;
  void startForces(System& sys, double dt);
  /// One sweep in the chosen ordering; returns the error w_K of (3.5).
  double sweep(System& sys, double dt);
  double sweepGaussSeidel(System& sys, double dt);
  double sweepJacobi(System& sys, double dt);
  double sweepColoured(System& sys, double dt);
  /// Coloured: recolours if the lists were rebuilt since the last colouring.
  void updateColouring(const System& sys);

  ImplicitParams p_;
  StepController controller_;
  double dt_;
  std::vector<Vec3> r0_, v0_, w0_, f0_, m0_; ///< state and forces at the start of the step
  std::vector<Vec3> fk_, mk_;                ///< Jacobi: forces at the previous iterate
  // Coloured (kept between sweeps: no allocation per sweep).
  Colouring colouring_;
  std::vector<Vec3> rNear_;             ///< all-pairs near field: the sweep's start positions
  std::vector<double> changed_, moved_; ///< per particle, the terms of (3.5)
  std::size_t colouredRebuilds_ = 0;
  std::vector<unsigned char> done_; ///< updated in this sweep
};

} // namespace electrodem
