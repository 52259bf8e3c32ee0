#pragma once
// What one accepted step reports to the caller (t, dt, K, error, restarts, energies).

namespace electrodem {

struct StepRecord {
  double t = 0.0;     ///< time after the step
  double dt = 0.0;    ///< size of the accepted step
  int sweeps = 0;     ///< fixed-point sweeps K of the accepted attempt (1 for explicit)
  double error = 0.0; ///< final iteration error w_K (3.5); 0 for explicit
  int restarts = 0;   ///< rejected attempts before acceptance
  double kineticTranslational = 0.0; ///< sum 1/2 m v^2
  double kineticRotational = 0.0;    ///< sum 1/2 I w^2
  double nextDt = 0.0;               ///< step size proposed for the next step
};

} // namespace electrodem
