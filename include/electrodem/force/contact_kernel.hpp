#pragma once
// One contact, all contact laws combined: normal repulsion, dissipation, friction and bond
// (docs/model.md §3-§4, §7). The caller supplies the geometry seen from i; the result is the
// force on i and the moments on both partners. Compiled for the chosen laws (ContactLaws: normal
// law, friction law, dissipation mode, rolling law, bonds), chosen once per force evaluation
// by visitContactLaws, so the pair loops have no variant dispatch and no mode switch, and
// compute only the inputs the chosen laws read. The rolling law is a pure moment; a contact
// evaluated only for its spring may leave it out.
#include "electrodem/core/vec3.hpp"
#include "electrodem/force/models/bond.hpp"
#include "electrodem/force/models/dissipation.hpp"
#include "electrodem/force/models/friction.hpp"
#include "electrodem/force/models/normal_contact.hpp"
#include "electrodem/force/models/rolling.hpp"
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

/// Whether a law reads the contact area A_ij (A.1) / the effective radius R*: its own
/// kReadsArea / kReadsEffectiveRadius, true for a law that declares nothing (it then gets
/// every input, as before the flags).
template <class Law>
constexpr bool readsArea() {
  if constexpr (requires { Law::kReadsArea; })
    return Law::kReadsArea;
  else
    return true;
}
template <class Law>
constexpr bool readsEffectiveRadius() {
  if constexpr (requires { Law::kReadsEffectiveRadius; })
    return Law::kReadsEffectiveRadius;
  else
    return true;
}

/// The contact laws of one run as one type: the normal and friction laws, the dissipation
/// mode, the rolling law and whether bonds may act (Bonds false: the kernel reads no bond
/// flag, so it must be false only when no history entry is bonded). What the kernel computes
/// follows from what these laws read (the flags below, from each law's own header).
template <class NormalT, class FrictionT, DissipationMode Mode, class RollingT, bool Bonds>
struct ContactLaws {
  using Normal = NormalT;
  using Friction = FrictionT;
  using Rolling = RollingT;
  static constexpr DissipationMode kDissipation = Mode;
  static constexpr bool kBonds = Bonds;
  static constexpr bool kRolling = !std::is_same_v<Rolling, NoRolling>;
  static constexpr bool kLammpsLevers = UsesLammpsLevers<Friction>;
  static constexpr bool kNormalDamping = NeedsNormalDamping<Friction>;
  /// The A.1 construction: the area when a law reads it; the contact-plane lever arms unless
  /// the friction takes LAMMPS' (they enter the contact-point velocity and the moments).
  static constexpr bool kReadsArea = readsArea<Normal>() || DissipationLaw::readsArea(Mode) ||
                                     readsArea<Friction>() || (Bonds && BondLaw::kReadsArea);
  static constexpr bool kReadsLevers = !kLammpsLevers;
  /// ContactInput::rStar: read by the normal law, the Mindlin contact radius, the rolling law.
  static constexpr bool kReadsEffectiveRadius =
      readsEffectiveRadius<Normal>() || kNormalDamping || readsEffectiveRadius<Rolling>();
  /// ContactInput::mEff: read by the Tsuji damping only.
  static constexpr bool kReadsEffectiveMass = DissipationLaw::readsEffectiveMass(Mode);

  Normal normal;
  Friction friction;
  Rolling rolling;
  BondLaw bond;

  /// The pair geometry with the parts these laws read (pairGeometryOf).
  static ContactGeometry pairGeometry(const Vec3& ri, double Ri, const Vec3& rj, double Rj) {
    return pairGeometryOf<kReadsArea, kReadsLevers>(ri, Ri, rj, Rj);
  }
};

/// Calls f(ContactLaws<...>{...}) for the laws given, with rolling the given law type (a
/// contact evaluated for its spring alone passes NoRolling{}) and bonds a bool, or a
/// std::bool_constant when known at compile time (then only that kernel is compiled).
template <class Rolling, class Bonds, class F>
void visitContactLawsWith(const NormalLaw& normal, const FrictionLaw& friction,
                          DissipationMode mode, const Rolling& rolling, const BondLaw& bond,
                          Bonds bonds, F&& f) {
  std::visit(
      [&]<class N, class Fr>(const N& nl, const Fr& fl) {
        visitDissipationMode(mode, [&](auto m) {
          constexpr DissipationMode M = decltype(m)::value;
          if constexpr (std::is_same_v<Bonds, bool>) {
            if (bonds)
              f(ContactLaws<N, Fr, M, Rolling, true>{nl, fl, rolling, bond});
            else
              f(ContactLaws<N, Fr, M, Rolling, false>{nl, fl, rolling, bond});
          } else {
            f(ContactLaws<N, Fr, M, Rolling, Bonds::value>{nl, fl, rolling, bond});
          }
        });
      },
      normal, friction);
}

/// Calls f(ContactLaws<...>{...}) once, for the laws given: the one runtime dispatch of a
/// force evaluation. bonds: whether a contact may be bonded (PairHistory::mayHoldBonds).
template <class F>
void visitContactLaws(const NormalLaw& normal, const FrictionLaw& friction, DissipationMode mode,
                      const RollingLaw& rolling, const BondLaw& bond, bool bonds, F&& f) {
  std::visit(
      [&](const auto& rl) { visitContactLawsWith(normal, friction, mode, rl, bond, bonds, f); },
      rolling);
}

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
  ContactOutput out;
  std::visit(
      [&]<class Rolling>(const Rolling& rl) {
        visitDissipationMode(dissipation.mode, [&](auto m) {
          out = contactForce(
              ContactLaws<Normal, Friction, decltype(m)::value, Rolling, true>{normal, friction, rl,
                                                                               bond},
              g, p, history, in);
        });
      },
      rolling);
  return out;
}

} // namespace electrodem
