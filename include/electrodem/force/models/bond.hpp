#pragma once
// Bonding (docs/model.md §4, paper (2.12)-(2.13); history rule §12.4).
#include "electrodem/core/vec3.hpp"
#include "electrodem/force/models/power.hpp"

namespace electrodem {

/// Bond activation and bond forces. A bond is made on an accepted state with eps > epsCrit
/// and persists while the pair stays in contact (delta > 0); it breaks when they separate.
struct BondLaw {
  static constexpr bool kReadsArea = true; ///< both forces scale with A (LawCapabilities)
  bool enabled = true;
  double epsCrit = 0.1; ///< critical strain (not legible in the scan; docs/model.md §4 default)

  bool activates(double eps) const { return enabled && eps > epsCrit; }
  /// (2.12): |F^bn| = K_nb eps^p_b A, adhesive (pulls i towards j).
  double adhesion(double eps, double area, double knb, double pb) const {
    return knb * powExponent(eps, pb) * area;
  }
  /// (2.13): F^bt = K_tb |dv_t| A dt tau = K_tb A dt dv_t.
  Vec3 tangential(const Vec3& dvt, double area, double dt, double ktb) const {
    return (ktb * area * dt) * dvt;
  }
};

/// BondLaw with whether a contact may be bonded known at compile time, as the contact kernel
/// takes it (chooseLaw). MayBond false: the kernel reads no bond flag, so it is false only
/// when no history entry is bonded (PairHistory::mayHoldBonds).
template <bool MayBond>
struct FixedBonds : BondLaw {
  static constexpr bool kMayBond = MayBond;
  static constexpr bool kReadsArea = MayBond && BondLaw::kReadsArea;
  static constexpr bool kReadsEffectiveRadius = false;
  static constexpr bool kNeedsHistory = false; ///< the bond flag is kept whatever the laws
};

} // namespace electrodem
