// libFuzzer target: arbitrary bytes as --set overrides (issue 10, docs/bad_input.md). The
// bytes are split into lines, each line one override, applied to a small valid scenario held
// here (two species, a species pair, an RSA packing, an inline particle, a wall, fields, the
// near field, [domain]), so the fuzzer spends its time on the override grammar, on deep and
// long keys and on what overrides can make of a valid scenario, not on finding one.
//
// Findings: a crash, a sanitizer report, a hang (-timeout), or any exception other than
// electrodem::InvalidArgument (ScenarioError derives from it: exit 2 in the CLI). As in
// fuzz_scenario, the resolved scenario must parse back to the same text, and build() runs
// when it is cheap.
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

constexpr std::string_view kBase = R"([scenario]
name = "fuzz"
duration = 0.01

[[species]]
name = "a"

[[species]]
name = "b"
density = 5000.0

[[species_pairs]]
between = ["a", "b"]
pp = 2.5

[[particles.rsa]]
region = "box"
lo = [0.0, 0.0, 0.0]
hi = [1.0, 1.0, 1.0]
max_attempts = 1000
members = [{ species = "a", count = 4, radius = 0.05 }, { species = "b", count = 1, radius = 0.1 }]

[[particles.inline]]
position = [3.0, 0.0, 0.0]
radius = 0.1
species = "b"

[[walls]]
point = [-1.0, 0.0, 0.0]
normal = [1.0, 0.0, 0.0]
species = "a"

[electric]
E = [-100.0, 0.0, 0.0]
region = "below_x"
x0 = 2.0

[near_field]
enabled = true
cutoff = 0.5

[domain]
lo = [-5.0, -5.0, -5.0]
hi = [5.0, 5.0, 5.0]
)";

// As fuzz_scenario: build() runs RSA, whose failing packing costs count * max_attempts.
constexpr double kMaxRsaSpheres = 5000.0;
constexpr double kMaxRsaWork = 2.0e6;

bool cheapToBuild(const io::Scenario& s) {
  if (!s.csvPath.empty()) return false; // a fuzzed path could name anything
  double spheres = 0.0, work = 0.0;
  for (const io::RsaSource& r : s.rsa) {
    double n = 0.0;
    for (const io::RsaMember& m : r.members) n += static_cast<double>(m.count);
    spheres += n;
    work += n * static_cast<double>(r.maxAttempts);
  }
  return spheres <= kMaxRsaSpheres && work <= kMaxRsaWork;
}

[[noreturn]] void finding(const std::string& what, const std::string& detail) {
  std::fprintf(stderr, "fuzz_overrides: %s: %s\n", what.c_str(), detail.c_str());
  std::abort();
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view rest(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> overrides;
  while (!rest.empty()) {
    const auto nl = rest.find('\n');
    overrides.emplace_back(rest.substr(0, nl));
    if (nl == std::string_view::npos) break;
    rest.remove_prefix(nl + 1);
  }
  io::Scenario s;
  try {
    s = io::parseScenario(kBase, "base.toml", overrides);
  } catch (const InvalidArgument&) {
    return 0; // rejected with a message: the expected outcome for bad input
  } catch (const std::exception& e) {
    finding("parseScenario threw " + std::string(typeid(e).name()), e.what());
  }

  const std::string resolved = io::resolvedToml(s);
  try {
    const std::string again = io::resolvedToml(io::parseScenario(resolved, "resolved.toml"));
    if (again != resolved)
      finding("resolvedToml round trip differs", resolved + "\n----\n" + again);
  } catch (const std::exception& e) {
    finding("the resolved scenario does not parse: " + std::string(typeid(e).name()),
            std::string(e.what()) + "\n----\n" + resolved);
  }

  if (!cheapToBuild(s)) return 0;
  try {
    const io::BuiltScenario b = io::build(s);
    (void)b.makeIntegrator();
  } catch (const InvalidArgument&) {
    return 0;
  } catch (const std::exception& e) {
    finding("build threw " + std::string(typeid(e).name()), e.what());
  }
  return 0;
}
