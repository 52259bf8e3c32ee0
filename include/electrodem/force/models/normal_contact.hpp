#pragma once
// Normal contact laws: magnitude of the normal repulsion |F^n_ij| (docs/model.md §3, paper (2.3)).
// The force on i is -|F^n| n_ij. Each law is a value type with one pure function.
#include "electrodem/force/models/power.hpp"

#include <cmath>
#include <variant>

namespace electrodem {

/// What a normal law may read about one contact (filled by name: `{.delta = d, ...}`).
struct NormalInput {
  double delta = 0.0;      ///< overlap [m]
  double eps = 0.0;        ///< strain-like overlap (2.4)
  double area = 0.0;       ///< contact area A_ij (A.1)
  double kp = 0.0;         ///< K_p,ij after thermal softening (4.1)-(4.2)
  double pp = 0.0;         ///< exponent p_p
  double rStar = 0.0;      ///< effective radius R_i R_j / (R_i + R_j) (R_i for a plane)
  double youngsStar = 0.0; ///< effective modulus E*
};

// Each law says which of the inputs that cost a computation it reads (the contact area,
// the effective radius) and that it keeps no history, so that the contact kernel computes
// only those (LawCapabilities, contact_law_set.hpp).

/// The paper's law (2.3): |F^n| = K_p eps^p_p A.
struct ZohdiPowerLaw {
  static constexpr bool kReadsArea = true;
  static constexpr bool kReadsEffectiveRadius = false;
  static constexpr bool kNeedsHistory = false;
  double repulsion(const NormalInput& in) const {
    return in.kp * powExponent(in.eps, in.pp) * in.area;
  }
};

/// Hertz: |F^n| = (4/3) E* sqrt(R*) delta^(3/2), for comparison with other DEM codes.
/// Its stiffness is E* from the species' Young's moduli and Poisson ratios; K_p is not used.
struct HertzLaw {
  static constexpr bool kReadsArea = false;
  static constexpr bool kReadsEffectiveRadius = true;
  static constexpr bool kNeedsHistory = false;
  double repulsion(const NormalInput& in) const {
    return (4.0 / 3.0) * in.youngsStar * std::sqrt(in.rStar) * in.delta * std::sqrt(in.delta);
  }
};

/// Linear spring (Hooke): |F^n| = K_p,ij delta, with K_p,ij read as a spring constant [N/m].
/// Pair it with the "linear_dashpot" dissipation to obtain the classic spring-dashpot model.
struct HookeLaw {
  static constexpr bool kReadsArea = false;
  static constexpr bool kReadsEffectiveRadius = false;
  static constexpr bool kNeedsHistory = false;
  double repulsion(const NormalInput& in) const { return in.kp * in.delta; }
};

using NormalLaw = std::variant<ZohdiPowerLaw, HertzLaw, HookeLaw>;

} // namespace electrodem
