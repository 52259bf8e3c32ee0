// The scenario schema, the model sections: [contact], [bond], [thermal], [near_field], [electric],
// [coulomb], [drag], [gravity]. Keys: docs/scenario.md.
#include "scenario_internal.hpp"

#include "../laws.hpp"

#include "electrodem/io/field_map.hpp"

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

namespace electrodem::io {

using namespace schema;
using namespace internal;

namespace {

const Names<NearFieldBasis> kBases{{"charge", NearFieldBasis::Charge},
                                   {"surface_area", NearFieldBasis::SurfaceArea},
                                   {"volume", NearFieldBasis::Volume},
                                   {"mass", NearFieldBasis::Mass}};
const Names<DragModel> kDragModels{
    {"chow", DragModel::Chow}, {"stokes", DragModel::Stokes}, {"none", DragModel::None}};

const Names<CoulombSum> kCoulombSums{{"direct", CoulombSum::Direct},
                                     {"tree", CoulombSum::Tree},
                                     {"ewald_slab", CoulombSum::EwaldSlab}};
const Names<NearFieldSum> kNearFieldSums{{"direct", NearFieldSum::Direct},
                                         {"tree", NearFieldSum::Tree}};

} // namespace

namespace internal {

std::vector<Field<Scenario>> contactSection() {
  std::vector<Field<Scenario>> f;
  for (const Field<ForceModel>& k : contactFields()) f.push_back(project<Scenario>(k, AT(model)));
  return f;
}

const std::vector<Field<Scenario>>& bondFields() {
  static const std::vector<Field<Scenario>> f{
      boolean<Scenario>("enabled", AT(model.bond.enabled), {"-", "bonding on/off"}),
      number<Scenario>("eps_crit", AT(model.bond.epsCrit), nonNegative, "finite and >= 0",
                       {"-", "critical strain ε above which a bond forms (illegible in the "
                             "scan)"}),
  };
  return f;
}

const std::vector<Field<Scenario>>& thermalFields() {
  static const std::vector<Field<Scenario>> f{
      boolean<Scenario>("enabled", AT(model.thermal.enabled),
                        {"-", "thermal softening K_p = max(K_p0 exp(-a(Θ/Θ*-1)), K_lim)"}),
      number<Scenario>("a", AT(model.thermal.a), finite, "finite", {"-", "softening rate"}),
      number<Scenario>("theta_star", AT(model.thermal.thetaStar), positive, "finite and > 0 [K]",
                       {"K", "reference temperature Θ*"}),
      number<Scenario>("k_lim", AT(model.thermal.kLim), nonNegative, "finite and >= 0 [N/m^2]",
                       {"N/m²", "stiffness floor K_lim (printed \"10%\")"}),
      number<Scenario>("temperature", AT(particleTemperature), positive, "finite and > 0 [K]",
                       {"K", "the particles' temperature Θ (fixed field)"}),
  };
  return f;
}

const std::vector<Field<Scenario>>& nearFieldFields() {
  static const std::string cutoffAcc = "a centre distance > 0 [m] or \"all_pairs\"";
  static const std::vector<Field<Scenario>> f{
      boolean<Scenario>("enabled", AT(model.nearField.enabled),
                        {"-", "near-field interaction on/off"}),
      named<Scenario>("basis", AT(model.nearField.basis), kBases,
                      {"-", "s_i in α = abar s_i s_j c_i c_j: q_i, 4πR_i², volume, m_i"}),
      number<Scenario>("abar1", AT(model.nearField.abar1), finite, "finite",
                       {"depends on basis", "attraction coefficient"}),
      number<Scenario>("beta1", AT(model.nearField.beta1), positive, "finite and > 0",
                       {"-", "attraction exponent"}),
      number<Scenario>("abar2", AT(model.nearField.abar2), finite, "finite",
                       {"depends on basis", "repulsion coefficient"}),
      number<Scenario>("beta2", AT(model.nearField.beta2), positive, "finite and > 0",
                       {"-", "repulsion exponent"}),
      custom<Scenario>(
          {"cutoff",
           "m",
           TomlWriter::num(NearFieldLaw{}.cutoff),
           cutoffAcc,
           "radius of influence (a centre distance), or all pairs (the paper gives none; the "
           "default is calibrated against its figures in docs/calibration.md)",
           {}},
          [](Reader& r, Scenario& s) {
            auto& nf = s.model.nearField;
            if (const toml::node* n = r.get("cutoff")) {
              if (auto str = n->as_string()) {
                if (str->get() != "all_pairs") r.bad(*n, "cutoff", "unknown value", cutoffAcc);
                nf.cutoff = kInf;
              } else {
                nf.cutoff = r.numberOf(*n, r.key("cutoff"), positive, cutoffAcc);
              }
            }
          },
          [](TomlWriter& w, const Scenario& s) {
            const auto& nf = s.model.nearField;
            if (nf.allPairs())
              w.kv("cutoff", std::string("all_pairs"));
            else
              w.kv("cutoff", nf.cutoff);
          }),
      number<Scenario>(
          "taper", AT(model.nearField.taper), [](double v) { return v >= 0.0 && v <= 1.0; },
          "in [0, 1] (fraction of the cut-off; 0 = sharp)",
          {"-", "smooth switch-off over this outer fraction of the cut-off (0 = sharp; the "
                "default is not the paper's: it cuts restarts, BENCHMARKS.md)"}),
      named<Scenario>("sum", AT(model.nearField.sum), kNearFieldSums,
                      {"-", "how the all-pairs sum is evaluated: `direct` (every pair, exact, "
                            "O(N²)) or `tree` (Barnes-Hut octree, O(N log N), only with cutoff "
                            "= \"all_pairs\": a distant group acts through its moments (total "
                            "measure, dipole, quadrupole) about its centre; error ~ theta³)"}),
      check<Scenario>([](Reader& r, Scenario& s) {
        const auto& nf = s.model.nearField;
        if (nf.sum == NearFieldSum::Tree && !nf.allPairs())
          r.bad(*r.get("sum"), "sum", "the tree sums all pairs, but a cut-off is set",
                "\"tree\" with cutoff = \"all_pairs\", or \"direct\"");
      }),
      number<Scenario>(
          "theta", AT(model.nearField.theta), [](double v) { return v >= 0.0 && v <= 1.0; },
          "in [0, 1] (Barnes-Hut opening angle; 0 = exact)",
          {"-", "opening angle of the tree: a group of edge h at distance D is used when h/D < "
                "theta; 0 = exact. BENCHMARKS.md gives the force error against the direct "
                "sum"}),
  };
  return f;
}

} // namespace internal

namespace {

std::vector<Option<FieldRegion>> fieldRegions() {
  using K = FieldRegion::Kind;
  auto is = [](K k) { return [k](const FieldRegion& r) { return r.kind == k; }; };
  // below_x is the half-space of normal +x (its echo stays "below_x"); any other normal is a
  // half_space.
  auto belowX = [](const FieldRegion& r) {
    return r.kind == K::HalfSpace && r.normal == Vec3{1.0, 0.0, 0.0};
  };
  return {
      {"everywhere",
       "",
       is(K::Everywhere),
       [](FieldRegion& r) { r = FieldRegion::everywhere(); },
       {}},
      {"below_x",
       "where x < x0",
       belowX,
       [](FieldRegion& r) { r = FieldRegion::belowX(0.0); },
       {number<FieldRegion>("x0", mem(&FieldRegion::offset), finite, "finite [m]",
                            {"m", "fields act where x < x0"}, true)}},
      {"half_space",
       "where n·r < offset, n = normal/|normal|",
       [belowX](const FieldRegion& r) { return r.kind == K::HalfSpace && !belowX(r); },
       [](FieldRegion& r) {
         r = FieldRegion::halfSpace({0.0, 0.0, 0.0}, 0.0);
       },
       {vec<FieldRegion>("normal", mem(&FieldRegion::normal),
                         {"-", "the half-space's outward normal (normalised on reading)"}, true,
                         "finite, not all zero"),
        number<FieldRegion>("offset", mem(&FieldRegion::offset), finite, "finite [m]",
                            {"m", "fields act where n·r < offset (n the unit normal)"}),
        directionCheck<FieldRegion>("normal", mem(&FieldRegion::normal)),
        check<FieldRegion>(
            [](Reader&, FieldRegion& f) { f.normal = (1.0 / norm(f.normal)) * f.normal; })}},
      {"box", "where lo ≤ r < hi", is(K::Box), [](FieldRegion& r) { r = FieldRegion::box({}, {}); },
       boxCorners<FieldRegion>(mem(&FieldRegion::lo), mem(&FieldRegion::hi),
                               "fields act where "
                               "lo ≤ r < hi")},
  };
}

/// A region as an inline table, `{ kind = "box", lo = [...], hi = [...] }`: the echo of
/// E_region and B_region when the two differ.
std::string inlineRegion(const Field<FieldRegion>& kind, const FieldRegion& region) {
  TomlWriter tw;
  kind.write(tw, region);
  std::string out = "{ ", line;
  std::istringstream lines(tw.out.str());
  for (bool first = true; std::getline(lines, line); first = false)
    out += (first ? "" : ", ") + line;
  return out + " }";
}

const Field<FieldRegion>& regionKind() {
  static const std::vector<Option<FieldRegion>> regions = fieldRegions();
  static const Field<FieldRegion> f = choice<FieldRegion>(
      "kind", [](FieldRegion& r) -> FieldRegion& { return r; }, regions, {"-", "region kind"});
  return f;
}

/// E_region or B_region: a table { kind = ..., the kind's keys } for one field alone; given
/// with `region` it is refused (region already sets both).
Field<Scenario> fieldRegion(const char* key, FieldRegion LorentzLaw::*member, const char* what) {
  return custom<Scenario>(
      {key,
       "-",
       "`region`",
       "a table { kind = \"everywhere\" | \"below_x\" | \"half_space\" | \"box\", and that "
       "kind's keys as under `region` }",
       std::string("where ") + what + " acts, if not where `region` says (docs/fields.md)",
       {}},
      [key, member](Reader& r, Scenario& s) {
        if (!r.has(key)) return;
        const toml::node* n = r.get(key);
        if (r.has("region"))
          r.bad(*n, key, "given together with region (which sets the region of E and B both)",
                "either region, or E_region and/or B_region");
        Reader sub(r.table(key), r.key(key), r);
        LorentzLaw& l = s.model.lorentz;
        regionKind().read(sub, l.*member);
        sub.finish();
        l.setRegions(l.electricRegion, l.magneticRegion);
      },
      [](TomlWriter&, const Scenario&) {}); // echoed by `region`
}

/// A field map's keys (E_map... or B_map...): echoed only when the map is given, so that the
/// resolved file (and the resume's scenario hash) of a run without maps is what it was.
std::vector<Field<Scenario>> mapKeys(const std::string& p, FieldMapSpec Scenario::*spec,
                                     const char* field, const char* unit) {
  static const Names<FieldMap::Outside> outside{{"zero", FieldMap::Outside::Zero},
                                                {"clamp", FieldMap::Outside::Clamp}};
  auto acc = [spec](Scenario& s) -> FieldMapSpec& { return s.*spec; };
  auto withMap = [spec](Field<Scenario> f) {
    f.write = [w = f.write, spec](TomlWriter& tw, const Scenario& s) {
      if (!(s.*spec).path.empty()) w(tw, s);
    };
    return f;
  };
  const std::string mapKey = p + "_map";
  std::vector<Field<Scenario>> f{
      custom<Scenario>(
          {mapKey,
           "-",
           "none",
           "a path to a .vti or .csv file",
           std::string("a field map of ") + field +
               " (VTK ImageData or CSV, docs/fields.md), trilinearly interpolated and added to `" +
               p + "` inside its region (relative to the scenario's folder; echoed absolute)",
           {}},
          [mapKey, acc](Reader& r, Scenario& s) {
            if (!r.has(mapKey)) return;
            acc(s).path = pathNextTo(r, mapKey.c_str(), "a path to a .vti or .csv file");
            acc(s).line = r.fileLine();
          },
          [mapKey, spec](TomlWriter& tw, const Scenario& s) {
            if (!(s.*spec).path.empty()) tw.kv(mapKey.c_str(), (s.*spec).path);
          }),
      withMap(number<Scenario>(
          mapKey + "_scale", [acc](Scenario& s) -> double& { return acc(s).scale; }, finite,
          "finite",
          {"-", std::string("multiplies every value of ") + mapKey + " (values in " + unit + ")"})),
      withMap(custom<Scenario>(
          {mapKey + "_array",
           "-",
           "the only one",
           "a non-empty string",
           "the .vti PointData array to read (needed when the file has several 3-component "
           "arrays)",
           {}},
          [k = mapKey + "_array", acc](Reader& r, Scenario& s) {
            if (r.has(k)) acc(s).array = r.string(k, std::nullopt);
          },
          [k = mapKey + "_array", spec](TomlWriter& tw, const Scenario& s) {
            if (!(s.*spec).array.empty()) tw.kv(k.c_str(), (s.*spec).array);
          })),
      withMap(named<Scenario>(
          mapKey + "_outside", [acc](Scenario& s) -> FieldMap::Outside& { return acc(s).outside; },
          outside,
          {"-", "the map's value outside its grid: `zero` (no field) or `clamp` (the nearest "
                "boundary value, each coordinate clamped into the grid)"})),
      check<Scenario>([mapKey, acc](Reader& r, Scenario& s) {
        if (!acc(s).path.empty()) return;
        for (const char* tail : {"_scale", "_array", "_outside"})
          if (r.has(mapKey + tail))
            r.bad(*r.get(mapKey + tail), mapKey + tail, "given without " + mapKey,
                  "this key only with " + mapKey + " = \"<file>\"");
      }),
  };
  return f;
}

} // namespace

namespace internal {

const std::vector<Field<Scenario>>& electricFields() {
  static const std::vector<Option<FieldRegion>> regions = fieldRegions();
  static const std::vector<Field<Scenario>> f = [] {
    Field<Scenario> region = choice<Scenario>(
        "region", AT(model.lorentz.electricRegion), regions,
        {"-", "where the fields act (tested at the particle centre): E and B both, unless "
              "E_region or B_region is given"});
    // region sets both fields' region; the echo writes it while the two agree (all runs of
    // before E_region and B_region: their resolved file is unchanged), else the two tables.
    region.read = [read = region.read](Reader& r, Scenario& s) {
      read(r, s);
      s.model.lorentz.setRegion(s.model.lorentz.electricRegion);
    };
    region.write = [write = region.write](TomlWriter& tw, const Scenario& s) {
      const LorentzLaw& l = s.model.lorentz;
      if (!l.separateRegions) return write(tw, s);
      tw.out << "E_region = " << inlineRegion(regionKind(), l.electricRegion) << "\n";
      tw.out << "B_region = " << inlineRegion(regionKind(), l.magneticRegion) << "\n";
    };
    std::vector<Field<Scenario>> v{
        vec<Scenario>("E", AT(model.lorentz.electric), {"N/C", "uniform electric field E_ext"}),
        vec<Scenario>("B", AT(model.lorentz.magnetic), {"T", "uniform magnetic field B_ext"}),
        region,
        fieldRegion("E_region", &LorentzLaw::electricRegion, "E"),
        fieldRegion("B_region", &LorentzLaw::magneticRegion, "B"),
    };
    for (auto& k : mapKeys("E", &Scenario::electricMap, "E [N/C]", "N/C")) v.push_back(k);
    for (auto& k : mapKeys("B", &Scenario::magneticMap, "B [T]", "T")) v.push_back(k);
    return v;
  }();
  return f;
}

const std::vector<Field<Scenario>>& dragFields() {
  static const std::vector<Field<Scenario>> f{
      named<Scenario>("model", AT(model.drag.model), kDragModels,
                      {"-", "Chow's C_D(Re) (2.16) / Stokes 6πμRu / off"}),
      number<Scenario>("rho_gas", AT(model.drag.rhoGas), nonNegative, "finite and >= 0 [kg/m^3]",
                       {"kg/m³", "gas density ρ_g"}),
      number<Scenario>("mu_gas", AT(model.drag.muGas), positive, "finite and > 0 [Pa s]",
                       {"Pa s", "gas viscosity μ_g"}),
      vec<Scenario>("gas_velocity", AT(model.drag.gasVelocity), {"m/s", "gas velocity v_g"}),
  };
  return f;
}

const std::vector<Field<Scenario>>& coulombFields() {
  static const Names<bool> images{{"none", false}, {"grounded_substrate", true}};
  static const std::vector<Field<Scenario>> f{
      boolean<Scenario>("enabled", AT(model.coulomb.enabled),
                        {"-", "Coulomb forces between all particle charges (point charges at the "
                              "centres, over all pairs, one process), beside the near-field "
                              "law; docs/model.md §5"}),
      number<Scenario>("relative_permittivity", AT(model.coulomb.relativePermittivity), positive,
                       "finite and > 0", {"-", "ε_r of the medium: k = 1 / (4π ε_r ε0)"}),
      named<Scenario>("images", AT(coulombImages), images,
                      {"-", "`grounded_substrate`: the `[analysis] substrate_wall` plane is a "
                            "grounded conductor, each charge feels every charge's image (its "
                            "own: q² / (16π ε h²) towards it); `none`: open space"}),
      named<Scenario>("sum", AT(model.coulomb.sum), kCoulombSums,
                      {"-", "`direct`: every pair and image, exact, O(N²); `tree`: a Barnes-Hut "
                            "octree over the charges and images, O(N log N): a group whose "
                            "reach b is below theta times its distance acts through its "
                            "moments to the quadrupole; `ewald_slab`: the Ewald sum of a slab "
                            "periodic along two axes, with the Yeh-Berkowitz correction (a "
                            "[domain] periodic along two axes, images = \"grounded_substrate\")"}),
      number<Scenario>(
          "theta", AT(model.coulomb.theta), [](double v) { return v >= 0.0 && v < 1.0; },
          "in [0, 1) (0 = every pair)",
          {"-", "the tree's opening angle b / d; the force error is bounded by t³(4 - 3t)/(1 - "
                "t)² of each group's |charge| / d² (t = b/d <= theta); 0.35: about 1e-3 RMS "
                "relative (BENCHMARKS.md)"}),
      number<Scenario>(
          "ewald_accuracy", AT(model.coulomb.ewaldAccuracy),
          [](double v) { return v > 0.0 && v < 1.0; }, "in (0, 1)",
          {"-", "`ewald_slab`: the relative accuracy of each truncation, exp(-(α r_c)²) (r_c "
                "half the smaller period)"}),
      number<Scenario>(
          "slab_factor", AT(model.coulomb.slabFactor),
          [](double v) { return std::isfinite(v) && v >= 2.0; }, "finite and >= 2",
          {"-", "`ewald_slab`: the cell's length along the slab axis over the charges' extent "
                "(LAMMPS' kspace_modify slab)"}),
  };
  return f;
}

const std::vector<Field<Scenario>>& dielectrophoresisFields() {
  static const std::vector<Field<Scenario>> f{
      boolean<Scenario>("enabled", AT(model.dielectrophoresis.enabled),
                        {"-", "dielectrophoresis: F = 2π ε0 ε_m a³ K ∇|E|², K = (ε_p - ε_m) / "
                              "(ε_p + 2ε_m) with the species' relative_permittivity ε_p, from "
                              "the E map's gradient where E acts; docs/model.md §5"}),
      number<Scenario>("medium_permittivity", AT(model.dielectrophoresis.mediumPermittivity),
                       [](double v) { return std::isfinite(v) && v >= 1.0; }, "finite and >= 1",
                       {"-", "ε_m of the gas"}),
  };
  return f;
}

const std::vector<Field<Scenario>>& chargingFields() {
  static const Names<int> polarities{{"negative", -1}, {"positive", 1}};
  static const std::vector<Option<FieldRegion>> regions = fieldRegions();
  static const std::vector<Field<Scenario>> f{
      boolean<Scenario>("field", AT(charging.field),
                        {"-", "field (Pauthenier) charging in the corona: q → q_s = 4π ε0 "
                              "(3ε_r/(ε_r+2)) a² |E| at the rate (q_s/τ)(1 - q/q_s)², τ = 4ε0 / "
                              "(N_i e μ_i); docs/model.md §5"}),
      number<Scenario>("ion_density", AT(charging.ionDensity), positive, "finite and > 0 [1/m^3]",
                       {"1/m³", "ion density N_i in the corona"}),
      number<Scenario>("ion_mobility", AT(charging.ionMobility), positive,
                       "finite and > 0 [m^2/(V s)]", {"m²/(V s)", "ion mobility μ_i"}),
      named<Scenario>("ion_polarity", AT(charging.ionSign), polarities,
                      {"-", "the ions' sign: the sign of the saturation charge"}),
      choice<Scenario>("corona", AT(charging.corona), regions,
                       {"-", "where the ions are (tested at the particle centre; E must act "
                             "there too)"}),
      boolean<Scenario>("contact", AT(charging.contact),
                        {"-", "contact charging (condenser model): touching particles exchange "
                              "charge through their contact area A at dq_i/dt = g A [(φ_j - φ_i) "
                              "- (q_i/C_i - q_j/C_j)], C = 4π ε0 a; the total charge is kept"}),
      number<Scenario>("contact_conductance", AT(charging.contactConductance), positive,
                       "finite and > 0 [S/m^2]", {"S/m²", "g: contact conductance per area"}),
      boolean<Scenario>("induction", AT(charging.induction),
                        {"-", "induction charging: on a grounded wall a particle's charge relaxes "
                              "(its species' charge_relaxation_time) towards (2π³/3) ε0 a² E_n, a "
                              "conducting sphere's on a plane in the normal field E_n, not to 0"}),
      number<Scenario>("max_surface_charge", AT(charging.maxSurfaceCharge), positive,
                       "finite and > 0 [C/m^2]",
                       {"C/m²", "the cap of contact charging: no exchange raises |q| above this "
                                "times 4π a² (2.66e-5: air breaks down at 3 MV/m)"}),
  };
  return f;
}

const std::vector<Field<Scenario>>& gravityFields() {
  static const std::vector<Field<Scenario>> f{
      vec<Scenario>("g", AT(model.gravity.g), {"m/s²", "gravitational acceleration"}),
  };
  return f;
}

} // namespace internal

} // namespace electrodem::io
