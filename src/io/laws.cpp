// The law registry: every law a scenario can choose, by name, with its keys, and
// the per-species and per-pair parameters the laws read. The reader, the resolved echo,
// --set and docs/scenario.md's tables all come from these declarations.
//
// To add a law (see ARCHITECTURE.md), say a friction law `MyFriction` with a coefficient
// `mu_x` per pair, besides its header in include/electrodem/force/models/:
//   1. register it under its name in the law's list below (one line; its own keys, if any,
//      as Field<MyFriction>s, read from and written to its members, defaulting to its
//      default member initialisers):
//        law<FrictionLaw, MyFriction>(
//            "my_friction", "one line of what it does",
//            {number<MyFriction>("my_ratio", mem(&MyFriction::ratio), nonNegative,
//                                "finite and >= 0", {"-", "what the ratio is"})}),
//      A law of the variant that is not in its list fails to compile (everyLaw). A law in a
//      new family (a new ContactLawSet member) is one more list and one more
//      choice<ForceModel>("key", mem(&ForceModel::member), {...}, {...}) in contactFields().
//   2. its per-pair parameter, if it has one: a number<Species> in speciesFields() and a
//      pairNumber() in pairFields() (the combination rule is SpeciesTable's).
// Keys are echoed in the order listed here, so append new ones at the end of their list.
#include "laws.hpp"

#include <cmath>
#include <cstddef>
#include <iterator>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>

namespace electrodem::io::schema {

namespace {

/// A law registered under its name: the variant V's alternative Alt (alternative()), with Alt
/// kept in the type for everyLaw's check.
template <class V, class Alt>
struct Registered {
  Option<V> option;
};

template <class V, class Alt>
Registered<V, Alt> law(std::string name, std::string meaning, std::vector<Field<Alt>> keys = {}) {
  return {alternative<V, Alt>(std::move(name), std::move(meaning), std::move(keys))};
}

/// How many of Alts are T.
template <class T, class... Alts>
constexpr int kCountOf = (0 + ... + (std::is_same_v<T, Alts> ? 1 : 0));

/// Whether Alts are the alternatives of the variant V, each once.
template <class V, class... Alts>
constexpr bool isEveryAlternative() {
  constexpr bool eachOnce = []<std::size_t... I>(std::index_sequence<I...>) {
    return ((kCountOf<std::variant_alternative_t<I, V>, Alts...> == 1) && ...);
  }
  (std::make_index_sequence<std::variant_size_v<V>>{});
  return eachOnce && sizeof...(Alts) == std::variant_size_v<V>;
}

/// The list of a law variant's registered laws: it must hold every alternative of V once, so
/// that a law added to the variant and not registered here does not compile.
template <class V, class... Alts>
std::vector<Option<V>> everyLaw(Registered<V, Alts>... laws) {
  static_assert(isEveryAlternative<V, Alts...>(),
                "every alternative of the law variant must be registered once, by law<V, Alt>");
  return {std::move(laws.option)...};
}

/// Every mode's name, in kDissipationModes' order (checked below, like everyLaw).
constexpr std::pair<std::string_view, DissipationMode> kDissipationNames[] = {
    {"contact_point", DissipationMode::ContactPoint},
    {"centre", DissipationMode::Centre},
    {"normal", DissipationMode::Normal},
    {"linear_dashpot", DissipationMode::LinearDashpot},
    {"none", DissipationMode::None},
    {"tsuji", DissipationMode::Tsuji}};
static_assert(
    [] {
      if (std::size(kDissipationNames) != std::size(kDissipationModes)) return false;
      for (std::size_t k = 0; k < std::size(kDissipationModes); ++k)
        if (kDissipationNames[k].second != kDissipationModes[k]) return false;
      return true;
    }(),
    "every dissipation mode of kDissipationModes must be named once, in its order");
const Names<DissipationMode> kDissipation(std::begin(kDissipationNames),
                                          std::end(kDissipationNames));

// ------------------------------------------------------------------ [contact] laws

const std::vector<Option<NormalLaw>> kNormalLaws =
    everyLaw<NormalLaw>(law<NormalLaw, ZohdiPowerLaw>("zohdi_power", "K_p ε^p_p A (2.3)"),
                        law<NormalLaw, HertzLaw>("hertz", "Hertz (4/3)E*√R* δ^1.5"),
                        law<NormalLaw, HookeLaw>("hooke", "Hooke K_p δ"));

const std::vector<Option<FrictionLaw>> kFrictionLaws = everyLaw<FrictionLaw>(
    law<FrictionLaw, RegularizedStickSlip>("stick_slip", "the paper's regularized stick/slip "
                                                         "(2.8)-(2.11)"),
    law<FrictionLaw, CundallStrack>("cundall_strack", "Cundall-Strack spring"),
    law<FrictionLaw, NoFriction>("none", "off"),
    law<FrictionLaw, MindlinFriction>(
        "mindlin", "Mindlin spring with damping",
        {number<MindlinFriction>("mindlin_damping", mem(&MindlinFriction::dampingRatio),
                                 nonNegative, "finite and >= 0 (eta_t / eta_n)",
                                 {"-", "x_γ,t, the tangential damping η_t = x_γ,t η_n"})}));

const std::vector<Option<RollingLaw>> kRollingLaws = everyLaw<RollingLaw>(
    law<RollingLaw, NoRolling>("none", "off"),
    law<RollingLaw, ConstantDirectionalTorque>(
        "cdt", "constant directional torque μ_r R* |F^n| against the rolling spin (LIGGGHTS cdt)",
        {number<ConstantDirectionalTorque>(
            "rolling_omega_reg", mem(&ConstantDirectionalTorque::omegaReg), positive,
            "finite and > 0 [rad/s]",
            {"rad/s", "ω_reg: below it the torque is proportional to the rolling spin"})}),
    law<RollingLaw, ViscousRolling>(
        "viscous", "viscous rolling damping -η_r R*² ω_r (LAMMPS sds without spring and cap)",
        {number<ViscousRolling>("rolling_damping", mem(&ViscousRolling::damping), nonNegative,
                                "finite and >= 0 [N s/m]",
                                {"N s/m", "η_r: the moment is -η_r R*² times the rolling spin"})}));

// ------------------------------------------------------------------ per-pair parameters

Field<PairParams> pairNumber(std::string key, double PairParams::*m, Reader::Check ok,
                             std::string accepted, std::string unit, std::string meaning) {
  return number<PairParams>(std::move(key), mem(m), std::move(ok), std::move(accepted),
                            {std::move(unit), std::move(meaning), "combined"});
}

const Reader::Check kUnitInterval = [](double v) { return v > 0.0 && v <= 1.0; };

} // namespace

const std::vector<Field<ForceModel>>& contactFields() {
  static const std::vector<Field<ForceModel>> fields{
      boolean<ForceModel>("particle_contacts", mem(&ForceModel::contacts),
                          {"-", "particle-particle contacts and bonds on/off (walls are always "
                                "on)"}),
      choice<ForceModel>("normal", mem(&ForceModel::normal), kNormalLaws, {"-", "normal law"}),
      named<ForceModel>(
          "dissipation", [](ForceModel& m) -> DissipationMode& { return m.dissipation.mode; },
          kDissipation,
          {"-", "c ΔV A at the contact point (with moments) / at the centres (no moment) / "
                "normal part only / c (Δv·n) n without area / off / Tsuji η_n (Δv·n) n"}),
      choice<ForceModel>("friction", mem(&ForceModel::friction), kFrictionLaws,
                         {"-", "tangential law"}),
      choice<ForceModel>("rolling", mem(&ForceModel::rolling), kRollingLaws,
                         {"-", "rolling resistance law"}),
  };
  return fields;
}

const std::vector<Field<Species>>& speciesFields() {
  static const std::vector<Field<Species>> fields{
      number<Species>("density", mem(&Species::density), positive, "finite and > 0 [kg/m^3]",
                      {"kg/m³", "ρ"}),
      number<Species>(
          "kp0", mem(&Species::kp0), nonNegative, "finite and >= 0 [N/m^2]",
          {"N/m² (Hooke: N/m)", "contact stiffness K_p0 before thermal softening (2.3), (4.1)"}),
      number<Species>("pp", mem(&Species::pp), positive, "finite and > 0",
                      {"-", "contact exponent p_p"}),
      number<Species>("damping", mem(&Species::damping), nonNegative, "finite and >= 0 [N s/m^3]",
                      {"N s/m³", "dissipation coefficient c (2.7) (linear_dashpot: N s/m)"}),
      number<Species>("kf", mem(&Species::kf), nonNegative, "finite and >= 0 [N/m^3]",
                      {"N/m³", "stick stiffness K_f (2.8): F = K_f |Δv_t| A dt"}),
      number<Species>("mu_s", mem(&Species::muS), nonNegative, "finite and >= 0",
                      {"-", "static friction coefficient"}),
      number<Species>("mu_d", mem(&Species::muD), nonNegative, "finite and >= 0",
                      {"-", "dynamic friction coefficient"}),
      number<Species>("knb", mem(&Species::knb), nonNegative, "finite and >= 0 [N/m^2]",
                      {"N/m²", "bond normal stiffness K_nb (2.12) (printed \"10%\" in the paper)"}),
      number<Species>("pb", mem(&Species::pb), positive, "finite and > 0",
                      {"-", "bond exponent p_b"}),
      number<Species>("ktb", mem(&Species::ktb), nonNegative, "finite and >= 0 [N/m^3]",
                      {"N/m³", "tangential bond stiffness K_tb (2.13)"}),
      number<Species>("youngs", mem(&Species::youngs), positive, "finite and > 0 [Pa]",
                      {"Pa", "Young's modulus E (Hertz law and mindlin friction)"}),
      number<Species>("poisson", mem(&Species::poisson),
                      [](double v) { return v > -1.0 && v < 0.5; }, "in (-1, 0.5)",
                      {"-", "Poisson ratio ν (Hertz law and mindlin friction)"}),
      number<Species>("kt", mem(&Species::kt), nonNegative, "finite and >= 0 [N/m]",
                      {"N/m", "Cundall-Strack tangential spring stiffness"}),
      number<Species>("restitution", mem(&Species::restitution), kUnitInterval,
                      "in (0, 1] (used by the tsuji dissipation)",
                      {"-", "restitution coefficient e of the `tsuji` dissipation (its damping "
                            "prefactor α(e) is Tsuji's polynomial fit, as LAMMPS)"}),
      number<Species>("mu_r", mem(&Species::muR), nonNegative, "finite and >= 0",
                      {"-", "rolling friction coefficient μ_r (`rolling = \"cdt\"`)"}),
      number<Species>("conductivity", mem(&Species::conductivity), positive, "finite and > 0 [S/m]",
                      {"S/m", "electrical conductivity σ, used only by the conductivity "
                              "analysis (`[analysis]`, docs/analysis.md)"}),
      number<Species>("relative_permittivity", mem(&Species::relativePermittivity),
                      [](double v) { return std::isfinite(v) && v >= 1.0; }, "finite and >= 1",
                      {"-", "ε_r: field charging's Pauthenier factor 3ε_r / (ε_r + 2) "
                            "(`[charging]`; 1e6 for a conductor)"}),
      number<Species>("work_function", mem(&Species::workFunction),
                      [](double v) { return std::isfinite(v); }, "finite [V]",
                      {"V", "work function φ (contact charging, `[charging]`: only differences "
                            "between species matter; the higher one charges negatively)"}),
      number<Species>("charge_relaxation_time", mem(&Species::chargeRelaxationTime),
                      [](double v) { return v > 0.0; }, "> 0 [s] (inf: keeps its charge)",
                      {"s", "time constant of the charge's decay while touching a grounded wall "
                            "(`grounded = true`); inf: an insulator keeps it"}),
  };
  return fields;
}

const std::vector<Field<PairParams>>& pairFields() {
  static const std::vector<Field<PairParams>> fields{
      pairNumber("pp", &PairParams::pp, positive, "finite and > 0", "-", "contact exponent"),
      pairNumber("damping", &PairParams::damping, nonNegative, "finite and >= 0 [N s/m^3]",
                 "N s/m³", "as in `[[species]]`"),
      pairNumber("kf", &PairParams::kf, nonNegative, "finite and >= 0 [N/m^3]", "N/m³",
                 "as in `[[species]]`"),
      pairNumber("mu_s", &PairParams::muS, nonNegative, "finite and >= 0", "-",
                 "as in `[[species]]`"),
      pairNumber("mu_d", &PairParams::muD, nonNegative, "finite and >= 0", "-",
                 "as in `[[species]]`"),
      pairNumber("knb", &PairParams::knb, nonNegative, "finite and >= 0 [N/m^2]", "N/m²",
                 "as in `[[species]]`"),
      pairNumber("pb", &PairParams::pb, positive, "finite and > 0", "-", "bond exponent"),
      pairNumber("ktb", &PairParams::ktb, nonNegative, "finite and >= 0 [N/m^3]", "N/m³",
                 "as in `[[species]]`"),
      pairNumber("kt", &PairParams::kt, nonNegative, "finite and >= 0 [N/m]", "N/m",
                 "as in `[[species]]`"),
      pairNumber("youngs_star", &PairParams::youngsStar, positive, "finite and > 0 [Pa]", "Pa",
                 "effective modulus E* of the Hertz law (combined: 1/E* = Σ (1-ν²)/E)"),
      pairNumber("shear_star", &PairParams::shearStar, positive, "finite and > 0 [Pa]", "Pa",
                 "effective shear modulus G* of the `mindlin` friction (combined: 1/G* = Σ "
                 "2(2-ν)(1+ν)/E)"),
      pairNumber("restitution", &PairParams::restitution, kUnitInterval, "in (0, 1]", "-",
                 "restitution e of the `tsuji` dissipation (combined: the mean)"),
      pairNumber("mu_r", &PairParams::muR, nonNegative, "finite and >= 0", "-",
                 "as in `[[species]]` (combined: the mean)"),
  };
  return fields;
}

} // namespace electrodem::io::schema
