// The paper's error-controlled step-size rule (docs/model.md §9, Appendix C, Eq. (C.5)) and the PI
// variant: see step_controller.hpp.
#include "electrodem/integrate/step_controller.hpp"

#include "electrodem/core/error.hpp"

#include <algorithm>
#include <cmath>

namespace electrodem {

void validate(const StepControlParams& p) {
  require(std::isfinite(p.tol) && p.tol > 0.0, "tolerance TOL", p.tol, "finite and > 0");
  require(p.maxSweeps >= 1, "maximum sweeps K_d", p.maxSweeps, ">= 1");
  require(std::isfinite(p.order) && p.order > 0.0, "error order p", p.order, "finite and > 0");
  require(std::isfinite(p.dtInitial) && p.dtInitial > 0.0, "initial step dt_0", p.dtInitial,
          "finite and > 0");
  require(std::isfinite(p.dtMax) && p.dtMax >= p.dtInitial, "maximum step dt_max", p.dtMax,
          detail::concat("finite and >= dt_0 = ", p.dtInitial).c_str());
  require(std::isfinite(p.dtMin) && p.dtMin > 0.0 && p.dtMin <= p.dtInitial, "step floor dt_min",
          p.dtMin, detail::concat("finite, > 0 and <= dt_0 = ", p.dtInitial).c_str());
  require(p.growthCap > 1.0, "step growth cap", p.growthCap, "> 1 (infinity for none)");
  require(p.fallbackReduction > 0.0 && p.fallbackReduction < 1.0, "fallback reduction",
          p.fallbackReduction, "in (0, 1)");
  require(p.maxRestartFactor > 0.0 && p.maxRestartFactor <= 1.0, "maximum restart factor",
          p.maxRestartFactor, "in (0, 1] (1 = the paper's rule)");
  require(std::isfinite(p.piIntegral) && p.piIntegral > 0.0, "PI integral gain k_I", p.piIntegral,
          "finite and > 0");
  require(std::isfinite(p.piProportional) && p.piProportional >= 0.0, "PI proportional gain k_P",
          p.piProportional, "finite and >= 0");
}

StepController::StepController(StepControlParams p) : p_(p) {
  validate(p_);
}

double StepController::lambda(double w0, double wK, int K) const {
  // (C.5) with w_0 the first sweep's error; w_0 = w_1 = 1 with the initial iterate r^L (§12.2).
  if (!(wK > 0.0)) return std::numeric_limits<double>::infinity();
  const double ref = w0 > 0.0 ? w0 : 1.0;
  return std::pow(p_.tol / ref, 1.0 / (p_.order * p_.maxSweeps)) /
         std::pow(wK / ref, 1.0 / (p_.order * K));
}

double StepController::errorEstimate(double w0, double wK, int K) const {
  if (!(wK > 0.0)) return 0.0;
  const double ref = w0 > 0.0 ? w0 : 1.0;
  return std::pow(wK / ref, static_cast<double>(p_.maxSweeps) / K) * ref / p_.tol;
}

double StepController::acceptFactor(double w0, double wK, int K, double previous) const {
  if (p_.rule == StepRule::Paper || !(previous > 0.0)) return lambda(w0, wK, K);
  const double e = errorEstimate(w0, wK, K);
  if (!(e > 0.0)) return std::numeric_limits<double>::infinity();
  const double k = p_.order * p_.maxSweeps;
  const double factor =
      std::pow(e, -p_.piIntegral / k) * std::pow(previous / e, p_.piProportional / k);
  // A step whose error estimate is within TOL (e <= 1) is never followed by a smaller one: the
  // proportional part only smooths the growth (a fixed dt_0 = dt_max stays fixed, as (C.5)).
  return e <= 1.0 ? std::max(factor, 1.0) : factor;
}

SweepDecision StepController::decide(double wK, int K) const {
  if (wK / p_.tol <= 1.0 && K <= p_.maxSweeps) return SweepDecision::Accept; // Z_K <= 1
  if (K < p_.maxSweeps) return SweepDecision::Continue;
  return SweepDecision::Restart;
}

double StepController::grow(double dt, double lambda) const {
  double next = std::isfinite(lambda) ? lambda * dt : p_.dtMax;
  next = std::min(next, p_.growthCap * dt);
  return std::min(next, p_.dtMax);
}

double StepController::shrink(double dt, double lambda, double wK, double time) const {
  // (C.5) gives a reduction when K = K_d and Z_K > 1; guard the cases it cannot.
  const double factor = std::min(
      (std::isfinite(lambda) && lambda > 0.0 && lambda < 1.0) ? lambda : p_.fallbackReduction,
      p_.maxRestartFactor);
  const double next = factor * dt;
  if (next < p_.dtMin)
    throw SolverError(
        detail::concat("time step collapsed at t = ", time, " s: dt would fall to ", next,
                       " s below the floor dt_min = ", p_.dtMin, " s (fixed-point error w_K = ", wK,
                       " after K_d = ", p_.maxSweeps, " sweeps, TOL = ", p_.tol,
                       std::isfinite(wK) ? "); the contact stiffness or the fields are too "
                                           "large for the fixed-point iteration to contract"
                                         : "); the sweeps diverged to a non-finite state: a "
                                           "force is NaN or infinite, or far too stiff"),
        std::isfinite(wK) ? FailureKind::StepFloor : FailureKind::Diverged);
  return next;
}

} // namespace electrodem
