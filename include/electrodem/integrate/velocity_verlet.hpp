#pragma once
// Explicit velocity Verlet with a fixed step, for comparison and benchmarks. Velocity-
// dependent forces (damping, friction, drag) see the half-step velocity; the magnetic part
// of the Lorentz force, q v x B, is a Boris rotation (docs/model.md §5, "Velocity Verlet and
// B"), which keeps the speed of a gyration to round-off.
#include "electrodem/core/vec3.hpp"
#include "electrodem/integrate/integrator.hpp"

#include <vector>

namespace electrodem {

class ParticleStore;
struct LorentzLaw;

/// How velocity Verlet applies q v x B.
enum class MagneticPush {
  /// Each half kick of a charged particle where B acts is a Boris step of dt/2: a quarter
  /// kick by the other forces, the Boris rotation about B at its centre over dt/2, a quarter
  /// kick. |v| is kept in B alone, the synchronised velocity has the E x B drift as a fixed
  /// point, and the step is symmetric (second order).
  Boris,
  /// q v x B with the other forces, at the half-step velocity: the gyration is explicit
  /// Euler, its speed grows by sqrt(1 + (|omega| dt)^2) per step, exp(omega^2 dt T / 2) over
  /// T. Kept to show what the rotation mends; no scenario selects it.
  InForce
};

class VelocityVerlet : public Integrator {
public:
  explicit VelocityVerlet(double dt, MagneticPush push = MagneticPush::Boris);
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
  /// With the Boris push: takes q v x B (at the positions and velocities the forces were
  /// evaluated at) out of f_, which then holds the other forces.
  void removeMagnetic(const ParticleStore& s, const LorentzLaw& lorentz);

  double dt_;
  MagneticPush push_;
  double forcesDt_ = 0.0; ///< dt the cached forces were computed with
  std::vector<Vec3> f_, m_;
  bool haveForces_ = false;
};

} // namespace electrodem
