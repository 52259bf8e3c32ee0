// libFuzzer target: arbitrary bytes through the scenario parser, the --set overrides, the
// resolved-scenario echo and build() (docs/bad_input.md).
//
// Input: the scenario text; if it contains a line "#--set" (a TOML comment, so every seed
// without it is a plain scenario file), each line after it is one --set override.
//
// Findings: a crash, a sanitizer report, a hang (-timeout), or any exception other than
// electrodem::InvalidArgument (ScenarioError derives from it: the documented "bad input"
// error, exit code 2 in the CLI). The round trip parse(resolvedToml(s)) must give the same
// text again (docs/scenario.md promises it) and must not throw.
#include "scenario_checks.hpp"

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view all(reinterpret_cast<const char*>(data), size);
  std::string_view text = all;
  std::vector<std::string> overrides;
  constexpr std::string_view kMarker = "\n#--set\n";
  if (const auto at = all.find(kMarker); at != std::string_view::npos) {
    text = all.substr(0, at + 1);
    overrides = electrodem::fuzz::overrideLines(all.substr(at + kMarker.size()));
  }
  return electrodem::fuzz::checkScenario("fuzz_scenario", text, "fuzz.toml", overrides);
}
