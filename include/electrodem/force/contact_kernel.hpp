#pragma once
// One contact, all contact laws combined: normal repulsion, dissipation, friction, bond and
// rolling resistance (docs/model.md §3-§4, §7). The caller supplies the geometry seen from i;
// the result is the force on i and the moments on both partners. Compiled for the chosen laws
// (ContactLaws, contact_law_set.hpp: one law type per family), chosen once per force
// evaluation by visitContactLaws, so the pair loops have no variant dispatch and no mode
// switch, and compute only the inputs the chosen laws read (LawCapabilities). The rolling law
// is a pure moment; a contact evaluated only for its spring may leave it out.
#include "electrodem/core/vec3.hpp"
#include "electrodem/force/contact_law_set.hpp"
#include "electrodem/force/pair_history.hpp"
#include "electrodem/geometry/contact_geometry.hpp"
#include "electrodem/state/species.hpp"

#include <type_traits>
#include <variant>

namespace electrodem {

/// The kinematics and stiffness of one contact seen from i (filled by name: `{.vi = v, ...}`).
struct ContactInput {
  Vec3 vi, wi;        ///< velocity and spin of i
  Vec3 vj, wj;        ///< of the partner (zero for a wall)
  double kp = 0.0;    ///< K_p,ij (4.2)
  double rStar = 0.0; ///< effective radius R_i R_j / (R_i + R_j) (R_i for a wall)
  double dt = 0.0;    ///< current step size
  EvalPoint at = EvalPoint::Start;
  double mEff = 0.0; ///< effective mass m_i m_j / (m_i + m_j) (m_i for a wall); Tsuji damping
  double ri = 0.0, rj = 0.0; ///< radii (rj = 0 for a wall); read only with LAMMPS lever arms
  bool wall = false;         ///< the partner is a wall
};

struct ContactOutput {
  Vec3 force;   ///< on i (the partner receives -force)
  Vec3 momentI; ///< on i
  Vec3 momentJ; ///< on the partner
  Vec3 spring;  ///< tangential displacement to store on acceptance
  double normalRepulsion = 0.0;
};

/// The contact for the laws `laws`: g may leave out what they do not read (their
/// pairGeometry), `in` likewise (ContactInput's rStar, mEff). Flattened: the laws' functions
/// are inlined into one body however large the unit (one with a kernel for every combination
/// outgrows GCC's inline-unit-growth, which left the friction law a call).
template <class Laws>
[[gnu::flatten]] ContactOutput contactForce(const Laws& laws, const ContactGeometry& g,
                                            const PairParams& p, const ContactHistory* history,
                                            const ContactInput& in) {
  constexpr DissipationMode kMode = Laws::kDissipation;
  ContactOutput out;
  const Vec3& n = g.n;
  // (2.3): normal repulsion pushes i away from j.
  const double fn = laws.normal.repulsion({.delta = g.delta,
                                           .eps = g.eps,
                                           .area = g.area,
                                           .kp = in.kp,
                                           .pp = p.pp,
                                           .rStar = in.rStar,
                                           .youngsStar = p.youngsStar});
  out.normalRepulsion = fn;
  out.force = -fn * n;

  // §2: contact-point velocities include spin; dv is j's contact point relative to i's.
  double levI = g.li, levJ = g.lj, torI = g.li, torJ = g.lj;
  if constexpr (Laws::kLammpsLevers) {
    levI = in.ri;
    levJ = in.wall ? 0.0 : in.rj;
    torI = in.wall ? in.ri : in.ri - 0.5 * g.delta;
    torJ = in.wall ? 0.0 : in.rj - 0.5 * g.delta;
  }
  const Vec3 vci = in.vi + cross(in.wi, levI * n);
  const Vec3 vcj = in.vj + cross(in.wj, -levJ * n);
  const Vec3 dv = vcj - vci;
  const Vec3 dvt = tangential(dv, n);

  // (2.7) and variants. Only the contact-point form contributes a tangential moment.
  // Tsuji: eta_n from the secant stiffness |F^n| / delta (LAMMPS' knfac).
  double etaN = 0.0;
  if constexpr (kMode == DissipationMode::Tsuji)
    etaN = g.delta > 0.0 ? tsujiDampingCoefficient(p.tsujiAlpha, in.mEff, fn / g.delta) : 0.0;
  const Vec3 fd = DissipationLaw::forceOf<kMode>(dv, in.vj - in.vi, n, g.area, p.damping, etaN);
  Vec3 ftan; // tangential forces acting at the contact point
  if constexpr (DissipationLaw::producesMoment(kMode)) {
    out.force += dot(fd, n) * n;
    ftan = tangential(fd, n);
  } else {
    out.force += fd;
  }

  // (2.8)-(2.11), |F^n| being the repulsion alone (§12.5).
  FrictionInput fin{.dvt = dvt,
                    .n = n,
                    .area = g.area,
                    .fn = fn,
                    .dt = in.dt,
                    .kf = p.kf,
                    .muS = p.muS,
                    .muD = p.muD,
                    .kt = p.kt,
                    .spring = history ? history->spring : Vec3{},
                    .at = in.at};
  if constexpr (Laws::kNormalDamping) {
    // LAMMPS: Fncrit = |Fne + Fdamp|, damp_tangential = x_gamma * eta_n, a = sqrt(R* delta).
    fin.etaN = DissipationLaw::normalCoefficientOf<kMode>(g.area, p.damping, etaN);
    fin.fnTotal = fn - dot(fd, n);
    fin.contactRadius = std::sqrt(in.rStar * g.delta);
    fin.shearStar = p.shearStar;
  }
  const FrictionOutput ff = laws.friction.force(fin);
  ftan += ff.force;
  out.spring = ff.spring;

  // (2.12)-(2.13): bond forces while bonded; friction keeps acting (§12.6).
  if constexpr (Laws::kBonds) {
    if (history && history->bonded) {
      out.force += laws.bond.adhesion(g.eps, g.area, p.knb, p.pb) * n;
      ftan += laws.bond.tangential(dvt, g.area, in.dt, p.ktb);
    }
  }

  out.force += ftan;
  // §3: M_i += (L_i n) x F_t; j receives -F_t at lever -L_j n, so M_j = (L_j n) x F_t.
  out.momentI = cross(torI * n, ftan);
  out.momentJ = cross(torJ * n, ftan);

  // Rolling resistance (rolling.hpp), from |F^n| as the friction limit (§12.5): M_r on i,
  // -M_r on the partner. Off (NoRolling), nothing is compiled.
  if constexpr (Laws::kRolling) {
    const RollingInput rin{
        .n = n, .wi = in.wi, .wj = in.wj, .fn = fn, .rEff = in.rStar, .muR = p.muR};
    Vec3 mr;
    if (laws.rolling.moment(rin, mr)) {
      out.momentI += mr;
      out.momentJ -= mr;
    }
  }
  return out;
}

/// The contact for laws given at runtime (tests, benchmarks, one-off evaluations): dispatches
/// to the kernel above, with bonds on (history->bonded decides) and g, in complete.
template <class Normal, class Friction>
ContactOutput contactForce(const Normal& normal, const Friction& friction,
                           const DissipationLaw& dissipation, const BondLaw& bond,
                           const ContactGeometry& g, const PairParams& p,
                           const ContactHistory* history, const ContactInput& in,
                           const RollingLaw& rolling = NoRolling{}) {
  const ContactLawsOf<Normal, Friction, DissipationLaw, RollingLaw, BondLaw> set{
      .normal = normal,
      .friction = friction,
      .dissipation = dissipation,
      .rolling = rolling,
      .bond = bond};
  ContactOutput out;
  visitContactLaws(set, std::true_type{},
                   [&](const auto& laws) { out = contactForce(laws, g, p, history, in); });
  return out;
}

} // namespace electrodem
