#pragma once
// The paper's error-controlled step-size rule (docs/model.md §9, Appendix C, Eq. (C.5); §12.2,
// §12.13): after sweep K with error w_K,
//   Lambda_K = (TOL / w_0)^(1/(p K_d)) / (w_K / w_0)^(1/(p K)),
// accept when Z_K = w_K / TOL <= 1, sweep again while K < K_d, else shrink and restart.
#include <limits>

namespace electrodem {

/// How an accepted step's error sets the next step size.
enum class StepRule {
  /// The paper's (C.5): an integral controller on the error estimate e_n below.
  Paper,
  /// A proportional-integral controller on the same estimate (Gustafsson 1991):
  ///   Lambda = e_n^(-k_I / (p K_d)) (e_{n-1} / e_n)^(k_P / (p K_d)).
  /// k_I = 1, k_P = 0 is (C.5). After a step with e <= 1 the factor is at least 1 (the
  /// proportional part only smooths growth). Restarts shrink by (C.5) and forget e_{n-1}.
  PI
};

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
  StepRule rule = StepRule::Paper;
  double piIntegral = 0.3;     ///< k_I of the PI rule
  double piProportional = 0.4; ///< k_P of the PI rule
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
  /// The error estimate (C.5) controls: e = (w_K / w_0)^(K_d / K) w_0 / TOL, the error K_d
  /// sweeps at the observed contraction would reach, relative to TOL; (C.5) is
  /// Lambda = e^(-1 / (p K_d)). 0 when w_K = 0.
  double errorEstimate(double w0, double wK, int K) const;
  /// The growth factor of an accepted step under the chosen rule; previous is e_{n-1}
  /// (<= 0: none, e.g. the first step or after a restart, where PI acts as (C.5)).
  double acceptFactor(double w0, double wK, int K, double previous) const;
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
