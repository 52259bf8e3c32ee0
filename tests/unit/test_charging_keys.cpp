// [charging], the species' charging keys and [[walls]] grounded: read into the model, echoed
// in the resolved scenario (an infinite relaxation time included) and read back the same,
// and bad values refused naming the key and what is accepted.
#include "electrodem/io/scenario.hpp"
#include "support/scenario_text.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

using namespace electrodem;
using namespace electrodem::io;

namespace {

const std::string kWall =
    "\n[[walls]]\npoint = [0.0, 0.0, -1.0]\nnormal = [0.0, 0.0, 1.0]\nspecies = \"a\"\n"
    "grounded = true\n";
const std::string kCharging = "\n[charging]\nfield = true\nion_density = 3e14\n"
                              "ion_mobility = 1.5e-4\nion_polarity = \"positive\"\n"
                              "corona = \"box\"\nlo = [-1.0, -1.0, -1.0]\nhi = [1.0, 1.0, 1.0]\n"
                              "contact = true\ncontact_conductance = 20.0\n"
                              "max_surface_charge = 1e-5\n";

std::string withSpeciesKeys(const std::string& keys) {
  std::string s = test_support::kMinimalScenario;
  const std::string at = "name = \"a\"\n";
  s.insert(s.find(at) + at.size(), keys);
  return s;
}

} // namespace

TEST(ChargingKeys, AreReadEchoedAndReadBackTheSame) {
  const std::string text = withSpeciesKeys("relative_permittivity = 6.5\nwork_function = 4.7\n"
                                           "charge_relaxation_time = 2e-6\n") +
                           kWall + kCharging;
  const BuiltScenario b = build(parseScenario(text, "in.toml"));
  const ChargingModel& c = b.charging;
  EXPECT_TRUE(c.field);
  EXPECT_EQ(c.ionDensity, 3e14);
  EXPECT_EQ(c.ionMobility, 1.5e-4);
  EXPECT_EQ(c.ionSign, 1);
  EXPECT_EQ(c.corona, FieldRegion::box({-1.0, -1.0, -1.0}, {1.0, 1.0, 1.0}));
  EXPECT_TRUE(c.contact);
  EXPECT_EQ(c.contactConductance, 20.0);
  EXPECT_EQ(c.maxSurfaceCharge, 1e-5);
  EXPECT_EQ(b.species[0].relativePermittivity, 6.5);
  EXPECT_EQ(b.species[0].workFunction, 4.7);
  EXPECT_EQ(b.species[0].chargeRelaxationTime, 2e-6);
  ASSERT_EQ(b.model.walls.size(), 1u);
  EXPECT_TRUE(b.model.walls[0].grounded);
  // The resolved scenario reads back to the same resolved scenario.
  const std::string echoed = resolvedToml(parseScenario(text, "in.toml"));
  EXPECT_NE(echoed.find("[charging]\nfield = true\n"), std::string::npos) << echoed;
  EXPECT_EQ(resolvedToml(parseScenario(echoed, "resolved.toml")), echoed);
  // The defaults: an insulator (an infinite relaxation time) echoed as TOML's inf, read back.
  const std::string plain = resolvedToml(parseScenario(test_support::kMinimalScenario, "in.toml"));
  EXPECT_NE(plain.find("charge_relaxation_time = inf"), std::string::npos) << plain;
  const BuiltScenario d = build(parseScenario(plain, "resolved.toml"));
  EXPECT_TRUE(std::isinf(d.species[0].chargeRelaxationTime));
  EXPECT_FALSE(d.charging.field || d.charging.contact);
}

TEST(ChargingKeys, BadValuesAreRefusedNamingTheKey) {
  using test_support::scenarioErrorOf;
  const std::string base = test_support::kMinimalScenario;
  const struct {
    std::string text, key, accepted;
  } cases[] = {
      {base + "\n[charging]\nion_density = 0.0\n", "ion_density", "finite and > 0"},
      {base + "\n[charging]\nion_polarity = \"both\"\n", "ion_polarity", "\"negative\""},
      {base + "\n[charging]\ncontact_conductance = -1.0\n", "contact_conductance", "> 0"},
      {base + "\n[charging]\nfeild = true\n", "feild", "field"},
      {withSpeciesKeys("relative_permittivity = 0.5\n"), "relative_permittivity", ">= 1"},
      {withSpeciesKeys("charge_relaxation_time = 0.0\n"), "charge_relaxation_time", "> 0"},
      {withSpeciesKeys("work_function = nan\n"), "work_function", "finite"},
  };
  for (const auto& c : cases) {
    const std::string msg = scenarioErrorOf(c.text);
    EXPECT_NE(msg.find(c.key), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.accepted), std::string::npos) << msg;
  }
}
