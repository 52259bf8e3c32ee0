#pragma once
// What the pieces of the scenario reader share, internal to src/io/scenario: the nesting
// limits, the schema tables of the sections, the schema builders more than one table uses, and
// the reader's species lookup and entry points the overrides and the builder call.
#include "electrodem/io/scenario.hpp"

#include "../schema_reader.hpp"

#include <toml++/toml.h>

#include <cmath>
#include <cstddef>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

/// The accessor of a part of a Scenario: AT(model.bond.enabled).
#define AT(member)                                                                                 \
  [](Scenario & s) -> auto& {                                                                      \
    return s.member;                                                                               \
  }

namespace electrodem::io::internal {

// ------------------------------------------------------------------ nesting (nesting.cpp)

/// The most parts of a dotted key or table header, and the deepest nesting of tables and
/// arrays, that a scenario may have (docs/scenario.md).
constexpr std::size_t kMaxKeyParts = 32;
constexpr std::size_t kMaxNesting = 64;

bool isBareKeyChar(char c);

/// Refuses TOML text whose keys or nesting go deeper than kMaxKeyParts / kMaxNesting,
/// before toml++ sees it (nesting.cpp). `where` names the text.
void checkNesting(std::string_view t, const std::string& where, bool fromOverride);

// ------------------------------------------------------------------ the schema

// The sections' keys, each declared once: read in this order, echoed in this order,
// documented in this order (docs/scenario.md's tables are generated from them). The laws
// and the per-species and per-pair parameters are in laws.cpp.

constexpr const char* kAxisNames[3] = {"x", "y", "z"};

/// A check after the keys before it were read (no key of its own: not echoed, not listed).
template <class T>
schema::Field<T> check(std::function<void(schema::Reader&, T&)> f) {
  return {{}, std::move(f), [](schema::TomlWriter&, const T&) {}, {}};
}

/// A direction read as a vector, made safe to normalise. One whose largest |component| lies
/// in [1e-150, 1e150] is returned as given: its norm is accurate, and the code using it
/// normalises it as before, bit for bit. A smaller or larger one is scaled by that component
/// and normalised here, since its squares underflow or overflow: [5e-324, 0, 0] had length
/// 0 (refused as "got 0" next to the value), [1e300, 1e300, 0] inf. Nothing when all are 0.
std::optional<Vec3> safeDirection(const Vec3& v);

/// Checks that `key` (acc(t) gives it) is a direction (safeDirection) and makes it safe;
/// refused, naming the key and the value, when all its components are 0.
template <class T, class Acc>
schema::Field<T> directionCheck(std::string key, Acc acc) {
  return check<T>([key = std::move(key), acc](schema::Reader& r, T& t) {
    const std::optional<Vec3> d = safeDirection(acc(t));
    if (!d) r.bad(*r.get(key), key, "value out of range", "a direction: not all zero");
    acc(t) = *d;
  });
}

/// hi of a box: three numbers, each component above lo's (acc(t) gives lo and hi).
template <class T, class Lo, class Hi>
std::vector<schema::Field<T>> boxCorners(Lo lo, Hi hi, const std::string& meaning) {
  return {schema::vec<T>("lo", lo, {"m", meaning + ": the low corner"}, true),
          schema::vec<T>("hi", hi, {"m", meaning + ": the high corner"}, true,
                         "finite, each component > lo's"),
          check<T>([lo, hi](schema::Reader& r, T& t) {
            const Vec3 l = lo(t), h = hi(t);
            if (!(h.x > l.x && h.y > l.y && h.z > l.z))
              r.bad(*r.get("hi"), "hi", "value out of range", "each component > lo's");
          })};
}

/// The path of key `k`, absolute (relative ones to the scenario file's folder).
std::string pathNextTo(schema::Reader& r, const char* k, const char* accepted);

// The particle sections (schema_particles.cpp).
extern const schema::Names<ChargeRule> kChargeRules;
const std::vector<schema::Field<Scenario>>& scenarioFields();
const schema::Field<Species>& speciesName();
extern const KeyDoc kBetweenDoc;
const std::vector<schema::Field<Scenario>>& particlesFields();
const std::vector<schema::Field<RsaSource>>& rsaFields();
extern const KeyDoc kMembersDoc;
const std::vector<schema::Field<RsaMember>>& memberFields();
const std::vector<schema::Field<FeedSpec>>& feedFields();
extern const KeyDoc kFeedMembersDoc;
const std::vector<schema::Field<FeedMemberSpec>>& feedMemberFields();
const std::vector<schema::Field<InlineParticle>>& inlineFields();
const std::vector<schema::Field<Scenario>>& chargeFields();
const std::vector<schema::Field<SpeciesChargeSpec>>& speciesChargeFields();
const std::vector<schema::Field<WallSpec>>& wallFields();

// The model sections (schema_model.cpp).
std::vector<schema::Field<Scenario>> contactSection();
const std::vector<schema::Field<Scenario>>& bondFields();
const std::vector<schema::Field<Scenario>>& thermalFields();
const std::vector<schema::Field<Scenario>>& nearFieldFields();
const std::vector<schema::Field<Scenario>>& electricFields();
const std::vector<schema::Field<Scenario>>& coulombFields();
const std::vector<schema::Field<Scenario>>& chargingFields();
const std::vector<schema::Field<Scenario>>& dielectrophoresisFields();
const std::vector<schema::Field<Scenario>>& dragFields();
const std::vector<schema::Field<Scenario>>& gravityFields();

// The run sections (schema_run.cpp).
const std::vector<schema::Field<Scenario>>& integratorFields();
const std::vector<schema::Field<Scenario>>& neighborFields();
const std::vector<schema::Field<DomainBox>>& domainFields();
const std::vector<schema::Field<Scenario>>& analysisFields();
const std::vector<schema::Field<Scenario>>& outputFields();
/// Whether direction d has a part in the plane of normal n (the printed-line track's).
bool inSubstratePlane(const Vec3& d, const Vec3& n);

// ------------------------------------------------------------------ reader (reader.cpp)

/// Species name -> id: a lookup per use (particles, walls, pairs) in O(1), not a scan of the
/// species (thousands of species made the reader quadratic).
using SpeciesIds = std::unordered_map<std::string, std::size_t>;

SpeciesIds speciesIds(const Scenario& s);

/// Scenario text as a TOML table (a syntax error named by file, line and column).
toml::table parseRoot(std::string_view text, std::string_view fileName);

// ------------------------------------------------------------------ overrides (overrides.cpp)

/// One --set key.path=value applied to the parsed root.
void applyOverride(toml::table& root, const std::string& text);

/// Two overrides of one key (in any spelling) are refused, naming both; `root` is the text
/// before the overrides.
void refuseRepeatedKeys(const toml::table& root, std::span<const std::string> overrides);

} // namespace electrodem::io::internal
