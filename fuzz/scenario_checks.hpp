#pragma once
// What fuzz_scenario and fuzz_overrides check once they have a scenario text and its --set
// overrides: parseScenario may only throw electrodem::InvalidArgument (bad input, exit 2 in
// the CLI); the resolved scenario parses back to the same text (docs/scenario.md); build()
// runs when it is cheap. Anything else aborts with the target's name: a finding.
#include "electrodem/io/scenario.hpp"
#include "fuzz_common.hpp"

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <string_view>
#include <typeinfo>
#include <vector>

namespace electrodem::fuzz {

/// Each line of text (without its newline) as one --set override.
inline std::vector<std::string> overrideLines(std::string_view text) {
  std::vector<std::string> lines;
  while (!text.empty()) {
    const auto nl = text.find('\n');
    lines.emplace_back(text.substr(0, nl));
    if (nl == std::string_view::npos) break;
    text.remove_prefix(nl + 1);
  }
  return lines;
}

// build() runs RSA: a failing packing tries max_attempts candidates per sphere, so its cost
// is about count * max_attempts cheap overlap tests (27 grid cells each). 2e6 of them take
// well under a second even under ASan; more would make the fuzzer report slow inputs as
// timeouts that are the product working as specified (the accepted ranges allow 1e8 spheres
// and 1e9 attempts: a real run may ask for that). 5000 spheres in all bounds the memory.
inline constexpr double kMaxRsaSpheres = 5000.0;
inline constexpr double kMaxRsaWork = 2.0e6;

inline bool cheapToBuild(const io::Scenario& s) {
  // A CSV is read from the file system (fuzz_particle_csv covers the parser); a fuzzed path
  // could name /dev/zero or a FIFO.
  if (!s.csvPath.empty()) return false;
  double spheres = 0.0, work = 0.0;
  for (const io::RsaSource& r : s.rsa) {
    double n = 0.0;
    for (const io::RsaMember& m : r.members) n += static_cast<double>(m.count);
    spheres += n;
    work += n * static_cast<double>(r.maxAttempts);
  }
  return spheres <= kMaxRsaSpheres && work <= kMaxRsaWork;
}

/// Parse, echo round trip, build when cheap; returns 0 (libFuzzer's "keep going").
inline int checkScenario(const char* target, std::string_view text, std::string_view name,
                         const std::vector<std::string>& overrides) {
  io::Scenario s;
  try {
    s = io::parseScenario(text, name, overrides);
  } catch (const InvalidArgument&) {
    return 0; // rejected with a message: the expected outcome for bad input
  } catch (const std::exception& e) {
    finding(target, "parseScenario threw " + std::string(typeid(e).name()), e.what());
  }
  const std::string resolved = io::resolvedToml(s);
  try {
    const std::string again = io::resolvedToml(io::parseScenario(resolved, "resolved.toml"));
    if (again != resolved)
      finding(target, "resolvedToml round trip differs", resolved + "\n----\n" + again);
  } catch (const std::exception& e) {
    finding(target, "the resolved scenario does not parse: " + std::string(typeid(e).name()),
            std::string(e.what()) + "\n----\n" + resolved);
  }
  if (!cheapToBuild(s)) return 0;
  try {
    const io::BuiltScenario b = io::build(s);
    (void)b.makeIntegrator();
  } catch (const InvalidArgument&) {
    return 0;
  } catch (const std::exception& e) {
    finding(target, "build threw " + std::string(typeid(e).name()), e.what());
  }
  return 0;
}

} // namespace electrodem::fuzz
