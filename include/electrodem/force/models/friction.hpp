#pragma once
// Tangential friction laws (docs/model.md §3, paper (2.8)-(2.11); §12.5-§12.7).
// dvt is the tangential contact-point relative velocity v^c_j,t - v^c_i,t; the force returned
// acts on i. fn is the normal repulsion (2.3) alone (§12.5).
#include "electrodem/core/vec3.hpp"

#include <cmath>
#include <variant>

namespace electrodem {

/// Where a force is evaluated: at the start-of-step state L, or at a trial state L+1.
/// Only laws with history (the Cundall-Strack spring) tell the two apart.
enum class EvalPoint { Start, Trial };

// Each law says whether it keeps the tangential spring (kNeedsHistory) and reads the contact
// area and R* (kReadsArea, kReadsEffectiveRadius), so that the contact kernel skips what no
// chosen law needs (LawCapabilities, contact_law_set.hpp).

/// What a friction law may read about one contact (filled by name: `{.dvt = u, ...}`).
struct FrictionInput {
  Vec3 dvt;          ///< tangential contact-point relative velocity
  Vec3 n;            ///< unit normal i -> j
  double area = 0.0; ///< contact area
  double fn = 0.0;   ///< normal repulsion |F^n|
  double dt = 0.0;   ///< current step size (the stick force is a one-step spring)
  double kf = 0.0;   ///< stick stiffness K_f (2.8)
  double muS = 0.0;  ///< static friction coefficient (2.9)
  double muD = 0.0;  ///< dynamic friction coefficient (2.10)
  double kt = 0.0;   ///< Cundall-Strack spring stiffness (§12.7)
  Vec3 spring;       ///< stored tangential displacement (history), zero if none
  EvalPoint at = EvalPoint::Start;
  // Read only by the Mindlin law (filled when Friction::kNeedsNormalDamping):
  double fnTotal = 0.0;       ///< repulsion plus normal damping |F^n| - eta_n (dv.n), signed
  double contactRadius = 0.0; ///< Hertz contact radius a = sqrt(R* delta)
  double shearStar = 0.0;     ///< effective shear modulus G*
  double etaN = 0.0;          ///< normal damping coefficient eta_n
};

struct FrictionOutput {
  Vec3 force{};
  Vec3 spring{}; ///< displacement to store if this state is accepted
};

/// The paper's regularized stick/slip law:
///   stick  if K_f |dv_t| A dt < mu_s |F^n|:  F = K_f |dv_t| A dt tau
///   slip   otherwise:                        F = mu_d |F^n| tau,  tau = dv_t / |dv_t|
struct RegularizedStickSlip {
  static constexpr bool kNeedsHistory = false;
  static constexpr bool kReadsArea = true;
  static constexpr bool kReadsEffectiveRadius = false;
  FrictionOutput force(const FrictionInput& in) const {
    const double speed = norm(in.dvt);
    if (speed == 0.0) return {};
    const double stick = in.kf * speed * in.area * in.dt;
    if (stick < in.muS * in.fn) return {.force = (in.kf * in.area * in.dt) * in.dvt};
    return {.force = (in.muD * in.fn / speed) * in.dvt};
  }
};

/// Cundall-Strack tangential spring with history (§12.7 alternative): the stored tangential
/// displacement xi is rotated into the current tangent plane, advanced by dv_t dt at a trial
/// state, and F = k_t xi is capped by the Coulomb limit: if |F| > mu_s |F^n|, F is scaled to
/// mu_d |F^n| and xi to F / k_t (the spring slips).
struct CundallStrack {
  static constexpr bool kNeedsHistory = true;
  static constexpr bool kReadsArea = false;
  static constexpr bool kReadsEffectiveRadius = false;
  FrictionOutput force(const FrictionInput& in) const {
    Vec3 xi = in.spring;
    const double len = norm(xi);
    if (len > 0.0) {
      xi = tangential(xi, in.n);
      const double lt = norm(xi);
      xi = lt > 0.0 ? xi * (len / lt) : Vec3{};
    }
    if (in.at == EvalPoint::Trial) xi += in.dt * in.dvt;
    Vec3 f = in.kt * xi;
    const double fmag = norm(f);
    if (fmag > in.muS * in.fn && fmag > 0.0) {
      f *= in.muD * in.fn / fmag;
      xi = f / in.kt;
    }
    return {.force = f, .spring = xi};
  }
};

/// Mindlin tangential spring with history and viscous damping, as LAMMPS' pair_style granular
/// `tangential mindlin NULL x_gamma mu` (pair_granular.cpp, 29 Sep 2021):
///   k_t = 8 G* a, eta_t = x_gamma eta_n; xi is rotated into the tangent plane (only when
///   |xi.n| k_t > 1e-10 mu |F_n,tot|, as LAMMPS) keeping its length, advanced by dv_t dt at a
///   trial state; F = k_t xi + eta_t dv_t; if |F| > mu |F_n,tot| (elastic plus damping normal
///   force), F is scaled to mu |F_n,tot| and xi = (F - eta_t dv_t) / k_t.
/// In electrodem's convention (dv = j minus i, force on i) xi = -history_LAMMPS. Uses mu_s.
/// With this law the kernel also takes LAMMPS' lever arms (contact-point velocity from the
/// radii, moment lever R - delta/2, R at walls) in place of the contact-plane ones (A.1).
struct MindlinFriction {
  static constexpr bool kNeedsHistory = true;
  static constexpr bool kReadsArea = false;
  static constexpr bool kReadsEffectiveRadius = true; ///< the contact radius sqrt(R* delta)
  static constexpr bool kNeedsNormalDamping = true;
  /// LAMMPS' lever arms: see UsesLammpsLevers (contact_kernel.hpp).
  static constexpr bool kLammpsLevers = true;
  double dampingRatio = 1.0; ///< x_gamma,t: eta_t = x_gamma eta_n
  FrictionOutput force(const FrictionInput& in) const {
    const double kt = 8.0 * in.shearStar * in.contactRadius;
    const double etaT = dampingRatio * in.etaN;
    const double fsCrit = in.muS * std::abs(in.fnTotal);
    Vec3 xi = in.spring;
    const double rsht = dot(xi, in.n);
    if (std::abs(rsht) * kt > 1e-10 * fsCrit) {
      const double len = norm(xi);
      xi -= rsht * in.n;
      const double lt = norm(xi);
      xi *= lt > 0.0 ? len / lt : 0.0;
    }
    if (in.at == EvalPoint::Trial) xi += in.dt * in.dvt;
    Vec3 f = kt * xi + etaT * in.dvt;
    const double fs = norm(f);
    if (fs > fsCrit) {
      if (norm2(xi) != 0.0 && kt > 0.0) {
        f *= fsCrit / fs;
        xi = (f - etaT * in.dvt) / kt;
      } else {
        f = Vec3{};
      }
    }
    return {.force = f, .spring = xi};
  }
};

/// Frictionless contacts.
struct NoFriction {
  static constexpr bool kNeedsHistory = false;
  static constexpr bool kReadsArea = false;
  static constexpr bool kReadsEffectiveRadius = false;
  FrictionOutput force(const FrictionInput&) const { return {}; }
};

using FrictionLaw = std::variant<RegularizedStickSlip, CundallStrack, NoFriction, MindlinFriction>;

} // namespace electrodem
