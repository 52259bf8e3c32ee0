#include "electrodem/integrate/velocity_verlet.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/sim/system.hpp"

#include <cmath>

namespace electrodem {

VelocityVerlet::VelocityVerlet(double dt) : dt_(dt) {
  require(std::isfinite(dt) && dt > 0.0, "velocity Verlet step dt", dt, "finite and > 0");
}

StepRecord VelocityVerlet::step(System& sys, double tLimit) {
  const double t0 = sys.time();
  const double remaining = tLimit - t0;
  require(remaining > 0.0, "time limit minus current time", remaining, "> 0");
  const bool shortened = dt_ >= remaining;
  const double dt = shortened ? remaining : dt_;
  sys.ensurePrepared();
  auto& s = sys.particles();
  if (!haveForces_ || f_.size() != s.size() || forcesDt_ != dt) {
    sys.computeForces(dt, EvalPoint::Trial, f_, m_);
    forcesDt_ = dt;
  }
  const double h = 0.5 * dt;
  for (std::size_t i = 0; i < s.size(); ++i) {
    s.velocity(i) += (h / s.mass(i)) * f_[i];
    s.angularVelocity(i) += (h / s.inertia(i)) * m_[i];
    s.position(i) += dt * s.velocity(i);
  }
  sys.computeForces(dt, EvalPoint::Trial, f_, m_);
  for (std::size_t i = 0; i < s.size(); ++i) {
    s.velocity(i) += (h / s.mass(i)) * f_[i];
    s.angularVelocity(i) += (h / s.inertia(i)) * m_[i];
    if (!isFinite(s.velocity(i)) || !isFinite(s.position(i)))
      throw SolverError(
          detail::concat("non-finite state of particle ", i, " at t = ", t0, " with dt = ", dt));
  }
  haveForces_ = true;
  sys.setTime(shortened ? tLimit : t0 + dt);
  sys.commitHistory(dt);
  StepRecord rec;
  rec.t = sys.time();
  rec.dt = dt;
  rec.sweeps = 1;
  rec.kineticTranslational = translationalKineticEnergy(s);
  rec.kineticRotational = rotationalKineticEnergy(s);
  rec.nextDt = dt_;
  return rec;
}

} // namespace electrodem
