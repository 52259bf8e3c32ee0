// libFuzzer target: arbitrary bytes through the scenario parser, the --set overrides, the
// resolved-scenario echo and build() (issue #5, docs/bad_input.md).
//
// Input: the scenario text; if it contains a line "#--set" (a TOML comment, so every seed
// without it is a plain scenario file), each line after it is one --set override.
//
// Findings: a crash, a sanitizer report, a hang (-timeout), or any exception other than
// electrodem::InvalidArgument (ScenarioError derives from it: the documented "bad input"
// error, exit code 2 in the CLI). The round trip parse(resolvedToml(s)) must give the same
// text again (docs/scenario.md promises it) and must not throw.
#include "electrodem/io/scenario.hpp"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <string_view>
#include <typeinfo>
#include <vector>

namespace {

using namespace electrodem;

// build() runs RSA: a failing packing tries max_attempts candidates per sphere, so its cost
// is about count * max_attempts cheap overlap tests (27 grid cells each). 2e6 of them take
// well under a second even under ASan; more would make the fuzzer report slow inputs as
// timeouts that are the product working as specified (the accepted ranges allow 1e8 spheres
// and 1e9 attempts: a real run may ask for that). 5000 spheres in all bounds the memory.
constexpr double kMaxRsaSpheres = 5000.0;
constexpr double kMaxRsaWork = 2.0e6;

bool cheapToBuild(const io::Scenario& s) {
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

[[noreturn]] void finding(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz_scenario: %s: %s\n", what, detail.c_str());
  std::abort();
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view all(reinterpret_cast<const char*>(data), size);
  std::string_view text = all;
  std::vector<std::string> overrides;
  constexpr std::string_view kMarker = "\n#--set\n";
  if (const auto at = all.find(kMarker); at != std::string_view::npos) {
    text = all.substr(0, at + 1);
    std::string_view rest = all.substr(at + kMarker.size());
    while (!rest.empty()) {
      const auto nl = rest.find('\n');
      overrides.emplace_back(rest.substr(0, nl));
      if (nl == std::string_view::npos) break;
      rest.remove_prefix(nl + 1);
    }
  }
  io::Scenario s;
  try {
    s = io::parseScenario(text, "fuzz.toml", overrides);
  } catch (const InvalidArgument&) {
    return 0; // rejected with a message: the expected outcome for bad input
  } catch (const std::exception& e) {
    finding(("parseScenario threw " + std::string(typeid(e).name())).c_str(), e.what());
  }

  // Echo: the resolved text parses back to the same text.
  const std::string resolved = io::resolvedToml(s);
  try {
    const std::string again = io::resolvedToml(io::parseScenario(resolved, "resolved.toml"));
    if (again != resolved)
      finding("resolvedToml round trip differs", resolved + "\n----\n" + again);
  } catch (const std::exception& e) {
    finding(("the resolved scenario does not parse: " + std::string(typeid(e).name())).c_str(),
            std::string(e.what()) + "\n----\n" + resolved);
  }

  if (!cheapToBuild(s)) return 0;
  try {
    const io::BuiltScenario b = io::build(s);
    (void)b.makeIntegrator();
  } catch (const InvalidArgument&) {
    return 0;
  } catch (const std::exception& e) {
    finding(("build threw " + std::string(typeid(e).name())).c_str(), e.what());
  }
  return 0;
}
