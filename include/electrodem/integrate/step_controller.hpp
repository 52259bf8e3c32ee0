#pragma once
// The paper's error-controlled step-size rule (MODEL.md §9, Appendix C, Eq. (C.5); §12.2,
// §12.13): after sweep K with error w_K,
//   Lambda_K = (TOL / w_0)^(1/(p K_d)) / (w_K / w_0)^(1/(p K)),
// accept when Z_K = w_K / TOL <= 1, sweep again while K < K_d, else shrink and restart.
#include <limits>

namespace electrodem {

struct StepControlParams {
  double tol = 1.0e-5;       ///< TOL (printed "1075": read as 1e-5)
  int maxSweeps = 10;        ///< K_d
  double order = 2.0;        ///< p in (C.5): 2 for second-order problems
  double dtInitial = 2.5e-6; ///< dt_0 [s]
  double dtMax = 2.5e-4;     ///< dt_max [s]
  double dtMin = 1.0e-14;    ///< floor: below it the run stops with SolverError
  /// Optional cap on dt_new / dt per accepted step (§12.13); infinity = the paper's rule.
  double growthCap = std::numeric_limits<double>::infinity();
  /// Factor used when (C.5) cannot give a reduction (non-finite or >= 1) on restart.
  double fallbackReduction = 0.5;
  /// Optional: a restart shrinks dt by at least this factor. (C.5) alone gives only
  /// (TOL/w_Kd)^(1/(p K_d)), about 0.97 when w_Kd = 2 TOL, so a step whose error stalls just
  /// above TOL (e.g. at a stick/slip switch) can restart many times. 1 = the paper's rule.
  double maxRestartFactor = 1.0;
};

/// Throws InvalidArgument naming the bad value (tol <= 0, K_d < 1, dt_max < dt_0, ...).
void validate(const StepControlParams& p);

enum class SweepDecision { Accept, Continue, Restart };

class StepController {
public:
  explicit StepController(StepControlParams p);
  const StepControlParams& params() const { return p_; }

  /// Lambda_K of (C.5). w0 is the first sweep's error. Returns +infinity when w_K = 0.
  double lambda(double w0, double wK, int K) const;
  /// What to do after sweep K with error wK.
  SweepDecision decide(double wK, int K) const;
  /// Step size after accepting a step of size dt with factor lambda (capped by dt_max and
  /// the growth cap).
  double grow(double dt, double lambda) const;
  /// Step size for a restart after a failed attempt of size dt; throws SolverError below the
  /// floor, naming dt, the floor and the error reached.
  double shrink(double dt, double lambda, double wK, double time) const;

private:
  StepControlParams p_;
};

} // namespace electrodem
