#pragma once
// A minimal scenario text and the checks of a refused one, for the scenario reader's tests.
#include "electrodem/io/scenario.hpp"

#include <gtest/gtest.h>

#include <initializer_list>
#include <string>
#include <vector>

namespace electrodem::test_support {

/// One species, one sphere at the origin, 0.01 s.
inline const std::string kMinimalScenario = R"(
[scenario]
name = "t"
duration = 0.01

[[species]]
name = "a"

[[particles.inline]]
position = [0.0, 0.0, 0.0]
radius = 0.1
species = "a"
)";

/// The ScenarioError message of parsing text as "in.toml" (fails the test when it parses).
inline std::string scenarioErrorOf(const std::string& text,
                                   std::vector<std::string> overrides = {}) {
  try {
    io::parseScenario(text, "in.toml", overrides);
  } catch (const io::ScenarioError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no ScenarioError for:\n" << text;
  return {};
}

/// msg holds every one of parts.
inline void expectHas(const std::string& msg, std::initializer_list<const char*> parts) {
  for (const char* p : parts)
    EXPECT_NE(msg.find(p), std::string::npos) << msg << "\n  lacks: " << p;
}

} // namespace electrodem::test_support
