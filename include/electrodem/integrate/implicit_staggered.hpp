#pragma once
// The implicit phi-scheme (docs/model.md §9, paper (3.1)-(3.5)) solved by staggered Gauss-Seidel
// fixed-point sweeps with the error-controlled adaptive step of Appendix C.
#include "electrodem/core/vec3.hpp"
#include "electrodem/integrate/anderson.hpp"
#include "electrodem/integrate/integrator.hpp"
#include "electrodem/integrate/step_controller.hpp"
#include "electrodem/neighbor/colouring.hpp"

#include <vector>

namespace electrodem {

class ParticleStore;

/// Order of the particle updates within one fixed-point sweep.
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

/// How the sweeps of one step are combined.
enum class Acceleration {
  None,    ///< the paper's plain fixed-point iteration: each sweep starts from the last
  Anderson ///< Anderson mixing of the sweep map over a window of past sweeps (anderson.hpp)
};

/// The iterate the first sweep of a step starts from.
enum class Predictor {
  None,     ///< the start state r^L, v^L (the paper: w_1 = 1, §12.2)
  Explicit, ///< one explicit phi-step with F^{L+1} taken as F^L: v = v^L + dt F^L / m,
            ///< r = r^L + dt (phi v + (1 - phi) v^L); likewise the spin
  /// As Explicit with F^{L+1} extrapolated linearly from the start forces of this step and
  /// the last accepted one: F^L + (dt / dt_prev) (F^L - F^{L-1}) (Explicit on a first step).
  Extrapolated
};

struct ImplicitParams {
  double phi = 0.5; ///< 0 explicit, 0.5 trapezoidal, 1 backward Euler
  // Defaults chosen by measurement (BENCHMARKS.md "Implicit solver"): with Anderson
  // mixing and the extrapolated predictor Example 4 takes 2.5 sweeps per step and no restart,
  // and Jacobi sweeps are then as fast as Gauss-Seidel on one thread and 1.3x faster on two.
  // The paper's solver: GaussSeidel, Acceleration::None, Predictor::None.
  SweepOrdering ordering = SweepOrdering::Jacobi;
  Acceleration acceleration = Acceleration::Anderson;
  AndersonParams anderson; ///< used with Acceleration::Anderson
  Predictor predictor = Predictor::Extrapolated;
  StepControlParams control;
};

void validate(const ImplicitParams& p);

class ImplicitStaggered : public Integrator {
public:
  explicit ImplicitStaggered(ImplicitParams p);
  StepRecord step(System& sys, double tLimit) override;
  double currentDt() const override { return dt_; }
  /// dt, the PI rule's memory and the extrapolated predictor's forces of the last step.
  IntegratorState state() const override {
    return {.dt = dt_,
            .force = fPrev_,
            .moment = mPrev_,
            .forceDt = dtPrev_,
            .controllerMemory = previousError_};
  }
  void restore(const IntegratorState& st) override;
  /// Compacts the extrapolated predictor's forces of the last step and drops the colouring;
  /// the rest (start state, Anderson window, Jacobi forces) is rebuilt at every step.
  void particlesRemoved(std::span<const std::size_t> removed) override;
  void particlesAdded(std::size_t count) override;
  void particlesReordered(std::span<const std::size_t> order) override;
  bool keepsStateOnFailure() const override { return true; } ///< a failed attempt is undone
  const ImplicitParams& params() const { return p_; }
  /// Anderson: safeguard fall-backs since construction (for benchmarks).
  long andersonFallbacks() const { return mixer_.fallbacks(); }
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
  /// (3.1), (3.2) and the spin's update for particle i with F^{L+1}, M^{L+1} = f, m.
  struct PhiUpdate {
    Vec3 r, v, w;
    bool finite() const { return isFinite(r) && isFinite(v) && isFinite(w); }
    void storeInto(ParticleStore& s, std::size_t i) const;
  };
  PhiUpdate phiUpdate(const ParticleStore& s, std::size_t i, const Vec3& f, const Vec3& m,
                      double dt) const;
  /// (3.2): r^{L+1} of particle i from v^{L+1}.
  Vec3 positionFrom(std::size_t i, const Vec3& v, double dt) const;
  /// Predictor::Explicit/Extrapolated: sets the state to the estimate from the start forces;
  /// false (the state then partly written) when the estimate is not finite.
  bool predict(System& sys, double dt) const;
  /// Anderson: the state as one flat vector (v_i, R_i w_i per particle: both in m/s, so the
  /// least squares weighs spin and translation alike), and back (r from (3.2)).
  void pack(const System& sys, std::vector<double>& x) const;
  void unpack(System& sys, const std::vector<double>& x, double dt) const;
  void mix(System& sys, double dt, bool reset);
  double sweepColoured(System& sys, double dt);
  /// Coloured: recolours if the lists were rebuilt since the last colouring.
  void updateColouring(const System& sys);

  ImplicitParams p_;
  StepController controller_;
  double dt_;
  std::vector<Vec3> r0_, v0_, w0_, f0_, m0_; ///< state and forces at the start of the step
  std::vector<Vec3> fk_, mk_;                ///< Jacobi: forces at the previous iterate
  AndersonMixer mixer_;
  std::vector<double> iterate_, image_; ///< Anderson: x_k and G(x_k), packed
  std::vector<std::uint8_t> counted_;   ///< Anderson: the particles this process owns
  double previousError_ = 0.0;          ///< e_{n-1} of the PI rule (0: none)
  std::vector<Vec3> fPrev_, mPrev_;     ///< Extrapolated: start forces of the last step
  double dtPrev_ = 0.0;                 ///< and its size (0: none)
  // Coloured (kept between sweeps: no allocation per sweep).
  Colouring colouring_;
  std::vector<Vec3> rNear_;             ///< all-pairs near field: the sweep's start positions
  std::vector<double> changed_, moved_; ///< per particle, the terms of (3.5)
  std::size_t colouredRebuilds_ = 0;
  std::vector<unsigned char> done_; ///< updated in this sweep
};

} // namespace electrodem
