// Scenario files (TOML): the reader, the sections in their order into a Scenario, and the parse
// entry points. Keys: docs/scenario.md.
#include "scenario_internal.hpp"

#include "../laws.hpp"

#include "electrodem/io/input_file.hpp"

#include <algorithm>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace electrodem::io {

using namespace schema;
using namespace internal;

namespace internal {

SpeciesIds speciesIds(const Scenario& s) {
  SpeciesIds ids;
  ids.reserve(s.species.size());
  for (std::size_t k = 0; k < s.species.size(); ++k) ids.emplace(s.species[k].name, k);
  return ids;
}

} // namespace internal

namespace {

/// A section read through its fields: absent, its defaults.
void readSection(Reader& top, const char* name, Scenario& s,
                 const std::vector<Field<Scenario>>& fields) {
  Reader r(top.table(name), name, top);
  readFields(r, s, fields);
  r.finish();
}

void readScenario(Reader& top, Scenario& s) {
  Reader r(top.table("scenario"), "scenario", top);
  if (!top.has("scenario")) top.missing("scenario", "a table [scenario] with at least name");
  readFields(r, s, scenarioFields());
  r.finish();
}

void readSpecies(Reader& top, Scenario& s) {
  const auto list = top.tables("species");
  SpeciesIds seen;
  if (list.empty()) top.missing("species", "at least one [[species]] table with a name");
  for (std::size_t i = 0; i < list.size(); ++i) {
    Reader r(*list[i], indexed("species", i), top);
    Species sp;
    speciesName().read(r, sp);
    if (!seen.emplace(sp.name, i).second)
      r.bad(*r.get("name"), "name", "duplicate species name",
            "a name not used before (species[" + std::to_string(seen[sp.name]) + "] has it)");
    readFields(r, sp, speciesFields());
    SpeciesChargeSpec charge;
    readFields(r, charge, speciesChargeFields());
    r.finish();
    coreCheck(r, r.path(), [&] { SpeciesTable::validate(sp); });
    s.species.push_back(sp);
    s.speciesCharge.push_back(charge);
  }
}

void requireSpecies(const Reader& r, const Scenario& s, const SpeciesIds& ids,
                    const std::string& name, const toml::node* n, std::string_view k) {
  if (ids.count(name)) return;
  constexpr std::size_t kListed = 10;
  std::string acc = "the name of a [[species]]:";
  for (std::size_t j = 0; j < s.species.size() && j < kListed; ++j)
    acc += " \"" + echoed(s.species[j].name) + "\"";
  if (s.species.size() > kListed)
    acc += " and " + std::to_string(s.species.size() - kListed) + " more";
  r.bad(*n, k, "unknown species", acc);
}

void readSpeciesPairs(Reader& top, Scenario& s, const SpeciesIds& ids) {
  const auto list = top.tables("species_pairs");
  std::set<std::pair<std::size_t, std::size_t>> given;
  for (std::size_t i = 0; i < list.size(); ++i) {
    Reader r(*list[i], indexed("species_pairs", i), top);
    SpeciesPairSpec ps;
    ps.line = r.line();
    const std::string& acc = kBetweenDoc.accepted;
    const toml::node* n = r.get("between");
    if (!n) r.missing("between", acc);
    const toml::array* arr = n->as_array();
    if (!arr || arr->size() != 2 || !arr->get(0)->is_string() || !arr->get(1)->is_string())
      r.bad(*n, "between", "wrong type", acc);
    ps.a = arr->get(0)->as_string()->get();
    ps.b = arr->get(1)->as_string()->get();
    requireSpecies(r, s, ids, ps.a, n, "between");
    requireSpecies(r, s, ids, ps.b, n, "between");
    const std::size_t a = ids.at(ps.a), b = ids.at(ps.b);
    if (!given.emplace(std::min(a, b), std::max(a, b)).second)
      r.bad(*n, "between", "pair given twice", "each pair at most once");
    ps.params = SpeciesTable::combine(s.species[a], s.species[b]);
    readFields(r, ps.params, pairFields());
    r.finish();
    s.speciesPairs.push_back(ps);
  }
}

/// Sources with `members` (each naming a species): [[particles.rsa]] and [[feed]], the
/// tables at path[i].
template <class Src, class Mem>
std::vector<Src> readMembered(const Reader& top, const std::vector<const toml::table*>& tables,
                              const std::string& path, const std::vector<Field<Src>>& fields,
                              const std::vector<Field<Mem>>& memFields, const KeyDoc& membersDoc,
                              const Scenario& s, const SpeciesIds& ids) {
  std::vector<Src> out;
  for (std::size_t i = 0; i < tables.size(); ++i) {
    Reader q(*tables[i], indexed(path, i), top);
    Src src;
    src.line = q.line();
    readFields(q, src, fields);
    const auto members = q.tables("members");
    if (members.empty()) q.missing("members", membersDoc.accepted);
    for (std::size_t m = 0; m < members.size(); ++m) {
      Reader mr(*members[m], indexed(q.path() + ".members", m), top);
      Mem mem;
      readFields(mr, mem, memFields);
      requireSpecies(mr, s, ids, mem.species, mr.get("species"), "species");
      mr.finish();
      src.members.push_back(mem);
    }
    q.finish();
    out.push_back(src);
  }
  return out;
}

void readParticles(Reader& top, Scenario& s, const SpeciesIds& ids) {
  Reader r(top.table("particles"), "particles", top);
  s.rsa = readMembered(top, r.tables("rsa"), "particles.rsa", rsaFields(), memberFields(),
                       kMembersDoc, s, ids);
  const auto inl = r.tables("inline");
  for (std::size_t i = 0; i < inl.size(); ++i) {
    Reader q(*inl[i], indexed("particles.inline", i), top);
    InlineParticle p;
    p.line = q.line();
    p.temperature = s.particleTemperature; // the default: [thermal].temperature
    readFields(q, p, inlineFields());
    requireSpecies(q, s, ids, p.species, q.get("species"), "species");
    q.finish();
    s.inlineParticles.push_back(p);
  }
  readFields(r, s, particlesFields());
  r.finish();
  if (s.rsa.empty() && s.inlineParticles.empty() && s.csvPath.empty() && !top.has("feed"))
    fail(top.file(), top.source(), "particles", "no particle source", {},
         "at least one of [[particles.rsa]], [[particles.inline]], particles.csv, [[feed]]");
}

void readFeeds(Reader& top, Scenario& s, const SpeciesIds& ids) {
  s.feeds = readMembered(top, top.tables("feed"), "feed", feedFields(), feedMemberFields(),
                         kFeedMembersDoc, s, ids);
}

void readCharge(Reader& top, Scenario& s) {
  Reader r(top.table("charge"), "charge", top);
  readFields(r, s, chargeFields());
  s.chargeLine = r.fileLine();
  r.finish();
}

void readWalls(Reader& top, Scenario& s, const SpeciesIds& ids) {
  const auto list = top.tables("walls");
  for (std::size_t i = 0; i < list.size(); ++i) {
    Reader r(*list[i], indexed("walls", i), top);
    WallSpec w;
    w.line = r.line();
    readFields(r, w, wallFields());
    requireSpecies(r, s, ids, w.species, r.get("species"), "species");
    r.finish();
    s.walls.push_back(w);
  }
}

void readModel(Reader& top, Scenario& s) {
  static const std::vector<Field<Scenario>> contact = contactSection();
  readSection(top, "contact", s, contact);
  readSection(top, "bond", s, bondFields());
  readSection(top, "thermal", s, thermalFields());
  readSection(top, "near_field", s, nearFieldFields());
  readSection(top, "electric", s, electricFields());
  {
    Reader r(top.table("coulomb"), "coulomb", top);
    readFields(r, s, coulombFields());
    s.coulombLine = r.fileLine();
    r.finish();
  }
  readSection(top, "charging", s, chargingFields());
  readSection(top, "dielectrophoresis", s, dielectrophoresisFields());
  readSection(top, "drag", s, dragFields());
  readSection(top, "gravity", s, gravityFields());
  coreCheck(top, "model", [&] { validate(s.model, s.species.size()); });
}

void readDomain(Reader& top, Scenario& s) {
  if (!top.get("domain")) return; // get: [domain] is among the top level's known keys
  Reader r(top.table("domain"), "domain", top);
  DomainBox box;
  readFields(r, box, domainFields());
  // A wall cannot cut a periodic direction: its normal must have no component along one.
  const auto walls = top.tables("walls");
  for (std::size_t i = 0; i < s.walls.size() && i < walls.size(); ++i) {
    if (s.walls[i].shape != WallShape::Plane) continue; // not imaged across periodic faces
    const Vec3& nrm = s.walls[i].normal;
    const double c[3] = {nrm.x, nrm.y, nrm.z};
    for (std::size_t d = 0; d < 3; ++d) {
      if (!box.periodic[d] || c[d] == 0.0) continue;
      const toml::node* given = walls[i]->get("normal");
      fail(top.file(), given ? given->source() : walls[i]->source(),
           indexed("walls", i) + ".normal",
           std::string("a wall cannot cut the periodic axis ") + kAxisNames[d] +
               " of [domain] periodic",
           given ? render(*given) : "[1, 0, 0] (the default)",
           std::string("a normal with no ") + kAxisNames[d] +
               " component while that axis is periodic");
    }
  }
  if (box.removesFar() && s.feeds.empty())
    r.bad(*r.get("far_distance"), "far_distance",
          "the distance is measured from the feeds' nozzles, and the scenario has no [[feed]]",
          "inf (off) without a [[feed]], or a [[feed]] table");
  s.domain = box;
  s.domainLine = r.fileLine();
  r.finish();
}

Scenario fromTable(const toml::table& root, const std::string& file) {
  Scenario s;
  s.fileName = file;
  Reader top(root, "", file, &s.warnings);
  readScenario(top, s);
  readSpecies(top, s);
  const SpeciesIds ids = speciesIds(s);
  readSpeciesPairs(top, s, ids);
  readModel(top, s); // before particles: [thermal].temperature is the particles' default
  readParticles(top, s, ids);
  readCharge(top, s);
  readFeeds(top, s, ids);
  readWalls(top, s, ids);
  readSection(top, "integrator", s, integratorFields());
  readSection(top, "neighbors", s, neighborFields());
  readDomain(top, s);
  readSection(top, "analysis", s, analysisFields()); // after [[walls]]: substrate_wall
  readSection(top, "output", s, outputFields());
  top.finish();
  return s;
}

} // namespace

namespace internal {

toml::table parseRoot(std::string_view text, std::string_view fileName) {
  const std::string file(fileName);
  text = withoutBom(text); // toml++ skips one too; the line numbers stay the same
  checkNesting(text, file, false);
  try {
    return toml::parse(text, fileName);
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    throw ScenarioError(file + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) +
                        ": TOML syntax error: " + std::string(e.description()));
  }
}

} // namespace internal

Scenario parseScenario(std::string_view text, std::string_view fileName,
                       std::span<const std::string> overrides) {
  toml::table root = parseRoot(text, fileName);
  if (overrides.size() > 1) {
    const toml::table before = root;
    for (const std::string& o : overrides) applyOverride(root, o);
    refuseRepeatedKeys(before, overrides);
  } else {
    for (const std::string& o : overrides) applyOverride(root, o);
  }
  return fromTable(root, std::string(fileName));
}

Scenario loadScenario(const std::string& path, std::span<const std::string> overrides) {
  return parseScenario(readInputFile(path, "scenario file", kMaxScenarioBytes), path, overrides);
}

} // namespace electrodem::io
