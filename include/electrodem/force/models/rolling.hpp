#pragma once
// Rolling resistance: a moment opposing the relative rolling of two contacting bodies. The
// paper mentions it without a law (docs/model.md §3: optional, off by default); the laws here
// are LIGGGHTS' `rolling_friction cdt` (constant directional torque, rolling_model_cdt.h) and a
// viscous rolling damping (LAMMPS' `rolling sds` without spring and cap).
#include "electrodem/core/error.hpp"
#include "electrodem/core/vec3.hpp"

#include <algorithm>
#include <cmath>
#include <variant>

namespace electrodem {

/// What a rolling law may read about one contact (filled by name: `{.n = n, ...}`).
struct RollingInput {
  Vec3 n;            ///< unit normal i -> j
  Vec3 wi, wj;       ///< spins of i and of the partner (zero for a wall)
  double fn = 0.0;   ///< normal repulsion |F^n| (2.3) alone, as the friction limit (§12.5)
  double rEff = 0.0; ///< R_i R_j / (R_i + R_j), R_i for a wall (ContactInput::rStar)
  double muR = 0.0;  ///< rolling friction coefficient mu_r of the pair (PairParams::muR)
};

/// No rolling resistance (the default): the kernel adds nothing, so results are those of a
/// model without the law, bit for bit.
struct NoRolling {
  static constexpr bool kReadsArea = false;
  static constexpr bool kReadsEffectiveRadius = false;
  static constexpr bool kNeedsHistory = false;
  bool moment(const RollingInput&, Vec3&) const { return false; }
};

/// Constant directional torque (LIGGGHTS `rolling_friction cdt`): with the relative rolling
/// spin w_r = (w_i - w_j) projected onto the contact plane, the moment on i is
///   M_r = -mu_r R_eff |F^n| w_r / max(|w_r|, w_reg)          (on the partner: -M_r),
/// a torque of constant magnitude mu_r R_eff |F^n| against the rolling direction once
/// |w_r| >= w_reg. Spin about the normal (w_r.n) gives no torque. LIGGGHTS divides by |w_i - w_j|
/// before it removes the normal part, so there a spin about the normal weakens the torque; here
/// it does not.
/// Regularisation: the sign function w_r / |w_r| jumps at w_r = 0, so a sphere at rest would
/// see the torque flip every step and the implicit fixed-point sweep (§9, §12.1) would not
/// converge. Below w_reg the law is a viscous rotational damper of coefficient
/// eta_r = mu_r R_eff |F^n| / w_reg, as the stick branch of (2.8) regularises friction. A sweep
/// contracts in that branch while rho = phi dt eta_r / I < 1: for a sphere of radius R on a
/// wall (I = 2/5 m R^2) rho = 2.5 phi dt mu_r (|F^n| / m) / (R w_reg); with the default
/// w_reg = 0.1 rad/s, phi = 0.5, dt = 2.5e-4 s, mu_r = 0.1 and R = 0.05 m, rho < 1 for
/// |F^n| < 16 m g. Velocity Verlet needs dt eta_r / I < 2 (half that bound on w_reg).
struct ConstantDirectionalTorque {
  static constexpr bool kReadsArea = false;
  static constexpr bool kReadsEffectiveRadius = true; ///< rEff
  static constexpr bool kNeedsHistory = false;
  double omegaReg = 0.1; ///< w_reg [rad/s]: below it the torque is proportional to w_r
  /// Throws InvalidArgument unless w_reg is finite and > 0 (validate(ForceModel)).
  void validate() const {
    require(std::isfinite(omegaReg) && omegaReg > 0.0, "rolling w_reg", omegaReg,
            "finite and > 0 [rad/s]");
  }
  /// The moment on i into m; false (m untouched) when there is none (mu_r |F^n| = 0 or w_r = 0).
  bool moment(const RollingInput& in, Vec3& m) const {
    const double magnitude = in.muR * in.rEff * in.fn;
    if (!(magnitude > 0.0)) return false;
    const Vec3 wr = tangential(in.wi - in.wj, in.n);
    const double speed = norm(wr);
    if (speed == 0.0) return false;
    m = (-magnitude / std::max(speed, omegaReg)) * wr;
    return true;
  }
};

/// Viscous rolling damping: with w_r the relative rolling spin as above, the moment on i is
///   M_r = -eta_r R_eff^2 w_r          (on the partner: -M_r),
/// a tangential dashpot of coefficient eta_r on the rolling velocity v_r = R_eff w_r x n at
/// lever R_eff: LAMMPS' pair_style granular `rolling sds` with k_roll = 0 and no Coulomb cap
/// (its torque R_eff n x (-gamma_roll v_roll)). It needs no history and no regularisation (it
/// is linear in w_r); a sphere spinning on a fixed contact decays as exp(-eta_r R_eff^2 t / I).
/// Velocity Verlet needs dt eta_r R_eff^2 / I < 2, the implicit sweep phi dt eta_r R_eff^2 / I
/// < 1 (as ConstantDirectionalTorque below w_reg).
struct ViscousRolling {
  static constexpr bool kReadsArea = false;
  static constexpr bool kNeedsHistory = false;
  double damping = 0.0; ///< eta_r [N s/m]; 0: no torque
  /// The moment on i into m; false (m untouched) when eta_r = 0.
  bool moment(const RollingInput& in, Vec3& m) const {
    if (!(damping > 0.0)) return false;
    m = (-damping * in.rEff * in.rEff) * tangential(in.wi - in.wj, in.n);
    return true;
  }
  /// Throws InvalidArgument unless eta_r is finite and >= 0 (validate(ForceModel)).
  void validate() const {
    require(std::isfinite(damping) && damping >= 0.0, "rolling damping eta_r", damping,
            "finite and >= 0 [N s/m]");
  }
};

using RollingLaw = std::variant<NoRolling, ConstantDirectionalTorque, ViscousRolling>;

} // namespace electrodem
