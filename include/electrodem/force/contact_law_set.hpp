#pragma once
// The contact laws of a run as one value (ContactLawSet, one member per law family), what
// each law reads (LawCapabilities, declared by the law and defaulted here), and the one
// runtime dispatch that turns the set into one compile-time type (visitContactLaws). A new
// family is a member of ContactLawsOf (and of its tie()); the visit, the capabilities and
// the kernel's choice of inputs follow from it without a new parameter.
#include "electrodem/force/models/bond.hpp"
#include "electrodem/force/models/dissipation.hpp"
#include "electrodem/force/models/friction.hpp"
#include "electrodem/force/models/normal_contact.hpp"
#include "electrodem/force/models/rolling.hpp"
#include "electrodem/geometry/contact_geometry.hpp"

#include <cstddef>
#include <tuple>
#include <type_traits>
#include <variant>

namespace electrodem {

/// What a law reads and keeps, so that the contact kernel computes an input only when a
/// chosen law reads it. A law declares a capability with a static constexpr bool (the name
/// in the comment); one it does not declare has the default below. The defaults are the safe
/// side for what a law's input offers to every family (the area, R*, the stored spring): a
/// law that declares nothing is given them and its spring is kept, as before the flags.
/// The effective mass and the normal damping are inputs of the Tsuji dissipation and the
/// Mindlin friction only, and LAMMPS' lever arms a choice rather than an input: off unless
/// declared.
struct LawCapabilities {
  bool readsArea = true;            ///< kReadsArea: the contact area A_ij (A.1)
  bool readsEffectiveRadius = true; ///< kReadsEffectiveRadius: R* (ContactInput::rStar)
  bool needsHistory = true;         ///< kNeedsHistory: reads and writes ContactHistory::spring
  bool readsEffectiveMass = false;  ///< kReadsEffectiveMass: m_eff (ContactInput::mEff)
  bool readsNormalDamping = false;  ///< kNeedsNormalDamping: FrictionInput's Mindlin fields
  bool lammpsLevers = false;        ///< kLammpsLevers: LAMMPS' lever arms (contactForce)

  /// Either's: what a set of laws reads is what any of them reads.
  constexpr LawCapabilities operator|(const LawCapabilities& o) const {
    return {.readsArea = readsArea || o.readsArea,
            .readsEffectiveRadius = readsEffectiveRadius || o.readsEffectiveRadius,
            .needsHistory = needsHistory || o.needsHistory,
            .readsEffectiveMass = readsEffectiveMass || o.readsEffectiveMass,
            .readsNormalDamping = readsNormalDamping || o.readsNormalDamping,
            .lammpsLevers = lammpsLevers || o.lammpsLevers};
  }
};

/// Law's capabilities: its declarations over the defaults.
template <class Law>
constexpr LawCapabilities capabilitiesOf() {
  LawCapabilities c;
  if constexpr (requires { Law::kReadsArea; }) c.readsArea = Law::kReadsArea;
  if constexpr (requires { Law::kReadsEffectiveRadius; })
    c.readsEffectiveRadius = Law::kReadsEffectiveRadius;
  if constexpr (requires { Law::kNeedsHistory; }) c.needsHistory = Law::kNeedsHistory;
  if constexpr (requires { Law::kReadsEffectiveMass; })
    c.readsEffectiveMass = Law::kReadsEffectiveMass;
  if constexpr (requires { Law::kNeedsNormalDamping; })
    c.readsNormalDamping = Law::kNeedsNormalDamping;
  if constexpr (requires { Law::kLammpsLevers; }) c.lammpsLevers = Law::kLammpsLevers;
  return c;
}

/// Whether a friction law evaluates contact kinematics with LAMMPS' lever arms instead of the
/// contact-plane ones (A.1): contact-point velocity from R_i w_i + R_j w_j, moments with lever
/// R - delta/2 for pairs (pair_granular.cpp) and R for walls (fix_wall_gran.cpp).
template <class Law>
concept UsesLammpsLevers = capabilitiesOf<Law>()
.lammpsLevers;

/// Whether a friction law reads the normal damping and contact radius (the Mindlin law).
template <class Law>
concept NeedsNormalDamping = capabilitiesOf<Law>()
.readsNormalDamping;

/// One law of every family. ContactLawSet holds each family's runtime choice (a variant, the
/// dissipation mode, the bond law); the contact kernel's ContactLaws holds the chosen law of
/// each as its own type. A new family is one more parameter, member and tie() entry here.
template <class Normal, class Friction, class Dissipation, class Rolling, class Bond>
struct ContactLawsOf {
  Normal normal{};
  Friction friction{};
  Dissipation dissipation{};
  Rolling rolling{}; ///< rolling resistance (off by default, docs/model.md §3)
  Bond bond{};

  /// Every member, in order: what visitContactLaws visits and ContactLaws is built from.
  auto tie() const { return std::tie(normal, friction, dissipation, rolling, bond); }
};

using ContactLawSet = ContactLawsOf<NormalLaw, FrictionLaw, DissipationLaw, RollingLaw, BondLaw>;

/// The laws of one run as one type, each family's law its own type (a variant's alternative,
/// FixedDissipation<mode>, FixedBonds<may bond>). What the kernel computes follows from what
/// the laws read (LawCapabilities).
template <class... Chosen>
struct ContactLaws : ContactLawsOf<Chosen...> {
  static_assert(std::tuple_size_v<decltype(std::declval<ContactLawsOf<Chosen...>>().tie())> ==
                    sizeof...(Chosen),
                "ContactLawsOf::tie() leaves out a member");
  using Set = ContactLawsOf<Chosen...>;
  using Normal = decltype(Set::normal);
  using Friction = decltype(Set::friction);
  using Rolling = decltype(Set::rolling);
  static constexpr LawCapabilities kCapabilities = (capabilitiesOf<Chosen>() | ...);
  static constexpr DissipationMode kDissipation = decltype(Set::dissipation)::kMode;
  /// Bonds off: the kernel reads no bond flag, so it must be off only when no history entry
  /// is bonded (PairHistory::mayHoldBonds).
  static constexpr bool kBonds = decltype(Set::bond)::kMayBond;
  static constexpr bool kRolling = !std::is_same_v<Rolling, NoRolling>;
  static constexpr bool kLammpsLevers = kCapabilities.lammpsLevers;
  static constexpr bool kNormalDamping = kCapabilities.readsNormalDamping;
  static constexpr bool kNeedsHistory = kCapabilities.needsHistory;
  /// The A.1 construction: the area when a law reads it; the contact-plane lever arms unless
  /// the friction takes LAMMPS' (they enter the contact-point velocity and the moments).
  static constexpr bool kReadsArea = kCapabilities.readsArea;
  static constexpr bool kReadsLevers = !kLammpsLevers;
  static constexpr bool kReadsEffectiveRadius = kCapabilities.readsEffectiveRadius;
  static constexpr bool kReadsEffectiveMass = kCapabilities.readsEffectiveMass;

  /// The pair geometry with the parts these laws read (pairGeometryOf).
  static ContactGeometry pairGeometry(const Vec3& ri, double Ri, const Vec3& rj, double Rj) {
    return pairGeometryOf<kReadsArea, kReadsLevers>(ri, Ri, rj, Rj);
  }
};

/// The ContactLaws of the chosen laws, in ContactLawsOf's member order.
template <class... Chosen>
ContactLaws<Chosen...> contactLawsOf(const Chosen&... chosen) {
  return ContactLaws<Chosen...>{{chosen...}};
}

// Each family's runtime choice as its compile-time law: chooseLaw(member, bonds, f) calls
// f(law) with the chosen law as its own type. A family whose member is a variant of laws, or
// a law of one type, needs nothing here.

template <class Law, class Bonds, class F>
void chooseLaw(const Law& law, const Bonds&, F&& f) {
  f(law);
}
template <class... Laws, class Bonds, class F>
void chooseLaw(const std::variant<Laws...>& law, const Bonds&, F&& f) {
  std::visit(f, law);
}
template <class Bonds, class F>
void chooseLaw(const DissipationLaw& law, const Bonds&, F&& f) {
  visitDissipationMode(law.mode, [&](auto m) { f(FixedDissipation<decltype(m)::value>{}); });
}
/// Every rolling law but NoRolling, chosen at run time inside the kernel: a rolling law is a
/// pure moment added after the contact's forces, so one switch per contact costs little,
/// while a kernel per rolling law would multiply the compiled kernels (and the binary) by
/// the number of rolling laws. NoRolling keeps kernels of its own, with nothing compiled for
/// the moment. What it reads is what any rolling law reads.
template <class... Laws>
constexpr LawCapabilities capabilitiesOfAny(const std::variant<Laws...>*) {
  return (capabilitiesOf<Laws>() | ...);
}
struct AnyRolling {
  RollingLaw law;

  static constexpr LawCapabilities kAny =
      capabilitiesOfAny(static_cast<const RollingLaw*>(nullptr));
  static constexpr bool kReadsArea = kAny.readsArea;
  static constexpr bool kReadsEffectiveRadius = kAny.readsEffectiveRadius;
  static constexpr bool kNeedsHistory = kAny.needsHistory;
  static constexpr bool kReadsEffectiveMass = kAny.readsEffectiveMass;
  static constexpr bool kNeedsNormalDamping = kAny.readsNormalDamping;
  static constexpr bool kLammpsLevers = kAny.lammpsLevers;

  bool moment(const RollingInput& in, Vec3& m) const {
    return std::visit([&](const auto& l) { return l.moment(in, m); }, law);
  }
  void validate() const {
    std::visit(
        [](const auto& l) {
          if constexpr (requires { l.validate(); }) l.validate();
        },
        law);
  }
};
template <class Bonds, class F>
void chooseLaw(const RollingLaw& law, const Bonds&, F&& f) {
  if (std::holds_alternative<NoRolling>(law))
    f(NoRolling{});
  else
    f(AnyRolling{law});
}

/// bonds: whether a contact may be bonded, a bool, or a std::bool_constant when known at
/// compile time (then only that kernel is compiled).
template <class Bonds, class F>
void chooseLaw(const BondLaw& law, const Bonds& bonds, F&& f) {
  if constexpr (std::is_same_v<Bonds, bool>) {
    if (bonds)
      f(FixedBonds<true>{law});
    else
      f(FixedBonds<false>{law});
  } else {
    f(FixedBonds<Bonds::value>{law});
  }
}

namespace detail {
template <std::size_t I, class Members, class Bonds, class F, class... Chosen>
void chooseFrom(const Members& members, const Bonds& bonds, F& f, const Chosen&... chosen) {
  if constexpr (I == std::tuple_size_v<Members>) {
    f(contactLawsOf(chosen...));
  } else {
    chooseLaw(std::get<I>(members), bonds,
              [&](const auto& law) { chooseFrom<I + 1>(members, bonds, f, chosen..., law); });
  }
}
} // namespace detail

/// Calls f(ContactLaws<...>{...}) once, for the laws of `set`: the one runtime dispatch of a
/// force evaluation. bonds: whether a contact may be bonded (PairHistory::mayHoldBonds), a
/// bool or a std::bool_constant (chooseLaw). A member may also be a law of one type
/// (ContactLawsOf<HertzLaw, ...>): then only its kernels are compiled.
template <class... Members, class Bonds, class F>
void visitContactLaws(const ContactLawsOf<Members...>& set, Bonds bonds, F&& f) {
  detail::chooseFrom<0>(set.tie(), bonds, f);
}

/// Calls validate() of each chosen law that has one (it throws InvalidArgument naming the bad
/// parameter): a law checks its own parameters in its header (validate(ForceModel)).
inline void validateLaws(const ContactLawSet& set) {
  std::apply(
      [](const auto&... member) {
        (chooseLaw(member, false,
                   [](const auto& law) {
                     if constexpr (requires { law.validate(); }) law.validate();
                   }),
         ...);
      },
      set.tie());
}

} // namespace electrodem
