// libFuzzer target: arbitrary bytes as --set overrides (docs/bad_input.md). The
// bytes are split into lines, each line one override, applied to a small valid scenario held
// here (two species, a species pair, an RSA packing, an inline particle, a wall, fields, the
// near field, [domain]), so the fuzzer spends its time on the override grammar, on deep and
// long keys and on what overrides can make of a valid scenario, not on finding one.
//
// Findings: a crash, a sanitizer report, a hang (-timeout), or any exception other than
// electrodem::InvalidArgument (ScenarioError derives from it: exit 2 in the CLI). As in
// fuzz_scenario, the resolved scenario must parse back to the same text, and build() runs
// when it is cheap.
#include "scenario_checks.hpp"

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace {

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

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  return electrodem::fuzz::checkScenario("fuzz_overrides", kBase, "base.toml",
                                         electrodem::fuzz::overrideLines(bytes));
}
