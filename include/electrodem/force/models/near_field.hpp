#pragma once
// Near-field ionization interaction (docs/model.md §5, paper (2.15)).
//   F^nf_ij = (alpha1_ij d^-beta1 - alpha2_ij d^-beta2) n_ij
// positive along n_ij = attraction of i towards j.
#include "electrodem/core/vec3.hpp"
#include "electrodem/force/models/multipole.hpp"
#include "electrodem/force/models/power.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <numbers>

namespace electrodem {

/// Which particle measure s enters alpha_ij = abar s_i s_j c_i c_j.
enum class NearFieldBasis { Charge, SurfaceArea, Volume, Mass };

/// How the all-pairs sum is evaluated: every pair (exact, O(N^2)) or by a Barnes-Hut tree
/// with opening angle theta (O(N log N); MultipoleTree).
enum class NearFieldSum { Direct, Tree };

struct NearFieldLaw {
  bool enabled = false;
  NearFieldBasis basis = NearFieldBasis::Mass; ///< the paper's examples (docs/model.md §5)
  double abar1 = 0.5, beta1 = 1.0;             ///< attraction
  double abar2 = 0.01, beta2 = 2.0;            ///< repulsion
  /// Centre-distance cut-off ("radius of influence", Remark 3); infinity means all pairs.
  /// 0.5 m: calibrated against the paper's figures (docs/calibration.md), the scenario default.
  double cutoff = 0.5;
  /// Optional smooth switch-off over the outer fraction `taper` of the cut-off: the force is
  /// multiplied by S = u^2 (3 - 2u), u = (r_c - d) / (taper r_c), for d > (1 - taper) r_c.
  /// 0 = the sharp cut-off. A sharp cut-off makes the force jump when a pair crosses r_c,
  /// which can stall the fixed-point sweeps (the error then plateaus above TOL).
  double taper = 0.1;
  /// All pairs only: the direct sum or the tree, and the tree's opening angle.
  NearFieldSum sum = NearFieldSum::Direct;
  double theta = 0.5;

  bool allPairs() const { return !std::isfinite(cutoff); }

  /// The switching factor S(d) in [0, 1] (1 inside the untapered range).
  double switching(double d) const {
    if (taper <= 0.0 || !std::isfinite(cutoff)) return d < cutoff ? 1.0 : 0.0;
    if (d >= cutoff) return 0.0;
    const double inner = (1.0 - taper) * cutoff;
    if (d <= inner) return 1.0;
    return smoothstep((cutoff - d) / (taper * cutoff));
  }
  /// S(u) = u^2 (3 - 2u), u in [0, 1] the position in the tapered band from its outer edge.
  static double smoothstep(double u) { return u * u * (3.0 - 2.0 * u); }

  /// The measure s_i of one particle for the chosen basis.
  double measure(double radius, double mass, double charge) const {
    switch (basis) {
    case NearFieldBasis::Charge:
      return charge;
    case NearFieldBasis::SurfaceArea:
      return 4.0 * std::numbers::pi * radius * radius;
    case NearFieldBasis::Volume:
      return (4.0 / 3.0) * std::numbers::pi * radius * radius * radius;
    case NearFieldBasis::Mass:
      return mass;
    }
    return 0.0;
  }

  /// Signed force magnitude along n_ij for a pair whose signed measures are
  /// si = s_i c_i and sj = s_j c_j: alpha_k = abar_k si sj.
  double magnitude(double d, double si, double sj) const {
    const double ss = si * sj;
    return abar1 * ss * powExponent(1.0 / d, beta1) - abar2 * ss * powExponent(1.0 / d, beta2);
  }

  /// Force on a particle of signed measure si from a group with moments (S, D, Q) about a
  /// centre at x from the particle (x = c - r_i): multipoleForce with
  /// h(d) = magnitude(d, 1, 1) / d and its derivatives.
  Vec3 groupForce(const Vec3& x, double si, double S, const Vec3& D,
                  const std::array<double, 6>& Q) const {
    const double d = std::sqrt(norm2(x)), inv = 1.0 / d;
    const double p1 = powExponent(inv, beta1), p2 = powExponent(inv, beta2);
    // h = a1 d^-(b1+1) - a2 d^-(b2+1) and its derivatives.
    const double h = (abar1 * p1 - abar2 * p2) * inv;
    const double h1 = (-(beta1 + 1.0) * abar1 * p1 + (beta2 + 1.0) * abar2 * p2) * inv * inv;
    const double h2 =
        ((beta1 + 1.0) * (beta1 + 2.0) * abar1 * p1 - (beta2 + 1.0) * (beta2 + 2.0) * abar2 * p2) *
        inv * inv * inv;
    return multipoleForce(x, si, S, D, Q, d, h, h1, h2);
  }

  /// The distance where the force changes sign: d* = (alpha2/alpha1)^(1/(beta2-beta1)).
  /// With beta1 == beta2 the sign never changes with d: returns NaN.
  double signChangeDistance() const {
    if (beta1 == beta2) return std::numeric_limits<double>::quiet_NaN();
    return std::pow(abar2 / abar1, 1.0 / (beta2 - beta1));
  }
};

} // namespace electrodem
