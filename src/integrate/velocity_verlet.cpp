#include "electrodem/integrate/velocity_verlet.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/core/parallel.hpp"
#include "electrodem/force/models/lorentz.hpp"
#include "electrodem/state/particles.hpp"
#include "electrodem/system/system.hpp"

#include <algorithm>
#include <cmath>

namespace electrodem {

VelocityVerlet::VelocityVerlet(double dt, MagneticPush push) : dt_(dt), push_(push) {
  require(std::isfinite(dt) && dt > 0.0, "velocity Verlet step dt", dt, "finite and > 0");
}

IntegratorState VelocityVerlet::state() const {
  IntegratorState st;
  st.dt = dt_;
  if (haveForces_) {
    st.force = f_;
    st.moment = m_;
    st.forceDt = forcesDt_;
  }
  return st;
}

void VelocityVerlet::restore(const IntegratorState& st) {
  require(std::isfinite(st.dt) && st.dt > 0.0, "restored step size dt", st.dt, "finite and > 0");
  require(st.force.size() == st.moment.size(), "restored cached moment count", st.moment.size(),
          detail::concat("the cached force count ", st.force.size()).c_str());
  dt_ = st.dt;
  f_ = st.force;
  m_ = st.moment;
  forcesDt_ = st.forceDt;
  haveForces_ = !f_.empty();
}

void VelocityVerlet::particlesRemoved(std::span<const std::size_t> removed) {
  if (!haveForces_) return;
  eraseIndices(f_, removed);
  eraseIndices(m_, removed);
}

void VelocityVerlet::particlesAdded(std::size_t count) {
  if (count == 0) return;
  haveForces_ = false;
  f_.clear();
  m_.clear();
}

void VelocityVerlet::particlesReordered(std::span<const std::size_t> order) {
  if (!haveForces_) return;
  permuteInto(f_, order);
  permuteInto(m_, order);
}

void VelocityVerlet::removeMagnetic(const ParticleStore& s, const LorentzLaw& lorentz) {
  const auto n = static_cast<std::ptrdiff_t>(s.size());
#pragma omp parallel for schedule(static) if (worthThreads(s.size()))
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    if (s.charge(i) == 0.0) continue;
    const Vec3 b = lorentz.magneticActing(s.position(i));
    if (!(b == Vec3{})) f_[i] -= s.charge(i) * cross(s.velocity(i), b);
  }
}

StepRecord VelocityVerlet::step(System& sys, double tLimit) {
  const double t0 = sys.time();
  const double remaining = tLimit - t0;
  require(remaining > 0.0, "time limit minus current time", remaining, "> 0");
  const bool shortened = landsOnLimit(dt_, remaining);
  const double dt = shortened ? remaining : dt_;
  sys.beginStep();
  auto& s = sys.particles();
  // Without a magnetic field the step is the plain kick-drift-kick (the bits of before).
  const LorentzLaw& lorentz = sys.forceField().model().lorentz;
  const bool boris = push_ == MagneticPush::Boris && lorentz.magneticActive();
  if (!haveForces_ || f_.size() != s.size() || forcesDt_ != dt) {
    sys.computeForces(dt, EvalPoint::Trial, f_, m_);
    if (boris) removeMagnetic(s, lorentz);
    forcesDt_ = dt;
  }
  const double h = 0.5 * dt;
  const auto n = static_cast<std::ptrdiff_t>(s.size());
  // A half kick by the forces; where B acts on a charged particle, a Boris step of dt/2
  // instead (a quarter kick, the rotation by B at its centre over dt/2, a quarter kick), so
  // that the E x B drift is a fixed point of the synchronised velocity, and |v| is kept in
  // B alone (docs/model.md §5, "Velocity Verlet and B").
  const auto kick = [&](std::size_t i) {
    const Vec3 dv = (h / s.mass(i)) * f_[i];
    if (boris && s.charge(i) != 0.0) {
      const Vec3 b = lorentz.magneticActing(s.position(i));
      if (!(b == Vec3{})) {
        const Vec3 quarter = 0.5 * dv;
        s.velocity(i) =
            borisRotation(s.velocity(i) + quarter, (s.charge(i) / s.mass(i)) * b, h) + quarter;
        return;
      }
    }
    s.velocity(i) += dv;
  };
  // Each particle on its own: the same bits for any thread count.
#pragma omp parallel for schedule(static) if (worthThreads(s.size()))
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    kick(i);
    s.angularVelocity(i) += (h / s.inertia(i)) * m_[i];
    s.position(i) += dt * s.velocity(i);
  }
  sys.computeForces(dt, EvalPoint::Trial, f_, m_);
  if (boris) removeMagnetic(s, lorentz);
  // Store the springs and bonds of exactly this force evaluation (velocities at n + 1/2), as
  // LAMMPS does: storing after the second half-kick would advance the springs with v(n+1),
  // which the force just computed never saw.
  sys.commitHistory(dt, /*afterForces=*/true); // the state computeForces just evaluated
  // The first non-finite particle (lowest index, whatever the threads), reported after.
  std::ptrdiff_t bad = n;
#pragma omp parallel for schedule(static) if (worthThreads(s.size())) reduction(min : bad)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    kick(i);
    s.angularVelocity(i) += (h / s.inertia(i)) * m_[i];
    if ((!isFinite(s.velocity(i)) || !isFinite(s.position(i))) && sys.owns(i))
      bad = std::min(bad, ii);
  }
  // Every process stops or none does (a System spread over several: ParallelHook).
  if (!sys.allProcesses(bad == n)) {
    if (bad == n)
      throw SolverError(detail::concat("non-finite state of a particle of another process at t = ",
                                       t0, " with dt = ", dt),
                        FailureKind::NonFinite);
    throw SolverError(detail::concat("non-finite state of particle ",
                                     s.id(static_cast<std::size_t>(bad)), " at t = ", t0,
                                     " with dt = ", dt),
                      FailureKind::NonFinite);
  }
  haveForces_ = true;
  sys.setTime(shortened ? tLimit : t0 + dt);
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
