// [dielectrophoresis]: read into the model, echoed, and a medium permittivity below 1 refused
// naming the key.
#include "electrodem/io/scenario.hpp"
#include "support/scenario_text.hpp"

#include <gtest/gtest.h>

using namespace electrodem;
using namespace electrodem::io;

TEST(DielectrophoresisKeys, AreReadEchoedAndRefusedWhenBad) {
  const std::string text = test_support::kMinimalScenario +
                           "\n[dielectrophoresis]\nenabled = true\nmedium_permittivity = 1.5\n";
  const BuiltScenario b = build(parseScenario(text, "in.toml"));
  EXPECT_TRUE(b.model.dielectrophoresis.enabled);
  EXPECT_EQ(b.model.dielectrophoresis.mediumPermittivity, 1.5);
  const std::string echoed = resolvedToml(parseScenario(text, "in.toml"));
  EXPECT_NE(echoed.find("[dielectrophoresis]\nenabled = true\nmedium_permittivity = 1.5\n"),
            std::string::npos)
      << echoed;
  const std::string bad = test_support::scenarioErrorOf(
      test_support::kMinimalScenario + "\n[dielectrophoresis]\nmedium_permittivity = 0.5\n");
  EXPECT_NE(bad.find("medium_permittivity"), std::string::npos) << bad;
  EXPECT_NE(bad.find("finite and >= 1"), std::string::npos) << bad;
}
