#pragma once
// Test support: the contact kernel as it was before it was compiled for the chosen laws, as
// the reference the compiled kernel must equal bit for bit. The laws are given at runtime
// (the dissipation mode switched on per contact, the rolling law visited per contact, the
// bond flag read per contact) and the geometry and input are complete (pairGeometry: area and
// lever arms; rStar and mEff). Each law's formula is its own header's, called as such.
#include "electrodem/force/contact_kernel.hpp"

namespace electrodem::test_support {

template <class Normal, class Friction>
ContactOutput contactForceReference(const Normal& normal, const Friction& friction,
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

} // namespace electrodem::test_support
