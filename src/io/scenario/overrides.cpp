// Scenario files (TOML): the --set overrides, findScenarioKey, the resolved echo and the schema's
// listing. Keys: docs/scenario.md.
#include "scenario_internal.hpp"

#include "../laws.hpp"

#include "electrodem/io/files.hpp"
#include "electrodem/io/input_file.hpp"

#include <algorithm>
#include <charconv>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace electrodem::io {

using namespace schema;
using namespace internal;

namespace {

bool isIndex(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

const char* const kKeyPathGrammar =
    "a key path of parts separated by '.', each a bare key [A-Za-z0-9_-]+ optionally followed "
    "by [index], or an index (digits): species[0].density or species.0.density "
    "(docs/scenario.md)";

/// Splits a --set key path into parts by the grammar of kKeyPathGrammar ("a.b[1].c",
/// "a.b.1.c"); parts of digits are array indices. The loose splitter before took
/// "species[0.density" and "species]0[.density" for species[0].density. `offset` is where the
/// path starts in the override (for the position a message names).
std::vector<std::string> splitPath(std::string_view path, std::size_t offset,
                                   const std::function<void(const std::string&)>& bad) {
  std::vector<std::string> seg;
  std::size_t i = 0;
  auto malformed = [&](const std::string& what) {
    bad("malformed key path at character " + std::to_string(offset + i + 1) + " (" + what + ")");
  };
  auto charAt = [&] {
    return i < path.size() ? "'" + echoed(path.substr(i, 1)) + "'" : std::string("the end");
  };
  for (;;) {
    const std::size_t b = i;
    while (i < path.size() && isBareKeyChar(path[i])) ++i;
    if (i == b) malformed(charAt() + " where a key or an index must start");
    seg.emplace_back(path.substr(b, i - b));
    if (i < path.size() && path[i] == '[') {
      const std::size_t d = ++i;
      while (i < path.size() && path[i] >= '0' && path[i] <= '9') ++i;
      if (i == d) malformed(charAt() + " where an index (digits) must follow '['");
      if (i == path.size() || path[i] != ']')
        malformed(charAt() + " where ']' must close the index");
      seg.emplace_back(path.substr(d, i - d));
      ++i;
    }
    if (seg.size() > kMaxKeyParts)
      bad("a key path of more than " + std::to_string(kMaxKeyParts) +
          " parts (a key or an index each)");
    if (i == path.size()) return seg;
    if (path[i] != '.') malformed(charAt() + " where '.' or the end must follow a part");
    ++i;
  }
}

/// A table an override creates: its source path is the override's, so a message about it
/// (an unknown key, say) names the --set, not the scenario file.
toml::table overrideTable(const std::string& source) {
  toml::table doc = toml::parse(std::string_view("[t]"), std::string_view(source));
  return std::move(*doc.get_as<toml::table>("t"));
}

} // namespace

namespace internal {

void applyOverride(toml::table& root, const std::string& text) {
  const std::string source = overrideSource(text);
  auto badSet = [&](const std::string& problem, const std::string& accepted) {
    throw ScenarioError(source + ": " + problem + "; accepted: " + accepted);
  };
  const auto eq = text.find('=');
  if (eq == std::string::npos) badSet("no '=' (key without a value)", "key.path=value");
  // Blanks around the key are dropped (--set ' scenario.duration = 0.1 ').
  const std::string_view rawKey = std::string_view(text).substr(0, eq);
  const auto kb = rawKey.find_first_not_of(" \t");
  if (kb == std::string_view::npos) badSet("no key", "key.path=value");
  const std::string_view keyPath = rawKey.substr(kb, rawKey.find_last_not_of(" \t") + 1 - kb);
  const std::string valueText = text.substr(eq + 1);
  const auto seg =
      splitPath(keyPath, kb, [&](const std::string& problem) { badSet(problem, kKeyPathGrammar); });
  if (isIndex(seg.back()))
    badSet("the key path ends in an index", "a path that ends in a key: species[0].density");

  // The value as TOML; a bare word is a string (--set contact.friction=none). The value's
  // source path is the override's, so an error in it names the override, not the file.
  toml::table parsed;
  const std::string doc = "v = " + valueText;
  checkNesting(doc, source, true);
  bool ok = false;
  try {
    parsed = toml::parse(std::string_view(doc), std::string_view(source));
    ok = parsed.size() == 1 && parsed.contains("v");
  } catch (const toml::parse_error&) {
  }
  if (!ok) {
    std::string v = valueText;
    while (!v.empty() && (v.front() == ' ' || v.front() == '\t')) v.erase(v.begin());
    while (!v.empty() && (v.back() == ' ' || v.back() == '\t')) v.pop_back();
    if (v.empty()) badSet("no value", "key.path=value with a TOML value");
    const std::string quoted = "v = '" + v + "'";
    try {
      parsed = toml::parse(std::string_view(quoted), std::string_view(source));
    } catch (const toml::parse_error&) {
      badSet("value is not TOML", "a TOML value (number, string, boolean, array)");
    }
  }

  toml::node* cur = &root;
  for (std::size_t k = 0; k + 1 < seg.size(); ++k) {
    const std::string& s = seg[k];
    if (isIndex(s)) {
      auto a = cur->as_array();
      // from_chars, not std::stoul: an index beyond size_t made stoul throw
      // std::out_of_range, which the CLI reported as a numerical failure (exit 3).
      std::size_t i = 0;
      const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), i);
      const bool fits = ec == std::errc{} && end == s.data() + s.size();
      if (!a)
        badSet("index " + echoed(s) + " applied to a non-array",
               "an index into an array of tables");
      if (!fits || i >= a->size())
        badSet("index " + echoed(s) + " out of range",
               a->empty() ? std::string("none: the array is empty")
                          : "0 to " + std::to_string(a->size() - 1));
      cur = a->get(i);
    } else {
      auto t = cur->as_table();
      if (!t) badSet("'" + echoed(s) + "' is not in a table", "a path of tables");
      if (!t->contains(s)) {
        if (k + 1 < seg.size() && isIndex(seg[k + 1]))
          badSet("no array '" + echoed(s) + "'", "an existing array of tables");
        t->insert(s, overrideTable(source));
      }
      toml::node* next = t->get(s);
      // An array of tables addressed without an index: the only element if there is one.
      if (auto a = next->as_array(); a && !(k + 1 < seg.size() && isIndex(seg[k + 1]))) {
        if (a->size() != 1)
          badSet("'" + echoed(s) + "' has " + std::to_string(a->size()) + " entries",
                 "an index: " + echoed(s) + "[i]");
        next = a->get(0);
      }
      cur = next;
    }
  }
  auto t = cur->as_table();
  if (!t) badSet("parent of '" + echoed(seg.back()) + "' is not a table", "a path of tables");
  if (auto a = t->get_as<toml::array>(seg.back()); a && a->is_array_of_tables())
    badSet("cannot replace an array of tables", "a key inside one entry");
  parsed.get("v")->visit([&](auto& n) { t->insert_or_assign(seg.back(), std::move(n)); });
}

} // namespace internal

namespace {

/// A value as TOML text, its floats as their shortest decimal (0.04, not toml++'s
/// 0.040000000000000001), for messages.
std::string valueText(const toml::node& n) {
  if (const auto* d = n.as_floating_point()) return formatNumber(d->get());
  if (const auto* a = n.as_array()) {
    std::string out = "[";
    for (std::size_t k = 0; k < a->size(); ++k) out += (k ? ", " : "") + valueText(*a->get(k));
    return out + "]";
  }
  // Tables are spelt here too: toml++'s formatter sizes an inline array by casting log10 of each
  // float to size_t, undefined for floats below 0.1 (found by fuzz_overrides).
  if (const auto* t = n.as_table()) {
    std::string out = "{";
    bool first = true;
    for (const auto& [k, v] : *t) {
      out += (first ? " " : ", ") + std::string(k.str()) + " = " + valueText(v);
      first = false;
    }
    return out + (first ? "}" : " }");
  }
  std::ostringstream os;
  n.visit([&](const auto& v) { os << v; });
  return os.str();
}

/// findScenarioKey in a parsed root.
ScenarioKey keyIn(const toml::table& root, std::string_view keyPath) {
  const auto kb = keyPath.find_first_not_of(" \t"); // blanks dropped as by --set
  keyPath = kb == std::string_view::npos
                ? std::string_view()
                : keyPath.substr(kb, keyPath.find_last_not_of(" \t") + 1 - kb);
  const std::vector<std::string> seg = splitPath(keyPath, 0, [&](const std::string& problem) {
    throw ScenarioError("key " + std::string(keyPath) + ": " + problem +
                        "; accepted: " + kKeyPathGrammar);
  });
  ScenarioKey key;
  // The parts walked as applyOverride walks them, without creating any; past a part the text
  // lacks, the rest is only spelt.
  const toml::node* cur = &root;
  for (std::size_t k = 0; k < seg.size(); ++k) {
    const std::string& s = seg[k];
    const toml::node* next = nullptr;
    if (isIndex(s)) {
      const std::size_t nz = s.find_first_not_of('0');
      key.path += "[" + (nz == std::string::npos ? std::string("0") : s.substr(nz)) + "]";
      std::size_t i = 0;
      const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), i);
      const toml::array* a = cur ? cur->as_array() : nullptr;
      if (a && ec == std::errc{} && end == s.data() + s.size() && i < a->size()) next = a->get(i);
    } else {
      key.path += (key.path.empty() ? "" : ".") + s;
      const toml::table* t = cur ? cur->as_table() : nullptr;
      next = t ? t->get(s) : nullptr;
      const toml::array* a = next ? next->as_array() : nullptr;
      if (a && a->is_array_of_tables() && a->size() == 1 && k + 1 < seg.size() &&
          !isIndex(seg[k + 1])) {
        key.path += "[0]"; // the only entry, as the override takes it
        next = a->get(0);
      }
    }
    cur = next;
  }
  if (cur) key.value = valueText(*cur);
  return key;
}

} // namespace

namespace internal {

/// Two overrides of one key (in any spelling: species[0].density and species.0.density) are
/// refused, naming both, as the sweep refuses a key given twice: the later one silently won.
/// `root` is the text before the overrides, which every override was applied to already.
void refuseRepeatedKeys(const toml::table& root, std::span<const std::string> overrides) {
  std::vector<std::pair<std::string, std::size_t>> paths; // canonical path, override index
  for (std::size_t k = 0; k < overrides.size(); ++k) {
    const std::string& o = overrides[k];
    paths.emplace_back(keyIn(root, std::string_view(o).substr(0, o.find('='))).path, k);
  }
  std::stable_sort(paths.begin(), paths.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  for (std::size_t k = 1; k < paths.size(); ++k)
    if (paths[k].first == paths[k - 1].first)
      throw ScenarioError(overrideSource(overrides[paths[k].second]) + ": " + paths[k].first +
                          " is set twice (also by " +
                          overrideSource(overrides[paths[k - 1].second]) +
                          "); accepted: each key at most once among the overrides");
}

} // namespace internal

ScenarioKey findScenarioKey(std::string_view text, std::string_view fileName,
                            std::string_view keyPath) {
  return keyIn(parseRoot(text, fileName), keyPath);
}

std::string resolvedToml(const Scenario& s) {
  TomlWriter w;
  w.out << "# Resolved scenario: every parameter as used, defaults filled in (docs/scenario.md).\n";
  w.section("[scenario]");
  writeFields(w, s, scenarioFields());
  for (std::size_t k = 0; k < s.species.size(); ++k) {
    const Species& sp = s.species[k];
    w.section("[[species]]");
    speciesName().write(w, sp);
    writeFields(w, sp, speciesFields());
    if (k < s.speciesCharge.size()) writeFields(w, s.speciesCharge[k], speciesChargeFields());
  }
  for (const SpeciesPairSpec& ps : s.speciesPairs) {
    w.section("[[species_pairs]]");
    w.out << "between = [" << TomlWriter::quote(ps.a) << ", " << TomlWriter::quote(ps.b) << "]\n";
    writeFields(w, ps.params, pairFields());
  }
  w.section("[particles]");
  writeFields(w, s, particlesFields());
  for (const RsaSource& r : s.rsa) {
    w.section("[[particles.rsa]]");
    writeFields(w, r, rsaFields());
    w.out << "members = [\n";
    for (const RsaMember& m : r.members)
      w.out << "  { species = " << TomlWriter::quote(m.species) << ", count = " << m.count
            << ", radius = " << TomlWriter::num(m.radius) << " },\n";
    w.out << "]\n";
  }
  for (const InlineParticle& p : s.inlineParticles) {
    w.section("[[particles.inline]]");
    writeFields(w, p, inlineFields());
  }
  w.section("[charge]");
  writeFields(w, s, chargeFields());
  for (const FeedSpec& f : s.feeds) {
    w.section("[[feed]]");
    writeFields(w, f, feedFields());
    w.out << "members = [\n";
    for (const FeedMemberSpec& m : f.members) {
      TomlWriter mw;
      writeFields(mw, m, feedMemberFields());
      std::string body = mw.out.str(); // "k = v" lines as one inline table
      std::string inl;
      for (std::size_t a = 0, b; a < body.size(); a = b + 1) {
        b = body.find('\n', a);
        inl += (inl.empty() ? "" : ", ") + body.substr(a, b - a);
      }
      w.out << "  { " << inl << " },\n";
    }
    w.out << "]\n";
  }
  for (const WallSpec& wl : s.walls) {
    w.section("[[walls]]");
    writeFields(w, wl, wallFields());
  }
  static const std::vector<Field<Scenario>> contact = contactSection();
  const std::pair<const char*, const std::vector<Field<Scenario>>*> model[] = {
      {"[contact]", &contact},
      {"[bond]", &bondFields()},
      {"[thermal]", &thermalFields()},
      {"[near_field]", &nearFieldFields()},
      {"[electric]", &electricFields()},
      {"[coulomb]", &coulombFields()},
      {"[charging]", &chargingFields()},
      {"[dielectrophoresis]", &dielectrophoresisFields()},
      {"[drag]", &dragFields()},
      {"[gravity]", &gravityFields()},
      {"[integrator]", &integratorFields()},
      {"[neighbors]", &neighborFields()}};
  for (const auto& [header, fields] : model) {
    w.section(header);
    writeFields(w, s, *fields);
  }
  if (s.domain) {
    w.section("[domain]");
    writeFields(w, *s.domain, domainFields());
  }
  w.section("[analysis]");
  writeFields(w, s, analysisFields());
  w.section("[output]");
  writeFields(w, s, outputFields());
  return w.out.str();
}

std::vector<SectionDoc> scenarioSchema() {
  static const std::vector<Field<Scenario>> contact = contactSection();
  std::vector<KeyDoc> species{speciesName().doc};
  for (const KeyDoc& k : docsOf(speciesFields())) species.push_back(k);
  for (const KeyDoc& k : docsOf(speciesChargeFields())) species.push_back(k);
  std::vector<KeyDoc> pairs{kBetweenDoc};
  for (const KeyDoc& k : docsOf(pairFields())) pairs.push_back(k);
  std::vector<KeyDoc> rsa = docsOf(rsaFields());
  rsa.push_back(kMembersDoc);
  std::vector<KeyDoc> feedDocs = docsOf(feedFields());
  feedDocs.push_back(kFeedMembersDoc);
  std::vector<SectionDoc> out{
      {"[scenario]", docsOf(scenarioFields())},
      {"[[species]]", species},
      {"[[species_pairs]]", pairs},
      {"[particles]", docsOf(particlesFields())},
      {"[[particles.rsa]]", rsa},
      {"[[particles.rsa]].members", docsOf(memberFields())},
      {"[[particles.inline]]", docsOf(inlineFields())},
      {"[charge]", docsOf(chargeFields())},
      {"[[feed]]", feedDocs},
      {"[[feed]].members", docsOf(feedMemberFields())},
      {"[[walls]]", docsOf(wallFields())},
      {"[contact]", docsOf(contact)},
      {"[bond]", docsOf(bondFields())},
      {"[thermal]", docsOf(thermalFields())},
      {"[near_field]", docsOf(nearFieldFields())},
      {"[electric]", docsOf(electricFields())},
      {"[coulomb]", docsOf(coulombFields())},
      {"[charging]", docsOf(chargingFields())},
      {"[dielectrophoresis]", docsOf(dielectrophoresisFields())},
      {"[drag]", docsOf(dragFields())},
      {"[gravity]", docsOf(gravityFields())},
      {"[integrator]", docsOf(integratorFields())},
      {"[neighbors]", docsOf(neighborFields())},
      {"[domain]", docsOf(domainFields())},
      {"[analysis]", docsOf(analysisFields())},
      {"[output]", docsOf(outputFields())},
  };
  for (SectionDoc& sec : out) // check() fields have no key
    std::erase_if(sec.keys, [](const KeyDoc& k) { return k.key.empty(); });
  return out;
}

} // namespace electrodem::io
