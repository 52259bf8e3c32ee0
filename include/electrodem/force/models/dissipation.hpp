#pragma once
// Contact dissipation F^d_ij = c dv A_ij (MODEL.md §3, paper (2.7)) and its variants.
#include "electrodem/core/vec3.hpp"

namespace electrodem {

enum class DissipationMode {
  ContactPoint,  ///< default: dv = v^c_j - v^c_i at the contact point, produces moments
  Centre,        ///< the paper's literal form: dv = v_j - v_i, NO moment (MODEL.md §3)
  Normal,        ///< normal component only: c A (dv.n) n
  LinearDashpot, ///< c (dv.n) n without the area: the dashpot of a Hooke spring-dashpot
  None
};

/// The dissipative force on i. dvContact: contact-point relative velocity (j minus i);
/// dvCentre: centre relative velocity; n: unit normal i -> j; c: coefficient.
struct DissipationLaw {
  DissipationMode mode = DissipationMode::ContactPoint;

  Vec3 force(const Vec3& dvContact, const Vec3& dvCentre, const Vec3& n, double area,
             double c) const {
    switch (mode) {
    case DissipationMode::ContactPoint:
      return c * area * dvContact;
    case DissipationMode::Centre:
      return c * area * dvCentre;
    case DissipationMode::Normal:
      return (c * area * dot(dvContact, n)) * n;
    case DissipationMode::LinearDashpot:
      return (c * dot(dvContact, n)) * n;
    case DissipationMode::None:
      break;
    }
    return {};
  }
  /// Only the contact-point form acts at the contact point; the others act at the centres.
  bool producesMoment() const { return mode == DissipationMode::ContactPoint; }
};

} // namespace electrodem
