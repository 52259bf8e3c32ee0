#pragma once
// One contact, all contact laws combined: normal repulsion, dissipation, friction and bond
// (MODEL.md §3-§4, §7). The caller supplies the geometry seen from i; the result is the force
// on i and the moments on both partners. Templated on the normal and friction laws so the
// inner loop has no indirect calls (the law is chosen once per particle by std::visit). The
// rolling law is a pure moment; a contact evaluated only for its spring may leave it out.
#include "electrodem/core/vec3.hpp"
#include "electrodem/force/models/bond.hpp"
#include "electrodem/force/models/dissipation.hpp"
#include "electrodem/force/models/friction.hpp"
#include "electrodem/force/models/normal_contact.hpp"
#include "electrodem/force/models/rolling.hpp"
#include "electrodem/force/pair_history.hpp"
#include "electrodem/geometry/contact_geometry.hpp"
#include "electrodem/state/species.hpp"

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

/// Whether a friction law evaluates contact kinematics with LAMMPS' lever arms instead of the
/// contact-plane ones (A.1): contact-point velocity from R_i w_i + R_j w_j, moments with lever
/// R - delta/2 for pairs (pair_granular.cpp) and R for walls (fix_wall_gran.cpp).
template <class Friction>
concept UsesLammpsLevers = requires {
  requires Friction::kLammpsLevers;
};

/// Whether a friction law reads the normal damping and contact radius (the Mindlin law).
template <class Friction>
concept NeedsNormalDamping = requires {
  requires Friction::kNeedsNormalDamping;
};

struct ContactOutput {
  Vec3 force;   ///< on i (the partner receives -force)
  Vec3 momentI; ///< on i
  Vec3 momentJ; ///< on the partner
  Vec3 spring;  ///< tangential displacement to store on acceptance
  double normalRepulsion = 0.0;
};

template <class Normal, class Friction>
ContactOutput contactForce(const Normal& normal, const Friction& friction,
                           const DissipationLaw& dissipation, const BondLaw& bond,
                           const ContactGeometry& g, const PairParams& p,
                           const ContactHistory* history, const ContactInput& in,
                           const RollingLaw& rolling = NoRolling{}) {
  ContactOutput out;
  const Vec3& n = g.n;
  // (2.3): normal repulsion pushes i away from j.
  const double fn = normal.repulsion({.delta = g.delta,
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
  if constexpr (UsesLammpsLevers<Friction>) {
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
  const bool tsuji = dissipation.mode == DissipationMode::Tsuji;
  const double etaN =
      tsuji && g.delta > 0.0 ? tsujiDampingCoefficient(p.tsujiAlpha, in.mEff, fn / g.delta) : 0.0;
  const Vec3 fd = dissipation.force(dv, in.vj - in.vi, n, g.area, p.damping, etaN);
  Vec3 ftan; // tangential forces acting at the contact point
  if (dissipation.producesMoment()) {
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
  if constexpr (NeedsNormalDamping<Friction>) {
    // LAMMPS: Fncrit = |Fne + Fdamp|, damp_tangential = x_gamma * eta_n, a = sqrt(R* delta).
    fin.etaN = dissipation.normalCoefficient(g.area, p.damping, etaN);
    fin.fnTotal = fn - dot(fd, n);
    fin.contactRadius = std::sqrt(in.rStar * g.delta);
    fin.shearStar = p.shearStar;
  }
  const FrictionOutput ff = friction.force(fin);
  ftan += ff.force;
  out.spring = ff.spring;

  // (2.12)-(2.13): bond forces while bonded; friction keeps acting (§12.6).
  if (history && history->bonded) {
    out.force += bond.adhesion(g.eps, g.area, p.knb, p.pb) * n;
    ftan += bond.tangential(dvt, g.area, in.dt, p.ktb);
  }

  out.force += ftan;
  // §3: M_i += (L_i n) x F_t; j receives -F_t at lever -L_j n, so M_j = (L_j n) x F_t.
  out.momentI = cross(torI * n, ftan);
  out.momentJ = cross(torJ * n, ftan);

  // Rolling resistance (rolling.hpp), from |F^n| as the friction limit (§12.5): M_r on i,
  // -M_r on the partner. Off, the cost is this test of the variant's index.
  if (!std::holds_alternative<NoRolling>(rolling)) {
    const RollingInput rin{
        .n = n, .wi = in.wi, .wj = in.wj, .fn = fn, .rEff = in.rStar, .muR = p.muR};
    Vec3 mr;
    if (std::visit([&](const auto& law) { return law.moment(rin, mr); }, rolling)) {
      out.momentI += mr;
      out.momentJ -= mr;
    }
  }
  return out;
}

} // namespace electrodem
