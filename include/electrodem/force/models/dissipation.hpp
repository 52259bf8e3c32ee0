#pragma once
// Contact dissipation F^d_ij = c dv A_ij (docs/model.md §3, paper (2.7)) and its variants.
#include "electrodem/core/vec3.hpp"

#include <cmath>
#include <cstddef>
#include <iterator>
#include <type_traits>
#include <utility>

namespace electrodem {

enum class DissipationMode {
  ContactPoint,  ///< default: dv = v^c_j - v^c_i at the contact point, produces moments
  Centre,        ///< the paper's literal form: dv = v_j - v_i, NO moment (docs/model.md §3)
  Normal,        ///< normal component only: c A (dv.n) n
  LinearDashpot, ///< c (dv.n) n without the area: the dashpot of a Hooke spring-dashpot
  None,
  Tsuji ///< eta_n (dv.n) n, eta_n = alpha(e) sqrt(m_eff k_n): LAMMPS `damping tsuji`
};

/// Tsuji et al. (1992) fit of the damping prefactor alpha to the restitution e, as LAMMPS'
/// pair_style granular uses it: alpha = 1.2728 - 4.2783 e + 11.087 e^2 - 22.348 e^3
/// + 27.467 e^4 - 18.022 e^5 + 4.8218 e^6 (alpha(1) ~ 3e-4, not exactly 0).
inline double tsujiAlpha(double e) {
  return 1.2728 - 4.2783 * e + 11.087 * e * e - 22.348 * e * e * e + 27.467 * e * e * e * e -
         18.022 * e * e * e * e * e + 4.8218 * e * e * e * e * e * e;
}

/// Tsuji's normal damping coefficient eta_n = alpha sqrt(m_eff k_n) [N s/m], where k_n is the
/// secant stiffness |F^n| / delta at the contact: (4/3) E* a for Hertz (a = sqrt(R* delta)),
/// the spring constant for Hooke. LAMMPS: damp_normal = sqrt(meff*knfac), knfac = E*a.
inline double tsujiDampingCoefficient(double alpha, double mEff, double secantStiffness) {
  return alpha * std::sqrt(mEff * secantStiffness);
}

/// Every mode, in the enum's order: the contact kernel is compiled for each
/// (visitDissipationMode); a mode added to the enum is added here too.
inline constexpr DissipationMode kDissipationModes[] = {
    DissipationMode::ContactPoint,  DissipationMode::Centre, DissipationMode::Normal,
    DissipationMode::LinearDashpot, DissipationMode::None,   DissipationMode::Tsuji};

/// Calls f(std::integral_constant<DissipationMode, mode>{}): the mode as a compile-time
/// constant, for each of kDissipationModes.
template <class F>
void visitDissipationMode(DissipationMode mode, F&& f) {
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    const bool found =
        ((mode == kDissipationModes[I]
              ? (f(std::integral_constant<DissipationMode, kDissipationModes[I]>{}), true)
              : false) ||
         ...);
    (void)found;
  }
  (std::make_index_sequence<std::size(kDissipationModes)>{});
}

/// The dissipative force on i. dvContact: contact-point relative velocity (j minus i);
/// dvCentre: centre relative velocity; n: unit normal i -> j; c: coefficient. Each mode's
/// formula is written once, in forceOf / normalCoefficientOf; the runtime members dispatch
/// to them, the contact kernel calls them with the mode as a compile-time constant.
struct DissipationLaw {
  DissipationMode mode = DissipationMode::ContactPoint;

  /// What a mode reads: the contact area A_ij (A.1), the effective mass (Tsuji's eta_n).
  static constexpr bool readsArea(DissipationMode m) {
    return m == DissipationMode::ContactPoint || m == DissipationMode::Centre ||
           m == DissipationMode::Normal;
  }
  static constexpr bool readsEffectiveMass(DissipationMode m) {
    return m == DissipationMode::Tsuji;
  }
  /// Only the contact-point form acts at the contact point; the others act at the centres.
  static constexpr bool producesMoment(DissipationMode m) {
    return m == DissipationMode::ContactPoint;
  }

  /// etaN: the Tsuji coefficient tsujiDampingCoefficient(), read only by the Tsuji mode.
  template <DissipationMode M>
  static Vec3 forceOf(const Vec3& dvContact, const Vec3& dvCentre, const Vec3& n, double area,
                      double c, double etaN) {
    if constexpr (M == DissipationMode::ContactPoint) return c * area * dvContact;
    if constexpr (M == DissipationMode::Centre) return c * area * dvCentre;
    if constexpr (M == DissipationMode::Normal) return (c * area * dot(dvContact, n)) * n;
    if constexpr (M == DissipationMode::LinearDashpot) return (c * dot(dvContact, n)) * n;
    if constexpr (M == DissipationMode::Tsuji) return (etaN * dot(dvContact, n)) * n;
    return {};
  }
  /// The normal damping coefficient eta_n with F^d.n = eta_n (dv.n) (0 without damping); the
  /// Mindlin friction scales its tangential damping from it, as LAMMPS does.
  template <DissipationMode M>
  static double normalCoefficientOf(double area, double c, double etaN) {
    if constexpr (readsArea(M)) return c * area;
    if constexpr (M == DissipationMode::LinearDashpot) return c;
    if constexpr (M == DissipationMode::Tsuji) return etaN;
    return 0.0;
  }

  Vec3 force(const Vec3& dvContact, const Vec3& dvCentre, const Vec3& n, double area, double c,
             double etaN = 0.0) const {
    Vec3 f;
    visitDissipationMode(mode, [&](auto m) {
      f = forceOf<decltype(m)::value>(dvContact, dvCentre, n, area, c, etaN);
    });
    return f;
  }
  double normalCoefficient(double area, double c, double etaN) const {
    double eta = 0.0;
    visitDissipationMode(
        mode, [&](auto m) { eta = normalCoefficientOf<decltype(m)::value>(area, c, etaN); });
    return eta;
  }
  bool producesMoment() const { return producesMoment(mode); }
};

/// A dissipation mode known at compile time: DissipationLaw as the contact kernel takes it
/// (chooseLaw), with what the mode reads (LawCapabilities).
template <DissipationMode M>
struct FixedDissipation {
  static constexpr DissipationMode kMode = M;
  static constexpr bool kReadsArea = DissipationLaw::readsArea(M);
  static constexpr bool kReadsEffectiveMass = DissipationLaw::readsEffectiveMass(M);
  static constexpr bool kReadsEffectiveRadius = false;
  static constexpr bool kNeedsHistory = false;
};

} // namespace electrodem
