// Scenario files: every class of bad input, round trip, shipped scenarios, overrides; the
// schema: laws by registered name, switching a law with --set, one source for
// the defaults, the generated key tables.
#include "electrodem/io/scenario.hpp"
#include "electrodem/io/schema.hpp"
#include "support/scenario_text.hpp"

#include "electrodem/packing/rsa_packing.hpp"
#include "electrodem/sim/run.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

using namespace electrodem;
using namespace electrodem::io;

namespace {

const std::string& kMinimal = test_support::kMinimalScenario;

std::string errorOf(const std::string& text, std::vector<std::string> overrides = {}) {
  return test_support::scenarioErrorOf(text, std::move(overrides));
}
using test_support::expectHas;

std::filesystem::path scenariosDir() {
  return std::filesystem::path(__FILE__).parent_path() / ".." / ".." / "scenarios";
}

} // namespace

TEST(Scenario, MinimalParsesWithPaperDefaults) {
  const Scenario s = parseScenario(kMinimal, "in.toml");
  EXPECT_EQ(s.name, "t");
  EXPECT_DOUBLE_EQ(s.duration, 0.01);
  EXPECT_DOUBLE_EQ(s.outputInterval, 0.01 / 7.0);
  ASSERT_EQ(s.species.size(), 1u);
  EXPECT_DOUBLE_EQ(s.species[0].kp0, 1e7);
  EXPECT_DOUBLE_EQ(s.model.gravity.g.x, -9.81);
  EXPECT_DOUBLE_EQ(s.implicitParams.control.dtMax, 2.5e-4);
  EXPECT_EQ(s.chargeRule, ChargeRule::PerUnitArea);
  EXPECT_DOUBLE_EQ(s.qbar, 100.0);
  EXPECT_FALSE(s.model.nearField.enabled);
}

TEST(Scenario, UnknownKeyIsAnError) {
  expectHas(errorOf(kMinimal + "\n[gravity]\ng = [0.0, 0.0, 0.0]\ngg = 1\n"),
            {"in.toml:16", "gravity.gg", "unknown key", "got 1"});
  expectHas(errorOf(kMinimal + "\n[bogus]\nx = 1\n"), {"in.toml:", "bogus", "unknown key"});
  // Nested: inside an array of tables, and inside an inline table.
  const std::string t = kMinimal + "colour = \"red\"\n";
  expectHas(errorOf(t), {"particles.inline[0].colour", "unknown key"});
}

TEST(Scenario, WrongTypeIsAnError) {
  expectHas(errorOf(kMinimal + "\n[integrator]\ntol = \"small\"\n"),
            {"in.toml:15", "integrator.tol", "wrong type", "'small'", "finite and > 0"});
  expectHas(errorOf(kMinimal + "\n[gravity]\ng = [1.0, 2.0]\n"), {"gravity.g", "3 numbers"});
  expectHas(errorOf(kMinimal + "\n[bond]\nenabled = 1\n"), {"bond.enabled", "wrong type"});
}

TEST(Scenario, MissingRequiredKeyIsAnError) {
  expectHas(errorOf("[scenario]\nduration = 1.0\n[[species]]\nname = \"a\"\n"),
            {"in.toml:1", "scenario.name", "missing required key"});
  std::string noRadius = kMinimal;
  noRadius.replace(noRadius.find("radius = 0.1\n"), 13, "");
  expectHas(errorOf(noRadius), {"particles.inline[0].radius", "missing required key"});
}

TEST(Scenario, OutOfRangeIsAnError) {
  expectHas(errorOf(kMinimal + "\n[integrator]\nphi = 1.5\n"),
            {"in.toml:15", "integrator.phi", "out of range", "got 1.5", "in [0, 1]"});
  std::string neg = kMinimal;
  neg.replace(neg.find("name = \"a\""), 10, "name = \"a\"\ndensity = -5.0");
  expectHas(errorOf(neg), {"in.toml:8", "species[0].density", "got -5.0", "> 0"});
  expectHas(errorOf(kMinimal + "\n[near_field]\ncutoff = 0\n"), {"near_field.cutoff", "all_pairs"});
}

TEST(Scenario, BadEnumStringIsAnError) {
  expectHas(errorOf(kMinimal + "\n[contact]\nfriction = \"sticky\"\n"),
            {"in.toml:15", "contact.friction", "unknown value", "'sticky'", "\"stick_slip\"",
             "\"cundall_strack\"", "\"none\""});
  std::string sp = kMinimal;
  sp.replace(sp.find("species = \"a\""), 13, "species = \"b\"");
  expectHas(errorOf(sp), {"particles.inline[0].species", "unknown species", "\"a\""});
}

TEST(Scenario, SyntaxErrorNamesTheLine) {
  expectHas(errorOf("[scenario]\nname = \"x\"\nduration = = 1\n"), {"in.toml:3", "syntax error"});
}

TEST(Scenario, CoreValidationIsTranslated) {
  // dt_max < dt0 is caught with the file, line and key.
  expectHas(errorOf(kMinimal + "\n[integrator]\ndt0 = 1e-3\n"),
            {"in.toml:14", "integrator", "dt_max", "got 0.00025", ">= dt_0"});
}

// The solver keys: read, echoed, and refused with the key and what is accepted.
TEST(Scenario, SolverKeysAreReadEchoedAndChecked) {
  const Scenario s = parseScenario(kMinimal + "\n[integrator]\nacceleration = \"anderson\"\n"
                                              "anderson_window = 6\nanderson_safeguard = false\n"
                                              "predictor = \"extrapolated\"\nstep_rule = \"pi\"\n"
                                              "pi_integral = 0.25\n",
                                   "in.toml");
  const ImplicitParams& ip = s.implicitParams;
  EXPECT_EQ(ip.acceleration, Acceleration::Anderson);
  EXPECT_EQ(ip.anderson.window, 6);
  EXPECT_FALSE(ip.anderson.safeguard);
  EXPECT_EQ(ip.predictor, Predictor::Extrapolated);
  EXPECT_EQ(ip.control.rule, StepRule::PI);
  EXPECT_EQ(ip.control.piIntegral, 0.25);
  const std::string once = resolvedToml(s);
  for (const char* line :
       {"acceleration = \"anderson\"", "anderson_window = 6", "anderson_safeguard = false",
        "predictor = \"extrapolated\"", "step_rule = \"pi\"", "pi_integral = 0.25"})
    EXPECT_NE(once.find(line), std::string::npos) << line << " not in\n" << once;
  EXPECT_EQ(resolvedToml(parseScenario(once, "r.toml")), once);
  expectHas(errorOf(kMinimal + "\n[integrator]\nacceleration = \"aitken\"\n"),
            {"in.toml", "acceleration", "aitken", "anderson"});
  expectHas(errorOf(kMinimal + "\n[integrator]\nanderson_window = 0\n"),
            {"in.toml", "anderson_window", "0"});
  expectHas(errorOf(kMinimal + "\n[integrator]\npredictor = \"taylor\"\n"),
            {"in.toml", "predictor", "taylor", "extrapolated"});
  expectHas(errorOf(kMinimal + "\n[integrator]\nstep_rule = \"pid\"\n"),
            {"in.toml", "step_rule", "pid", "paper"});
  expectHas(errorOf(kMinimal + "\n[integrator]\npi_proportional = -1\n"),
            {"in.toml", "pi_proportional", "-1"});
}

// The half-list keys: half contacts and a full near field by default, read, echoed,
// and refused when not booleans.
TEST(Scenario, HalfListKeysAreReadEchoedAndChecked) {
  const Scenario d = parseScenario(kMinimal, "in.toml");
  EXPECT_EQ(d.model.contactPairs, PairEvaluation::Half);
  EXPECT_EQ(d.model.nearFieldPairs, PairEvaluation::Full);
  const std::string defaults = resolvedToml(d);
  for (const char* line : {"half = true", "half_near_field = false"})
    EXPECT_NE(defaults.find(line), std::string::npos) << line << " not in\n" << defaults;
  const Scenario s =
      parseScenario(kMinimal + "\n[neighbors]\nhalf = false\nhalf_near_field = true\n", "in.toml");
  EXPECT_EQ(s.model.contactPairs, PairEvaluation::Full);
  EXPECT_EQ(s.model.nearFieldPairs, PairEvaluation::Half);
  const std::string once = resolvedToml(s);
  for (const char* line : {"half = false", "half_near_field = true"})
    EXPECT_NE(once.find(line), std::string::npos) << line << " not in\n" << once;
  EXPECT_EQ(resolvedToml(parseScenario(once, "r.toml")), once);
  EXPECT_EQ(build(s).model.contactPairs, PairEvaluation::Full);
  expectHas(errorOf(kMinimal + "\n[neighbors]\nhalf = 1\n"),
            {"in.toml", "half", "expected a boolean", "true or false"});
  expectHas(errorOf(kMinimal + "\n[neighbors]\nhalf_near_field = \"yes\"\n"),
            {"in.toml", "half_near_field", "true or false"});
}

TEST(Scenario, ResolvedTomlRoundTrips) {
  for (const auto& entry : std::filesystem::directory_iterator(scenariosDir())) {
    if (entry.path().extension() != ".toml") continue; // a mesh wall's STL file
    SCOPED_TRACE(entry.path().string());
    const Scenario s = loadScenario(entry.path().string());
    const std::string once = resolvedToml(s);
    const Scenario again = parseScenario(once, "resolved.toml");
    EXPECT_EQ(resolvedToml(again), once);
  }
  const Scenario m = parseScenario(kMinimal + "\n[near_field]\ncutoff = \"all_pairs\"\n"
                                              "[integrator]\ngrowth_cap = 2.0\n"
                                              "[[walls]]\nnormal = [1.0, 1.0, 0.3]\n"
                                              "species = \"a\"\n",
                                   "in.toml");
  const std::string once = resolvedToml(m);
  EXPECT_EQ(resolvedToml(parseScenario(once, "r.toml")), once);
  EXPECT_TRUE(parseScenario(once, "r.toml").model.nearField.allPairs());
}

TEST(Scenario, EveryShippedScenarioParsesAndBuilds) {
  const std::vector<std::string> expected{"example1_no_field_no_ionization.toml",
                                          "example2_field.toml",
                                          "example3_ionization.toml",
                                          "example4_field_ionization.toml",
                                          "example4_monodisperse.toml",
                                          "quickstart.toml"};
  for (const std::string& f : expected) {
    SCOPED_TRACE(f);
    const auto path = scenariosDir() / f;
    ASSERT_TRUE(std::filesystem::exists(path));
    const Scenario s = loadScenario(path.string());
    const BuiltScenario b = build(s);
    EXPECT_GT(b.particles.size(), 0u);
    EXPECT_EQ(b.model.walls.size(), 1u);
    EXPECT_EQ(b.name + ".toml", f);
    EXPECT_NE(b.makeIntegrator(), nullptr);
  }
}

TEST(Scenario, Example4MatchesTheApp) {
  const Scenario s = loadScenario((scenariosDir() / "example4_field_ionization.toml").string());
  EXPECT_TRUE(s.model.nearField.enabled);
  EXPECT_EQ(s.model.nearField.basis, NearFieldBasis::Mass);
  EXPECT_DOUBLE_EQ(s.model.nearField.cutoff, 0.5);
  EXPECT_DOUBLE_EQ(s.model.nearField.taper, 0.1);
  EXPECT_DOUBLE_EQ(s.implicitParams.control.maxRestartFactor, 0.9);
  EXPECT_DOUBLE_EQ(s.model.lorentz.electric.x, -100.0);
  EXPECT_EQ(s.model.lorentz.electricRegion.kind, FieldRegion::Kind::HalfSpace);
  EXPECT_DOUBLE_EQ(s.model.lorentz.electricRegion.offset, 2.0);
  ASSERT_EQ(s.rsa.size(), 1u);
  EXPECT_EQ(s.rsa[0].members[0].count + s.rsa[0].members[1].count, 2000u);
}

TEST(Scenario, QuickstartRunsAFewSteps) {
  const Scenario s = loadScenario((scenariosDir() / "quickstart.toml").string());
  BuiltScenario b = build(s);
  System sys(std::move(b.particles), b.species, b.model, b.neighbors);
  auto integ = b.makeIntegrator();
  EXPECT_GT(advanceTo(sys, *integ, 0.001), 0u);
  EXPECT_DOUBLE_EQ(sys.time(), 0.001);
}

TEST(Scenario, OverrideAppliesAndIsValidated) {
  const std::vector<std::string> ok{"integrator.phi=0.75", "contact.friction=none",
                                    "species[0].density=3000", "near_field.cutoff=\"all_pairs\""};
  const Scenario s = parseScenario(kMinimal, "in.toml", ok);
  EXPECT_DOUBLE_EQ(s.implicitParams.phi, 0.75);
  EXPECT_EQ(s.model.friction.index(), 2u);
  EXPECT_DOUBLE_EQ(s.species[0].density, 3000.0);
  EXPECT_TRUE(s.model.nearField.allPairs());
  // Checked like the file: range, enum, unknown key, and the message names --set.
  expectHas(errorOf(kMinimal, {"integrator.phi=2"}), {"--set", "integrator.phi", "in [0, 1]"});
  expectHas(errorOf(kMinimal, {"contact.friction=sticky"}), {"--set", "unknown value"});
  expectHas(errorOf(kMinimal, {"integrator.bogus=1"}),
            {"--set", "integrator.bogus", "unknown key"});
  expectHas(errorOf(kMinimal, {"species[3].density=1"}), {"--set", "out of range"});
  expectHas(errorOf(kMinimal, {"noequals"}), {"--set", "key.path=value"});
  expectHas(errorOf(kMinimal, {"integrator.phi=\"half\""}), {"--set", "wrong type"});
  // Index forms, and a single-entry array of tables addressed without an index.
  const std::vector<std::string> forms{"species.0.kp0=2e7", "particles.inline.radius=0.2",
                                       "drag.model=none"};
  const Scenario f = parseScenario(kMinimal, "in.toml", forms);
  EXPECT_DOUBLE_EQ(f.species[0].kp0, 2e7);
  EXPECT_DOUBLE_EQ(f.inlineParticles[0].radius, 0.2);
  EXPECT_EQ(f.model.drag.model, DragModel::None);
}

// One key set twice, in one spelling or in two (and a single-entry array of tables with and
// without its index), is refused naming both overrides: the later one won silently.
TEST(Scenario, AKeySetTwiceIsRefused) {
  for (const std::vector<std::string>& twice :
       {std::vector<std::string>{"integrator.phi=0.6", "integrator.phi=0.7"},
        {"species[0].density=1000", "species.0.density=3000"},
        {"species.density=1000", "species[00].density=3000"},
        {"particles.inline.radius=0.2", "particles.inline[0].radius=0.3"}}) {
    const std::string first = "--set " + twice[1] + ": ";
    const std::string second = " is set twice (also by --set " + twice[0] + ")";
    expectHas(errorOf(kMinimal, twice), {first.c_str(), second.c_str()});
  }
  // Different keys, and one key once, are fine.
  const Scenario s = parseScenario(
      kMinimal, "in.toml", std::vector<std::string>{"integrator.phi=0.6", "species[0].kp0=2e7"});
  EXPECT_DOUBLE_EQ(s.implicitParams.phi, 0.6);
}

TEST(Scenario, RsaBudgetExhaustedIsReported) {
  const std::string t = R"(
[scenario]
name = "full"
[[species]]
name = "a"
[[particles.rsa]]
region = "box"
lo = [0.0, 0.0, 0.0]
hi = [1.0, 1.0, 1.0]
max_attempts = 50
members = [{ species = "a", count = 2000, radius = 0.1 }]
)";
  const Scenario s = parseScenario(t, "full.toml");
  try {
    build(s);
    ADD_FAILURE() << "packing 2000 spheres of R 0.1 in a unit box cannot succeed";
  } catch (const ScenarioError& e) {
    expectHas(e.what(), {"full.toml:6", "particles.rsa[0]"});
  }
}

TEST(Scenario, CsvParticles) {
  const auto dir = std::filesystem::temp_directory_path() / "electrodem_test_scenario_csv";
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir / "p.csv");
    f << "# comment\nx,y,z,radius,species,vx\n0,0,0,0.1,a,-1\n1,0,0,0.2,a,0\n";
  }
  const std::string t = R"(
[scenario]
name = "csv"
[[species]]
name = "a"
[particles]
csv = "p.csv"
)";
  const Scenario s = parseScenario(t, (dir / "s.toml").string());
  const BuiltScenario b = build(s);
  // The resolved copy names the CSV by its absolute path: it builds from anywhere.
  const std::string resolved = resolvedToml(s);
  EXPECT_EQ(resolvedToml(parseScenario(resolved, "elsewhere.toml")), resolved);
  EXPECT_EQ(build(parseScenario(resolved, "elsewhere.toml")).particles.size(), 2u);
  ASSERT_EQ(b.particles.size(), 2u);
  EXPECT_DOUBLE_EQ(b.particles.velocity(0).x, -1.0);
  EXPECT_DOUBLE_EQ(b.particles.radius(1), 0.2);
  {
    std::ofstream f(dir / "p.csv");
    f << "x,y,z,radius,species\n0,0,0,abc,a\n";
  }
  try {
    build(s);
    ADD_FAILURE() << "bad CSV cell accepted";
  } catch (const ScenarioError& e) {
    expectHas(e.what(), {"p.csv:2", "radius", "abc"});
  }
  std::filesystem::remove_all(dir);
}

TEST(Scenario, Example4BuildsThePaperSetup) {
  const Scenario s = loadScenario((scenariosDir() / "example4_field_ionization.toml").string());
  const BuiltScenario b = build(s);
  ASSERT_EQ(b.particles.size(), 2000u);
  std::size_t large = 0;
  for (std::size_t i = 0; i < b.particles.size(); ++i) {
    const double r = b.particles.radius(i);
    if (b.particles.species(i) == 1) ++large;
    EXPECT_NEAR(b.particles.charge(i), 100.0 * 4.0 * std::numbers::pi * r * r, 1e-12);
    EXPECT_EQ(b.particles.velocity(i), (Vec3{-1.0, 0.0, 0.0}));
  }
  EXPECT_EQ(large, 100u);
  // The paper's packing (rsaPack places the largest first), seed 1.
  std::vector<double> radii(1900, 0.05);
  radii.insert(radii.end(), 100, 0.2);
  const RsaResult pack =
      rsaPack(radii, PackingRegion::cylinderX({3.5, 0.0, 0.0}, 1.0, 8.0), {1, 100000});
  for (std::size_t i = 0; i < radii.size(); ++i)
    ASSERT_EQ(b.particles.position(i), pack.centres[i]);
  EXPECT_EQ(b.model.walls[0].species, 2u);
  EXPECT_DOUBLE_EQ(b.model.walls[0].plane.point.x, -2.0);
}

TEST(Scenario, KeysOfAnotherOptionAreUnknown) {
  expectHas(errorOf(kMinimal + "\n[electric]\nx0 = 2.0\n"),
            {"in.toml:15", "electric.x0", "unknown key"});
  expectHas(errorOf(kMinimal + "\n[integrator]\nscheme = \"verlet\"\ndt = 1e-5\nphi = 0.5\n"),
            {"integrator.phi", "unknown key"});
  expectHas(errorOf(kMinimal + "[[species]]\nname = \"a\"\n"), {"species[1].name", "duplicate"});
}

TEST(Scenario, ExamplesSwitchFieldAndNearFieldAsThePaper) {
  struct Case {
    const char* file;
    bool field, nearField;
    std::size_t binder, functionalizing;
  };
  for (const Case& c : {Case{"example1_no_field_no_ionization.toml", false, false, 1900, 100},
                        Case{"example2_field.toml", true, false, 1900, 100},
                        Case{"example3_ionization.toml", false, true, 1900, 100},
                        Case{"example4_field_ionization.toml", true, true, 1900, 100},
                        Case{"example4_monodisperse.toml", true, true, 2000, 0}}) {
    SCOPED_TRACE(c.file);
    const Scenario s = loadScenario((scenariosDir() / c.file).string());
    EXPECT_EQ(s.model.lorentz.active(), c.field);
    EXPECT_EQ(s.model.nearField.enabled, c.nearField);
    std::size_t binder = 0, func = 0;
    for (const RsaMember& m : s.rsa.at(0).members)
      (m.species == "binder" ? binder : func) += m.count;
    EXPECT_EQ(binder, c.binder);
    EXPECT_EQ(func, c.functionalizing);
    EXPECT_DOUBLE_EQ(s.implicitParams.control.maxRestartFactor, 0.9);
    EXPECT_DOUBLE_EQ(s.duration, 1.0);
  }
}

// Two sources filling the same space, or a particle through a wall, is a mistake the run
// must not start with: the error names both sources (or the wall's line) and the way out.
TEST(Scenario, InitialOverlapsAreRejectedUnlessAllowed) {
  const std::string pair = kMinimal + R"(
[[particles.inline]]
position = [0.15, 0.0, 0.0]
radius = 0.1
species = "a"
)";
  const Scenario s = parseScenario(pair, "in.toml");
  try {
    build(s);
    ADD_FAILURE() << "overlapping inline particles accepted";
  } catch (const ScenarioError& e) {
    expectHas(e.what(), {"in.toml", "particles.inline[0]", "particles.inline[1]", "overlap by",
                         "allow_overlap"});
  }
  EXPECT_EQ(
      build(parseScenario(pair, "in.toml", {{"particles.allow_overlap=true"}})).particles.size(),
      2u);
  // Exactly touching (d = R_i + R_j) is not an overlap.
  EXPECT_EQ(build(parseScenario(pair, "in.toml", {{"particles.inline.1.position=[0.2, 0, 0]"}}))
                .particles.size(),
            2u);

  const std::string wall = kMinimal + R"(
[[walls]]
point = [-0.05, 0.0, 0.0]
normal = [1.0, 0.0, 0.0]
species = "a"
)";
  try {
    build(parseScenario(wall, "in.toml"));
    ADD_FAILURE() << "a particle overlapping the wall accepted";
  } catch (const ScenarioError& e) {
    expectHas(e.what(), {"in.toml:14", "walls[0]", "overlaps the wall", "allow_overlap"});
  }
  try {
    build(parseScenario(wall, "in.toml", {{"walls.point=[1, 0, 0]"}}));
    ADD_FAILURE() << "a particle behind the wall accepted";
  } catch (const ScenarioError& e) {
    expectHas(e.what(), {"behind the wall"});
  }
}

// [[species_pairs]] replaces the combination rule for one pair, in either order; keys it does
// not give keep the combined value; the override survives the resolved round trip.
TEST(Scenario, SpeciesPairOverride) {
  const std::string t = kMinimal + R"(
[[species]]
name = "b"
mu_s = 0.6

[[species_pairs]]
between = ["b", "a"]
mu_s = 0.1
damping = 0.0
)";
  const Scenario s = parseScenario(t, "in.toml");
  const BuiltScenario b = build(s);
  EXPECT_DOUBLE_EQ(b.species.pair(0, 1).muS, 0.1);
  EXPECT_DOUBLE_EQ(b.species.pair(1, 0).muS, 0.1);
  EXPECT_DOUBLE_EQ(b.species.pair(0, 1).damping, 0.0);
  EXPECT_DOUBLE_EQ(b.species.pair(0, 1).muD, 0.3); // combined: mean of the defaults
  EXPECT_DOUBLE_EQ(b.species.pair(1, 1).muS, 0.6); // other pairs keep the rule
  EXPECT_DOUBLE_EQ(b.species.pair(0, 0).muS, 0.4);
  const std::string resolved = resolvedToml(s);
  EXPECT_EQ(resolvedToml(parseScenario(resolved, "r.toml")), resolved);

  expectHas(errorOf(t, {{"species_pairs.between=[\"a\", \"c\"]"}}), {"between", "unknown species"});
  expectHas(errorOf(t, {{"species_pairs.mu_s=-1"}}), {"species_pairs", "mu_s", "out of range"});
  expectHas(errorOf(t, {{"species_pairs.between=\"a\""}}), {"between", "two [[species]] names"});
  expectHas(errorOf(t, {{"species_pairs.friction=1"}}), {"friction"});
  expectHas(errorOf(t + "[[species_pairs]]\nbetween = [\"a\", \"b\"]\n"), {"pair given twice"});
}

// [domain] on_exit and periodic: defaults, echo and round-trip, the errors.
TEST(Scenario, DomainOnExitAndPeriodic) {
  const std::string box = kMinimal + "\n[domain]\nlo = [-1, -1, -1]\nhi = [1, 1, 1]\n";
  const Scenario plain = parseScenario(box, "in.toml");
  ASSERT_TRUE(plain.domain);
  EXPECT_EQ(plain.domain->onExit, OnExit::Error);
  EXPECT_FALSE(plain.domain->anyPeriodic());
  EXPECT_NE(resolvedToml(plain).find("on_exit = \"error\"\nperiodic = []\n"), std::string::npos)
      << resolvedToml(plain);

  const Scenario s =
      parseScenario(box + "on_exit = \"remove\"\nperiodic = [\"z\", \"y\"]\n", "in.toml");
  ASSERT_TRUE(s.domain);
  EXPECT_EQ(s.domain->onExit, OnExit::Remove);
  EXPECT_EQ(s.domain->periodic, (std::array<bool, 3>{false, true, true}));
  const std::string once = resolvedToml(s);
  EXPECT_NE(once.find("on_exit = \"remove\"\nperiodic = [\"y\", \"z\"]\n"), std::string::npos)
      << once;
  const Scenario again = parseScenario(once, "resolved.toml");
  EXPECT_EQ(again.domain->periodic, s.domain->periodic);
  EXPECT_EQ(resolvedToml(again), once);
  // Periodic axes are exempt from the box test: a centre beyond hi.z is inside.
  EXPECT_TRUE(s.domain->contains({0.0, 0.0, 5.0}));
  EXPECT_FALSE(s.domain->contains({5.0, 0.0, 0.0}));
  // From the command line too.
  const Scenario set =
      parseScenario(box, "in.toml", std::vector<std::string>{"domain.periodic=[\"x\"]"});
  EXPECT_EQ(set.domain->periodic, (std::array<bool, 3>{true, false, false}));

  expectHas(errorOf(box + "on_exit = \"wrap\"\n"),
            {"in.toml:", "domain.on_exit", "unknown value", "got 'wrap'", "\"error\", \"remove\""});
  expectHas(errorOf(box + "on_exit = 1\n"), {"domain.on_exit", "wrong type"});
  expectHas(errorOf(box + "periodic = [\"y\", \"w\"]\n"),
            {"in.toml:", "domain.periodic[1]", "unknown axis", "got 'w'",
             "accepted: an array of distinct axes from \"x\", \"y\", \"z\""});
  expectHas(errorOf(box + "periodic = [\"y\", \"y\"]\n"),
            {"domain.periodic[1]", "axis given twice", "got 'y'"});
  expectHas(errorOf(box + "periodic = \"y\"\n"),
            {"domain.periodic", "wrong type (expected an array of axis names)", "got 'y'"});
  expectHas(errorOf(box + "periodic = [1]\n"), {"domain.periodic[0]", "wrong type", "got 1"});
  // Only in a [domain], which needs lo and hi.
  expectHas(errorOf(kMinimal + "\n[domain]\nperiodic = [\"y\"]\n"),
            {"domain.lo", "missing required key"});
  expectHas(errorOf(kMinimal, {"domain.periodic=[\"y\"]"}), {"domain.lo", "missing required key"});
  // A wall cannot cut a periodic axis: a normal with a component along it is refused.
  const std::string wall =
      "\n[[walls]]\nspecies = \"a\"\npoint = [-0.5, 0, 0]\nnormal = [1, 1, 0]\n";
  expectHas(errorOf(box + "periodic = [\"y\"]\n" + wall),
            {"in.toml:", "walls[0].normal", "a wall cannot cut the periodic axis y",
             "got [ 1, 1, 0 ]", "accepted: a normal with no y"});
  expectHas(errorOf(box + "periodic = [\"x\"]\n[[walls]]\nspecies = \"a\"\n"),
            {"walls[0].normal", "periodic axis x", "the default"});
  // Along the other axes a wall is fine.
  EXPECT_NO_THROW(parseScenario(box + "periodic = [\"z\"]\n" + wall, "in.toml"));
}

// [domain]: optional, both corners required, hi > lo, round-trips, and a particle starting
// outside it is bad input naming its source.
TEST(Scenario, DomainBox) {
  EXPECT_FALSE(parseScenario(kMinimal, "in.toml").domain); // default: none
  const std::string withDomain = kMinimal + "\n[domain]\nlo = [-1, -2, -3]\nhi = [1.5, 2, 3]\n";
  const Scenario s = parseScenario(withDomain, "in.toml");
  ASSERT_TRUE(s.domain);
  EXPECT_EQ(s.domain->lo.y, -2.0);
  EXPECT_EQ(s.domain->hi.x, 1.5);
  const std::string once = resolvedToml(s);
  EXPECT_NE(once.find("[domain]\nlo = [-1.0, -2.0, -3.0]\nhi = [1.5, 2.0, 3.0]"), std::string::npos)
      << once;
  const Scenario again = parseScenario(once, "resolved.toml");
  ASSERT_TRUE(again.domain);
  EXPECT_EQ(again.domain->lo.z, -3.0);
  EXPECT_EQ(resolvedToml(again), once);
  EXPECT_EQ(resolvedToml(parseScenario(kMinimal, "in.toml")).find("[domain]"), std::string::npos);
  ASSERT_TRUE(build(s).domain);

  expectHas(errorOf(kMinimal + "\n[domain]\nlo = [-1, -1, -1]\n"),
            {"in.toml:", "domain.hi", "missing required key", "accepted"});
  expectHas(
      errorOf(kMinimal + "\n[domain]\nlo = [-1, -1, -1]\nhi = [1, -1, 1]\n"),
      {"in.toml:", "domain.hi", "value out of range", "got [ 1, -1, 1 ]", "each component > lo's"});
  expectHas(errorOf(kMinimal + "\n[domain]\nlo = [-1, -1, -1]\nhi = [1, 1]\n"),
            {"domain.hi", "wrong length"});
  expectHas(errorOf(kMinimal + "\n[domain]\nlo = [-1, -1, -1]\nhi = [1, 1, 1]\nmax = 3\n"),
            {"domain.max", "unknown key"});
  expectHas(errorOf(kMinimal, {"domain.lo=[0, 0, 0]"}), {"domain.hi", "missing required key"});
  // Set from the command line like any other key.
  const Scenario set =
      parseScenario(kMinimal, "in.toml",
                    std::vector<std::string>{"domain.lo=[-1, -1, -1]", "domain.hi=[1, 1, 1]"});
  ASSERT_TRUE(set.domain);
  EXPECT_EQ(set.domain->hi.z, 1.0);

  // The particle at the origin starts outside [0.5, 1]^3.
  const Scenario outside =
      parseScenario(kMinimal + "\n[domain]\nlo = [0.5, 0.5, 0.5]\nhi = [1, 1, 1]\n", "in.toml");
  try {
    build(outside);
    FAIL() << "no ScenarioError";
  } catch (const ScenarioError& e) {
    expectHas(e.what(), {"in.toml:", "domain: particles.inline[0]", "outside the domain"});
  }
}

// ------------------------------------------------------------------ the schema

namespace {

const std::string kImplicit = kMinimal + R"(
[integrator]
scheme = "implicit"
phi = 0.7
dt0 = 1e-6
)";

} // namespace

TEST(ScenarioSchema, LawsAreChosenByName) {
  const Scenario s = parseScenario(kMinimal + "[contact]\nnormal = \"hooke\"\nfriction = "
                                              "\"mindlin\"\nmindlin_damping = 0.25\n",
                                   "in.toml");
  EXPECT_TRUE(std::holds_alternative<HookeLaw>(s.model.normal));
  ASSERT_TRUE(std::holds_alternative<MindlinFriction>(s.model.friction));
  EXPECT_EQ(std::get<MindlinFriction>(s.model.friction).dampingRatio, 0.25);
  const std::string echo = resolvedToml(s);
  expectHas(echo, {"normal = \"hooke\"", "friction = \"mindlin\"", "mindlin_damping = 0.25"});
  // An unknown name lists every registered one.
  expectHas(errorOf(kMinimal + "[contact]\nnormal = \"linear\"\n"),
            {"in.toml:", "contact.normal: unknown value", "got 'linear'",
             "accepted: one of \"zohdi_power\", \"hertz\", \"hooke\""});
}

TEST(ScenarioSchema, RollingResistanceIsRegisteredByName) {
  // The recipe of ARCHITECTURE.md shown by the rolling law: its
  // registration block in src/io/laws.cpp is all the reader, echo, --set and docs need.
  const std::vector<std::string> sets{"contact.rolling=\"cdt\"", "contact.rolling_omega_reg=0.5",
                                      "species[0].mu_r=0.2"};
  const Scenario s = parseScenario(kMinimal, "in.toml", sets);
  ASSERT_TRUE(std::holds_alternative<ConstantDirectionalTorque>(s.model.rolling));
  EXPECT_EQ(std::get<ConstantDirectionalTorque>(s.model.rolling).omegaReg, 0.5);
  EXPECT_EQ(s.species[0].muR, 0.2);
  const BuiltScenario b = build(s);
  EXPECT_EQ(b.species.pair(0, 0).muR, 0.2);
  expectHas(resolvedToml(s), {"rolling = \"cdt\"", "rolling_omega_reg = 0.5", "mu_r = 0.2"});
  // Off by default, and its key is refused without the law.
  EXPECT_TRUE(std::holds_alternative<NoRolling>(parseScenario(kMinimal, "in.toml").model.rolling));
  expectHas(
      errorOf(kMinimal + "[contact]\nrolling_omega_reg = 0.5\n"),
      {"contact.rolling_omega_reg: unknown key", "applies only when contact.rolling = \"cdt\""});
}

TEST(ScenarioSchema, AKeyOfAnotherChoiceNamesTheChoiceItBelongsTo) {
  expectHas(errorOf(kMinimal + "[contact]\nfriction = \"none\"\nmindlin_damping = 0.5\n"),
            {"in.toml:", "contact.mindlin_damping: unknown key", "got 0.5",
             "applies only when contact.friction = \"mindlin\""});
  // A key set by --set for a choice not made is an error too, naming the override.
  expectHas(errorOf(kImplicit, {"integrator.scheme=verlet", "integrator.phi=0.3"}),
            {"--set integrator.phi=0.3", "integrator.phi: unknown key",
             "applies only when integrator.scheme = \"implicit\"", "the keys are \"dt\""});
}

TEST(ScenarioSchema, SwitchingALawWithSetDropsTheFormerKeysWithAWarning) {
  const Scenario s =
      parseScenario(kImplicit, "in.toml", std::vector<std::string>{"integrator.scheme=verlet"});
  EXPECT_FALSE(s.implicit);
  EXPECT_EQ(s.verletDt, Scenario{}.verletDt); // the default: no dt in the file
  ASSERT_EQ(s.warnings.size(), 1u);
  expectHas(s.warnings[0],
            {"--set integrator.scheme=verlet", "integrator.scheme = \"verlet\"",
             "drops integrator.phi, integrator.dt0",
             "(keys of \"implicit\" in the file, which do not apply to \"verlet\")"});
  // The echo holds the new choice's keys only, and parses back without a warning.
  const std::string echo = resolvedToml(s);
  EXPECT_EQ(echo.find("phi ="), std::string::npos) << echo;
  const Scenario again = parseScenario(echo, "resolved.toml");
  EXPECT_TRUE(again.warnings.empty());
  EXPECT_EQ(resolvedToml(again), echo);

  // Back and forth: the file's verlet dt is dropped when --set chooses implicit again.
  const Scenario v =
      parseScenario(kMinimal + "[integrator]\nscheme = \"verlet\"\ndt = 2e-5\n", "in.toml",
                    std::vector<std::string>{"integrator.scheme=implicit", "integrator.phi=0.6"});
  EXPECT_TRUE(v.implicit);
  EXPECT_EQ(v.implicitParams.phi, 0.6);
  ASSERT_EQ(v.warnings.size(), 1u);
  expectHas(v.warnings[0], {"drops integrator.dt"});

  // A friction law and a field region likewise.
  const Scenario f =
      parseScenario(kMinimal + "[contact]\nfriction = \"mindlin\"\nmindlin_damping = 0.5\n",
                    "in.toml", std::vector<std::string>{"contact.friction=none"});
  EXPECT_TRUE(std::holds_alternative<NoFriction>(f.model.friction));
  ASSERT_EQ(f.warnings.size(), 1u);
  expectHas(f.warnings[0], {"drops contact.mindlin_damping"});
  const Scenario e =
      parseScenario(kMinimal + "[electric]\nregion = \"below_x\"\nx0 = 2.0\n", "in.toml",
                    std::vector<std::string>{"electric.region=everywhere"});
  EXPECT_EQ(e.model.lorentz.electricRegion.kind, FieldRegion::Kind::Everywhere);
  ASSERT_EQ(e.warnings.size(), 1u);
  // Switching to an option with required keys still asks for them.
  expectHas(
      errorOf(kMinimal + "[electric]\nregion = \"below_x\"\nx0 = 2.0\n", {"electric.region=box"}),
      {"electric.lo: missing required key"});
  // Nothing switched: no warning.
  EXPECT_TRUE(parseScenario(kImplicit, "in.toml").warnings.empty());
}

// One source for the defaults: a scenario that leaves a key out gets the library's C++
// default member initialiser.
TEST(ScenarioSchema, DefaultsAreTheLibrarysDefaults) {
  const Scenario s = parseScenario(kMinimal, "in.toml");
  const ForceModel m;
  EXPECT_EQ(s.model.nearField.cutoff, NearFieldLaw{}.cutoff);
  EXPECT_EQ(s.model.nearField.taper, NearFieldLaw{}.taper);
  EXPECT_EQ(s.model.nearField.enabled, NearFieldLaw{}.enabled);
  EXPECT_EQ(s.model.gravity.g, GravityLaw{}.g);
  EXPECT_EQ(s.model.gravity.g, (Vec3{-9.81, 0.0, 0.0}));
  EXPECT_EQ(s.model.nearField.cutoff, 0.5);
  EXPECT_EQ(s.model.nearField.taper, 0.1);
  EXPECT_EQ(s.model.lorentz.electric, m.lorentz.electric);
  EXPECT_EQ(s.model.drag.rhoGas, m.drag.rhoGas);
  EXPECT_EQ(s.model.bond.epsCrit, m.bond.epsCrit);
  EXPECT_EQ(s.model.thermal.thetaStar, m.thermal.thetaStar);
  EXPECT_EQ(s.model.normal.index(), m.normal.index());
  EXPECT_EQ(s.model.friction.index(), m.friction.index());
  EXPECT_EQ(s.model.contactPairs, m.contactPairs);
  EXPECT_EQ(s.model.nearFieldPairs, m.nearFieldPairs);
  const ImplicitParams ip;
  EXPECT_EQ(s.implicitParams.ordering, ip.ordering);
  EXPECT_EQ(s.implicitParams.control.dtInitial, ip.control.dtInitial);
  EXPECT_EQ(s.implicitParams.control.maxRestartFactor, ip.control.maxRestartFactor);
  const Species sp;
  EXPECT_EQ(s.species[0].density, sp.density);
  EXPECT_EQ(s.species[0].restitution, sp.restitution);
  EXPECT_EQ(s.neighbors.skin, NeighborSettings{}.skin);
  EXPECT_EQ(s.neighbors.method, NeighborSettings{}.method);
}

TEST(ScenarioSchema, TheDocumentationComesFromTheSchema) {
  const std::vector<SectionDoc> sections = scenarioSchema();
  const SectionDoc* contact = nullptr;
  for (const SectionDoc& s : sections)
    if (s.header == "[contact]") contact = &s;
  ASSERT_NE(contact, nullptr);
  bool mindlin = false;
  for (const KeyDoc& k : contact->keys)
    if (k.key == "mindlin_damping") {
      mindlin = true;
      EXPECT_EQ(k.when, "friction = \"mindlin\"");
      EXPECT_EQ(k.defaultValue, "1.0"); // MindlinFriction{}.dampingRatio
    }
  EXPECT_TRUE(mindlin);
  // A block between markers is regenerated; the prose around it is kept.
  const std::string doc = "intro\n<!-- schema: [gravity] -->\nstale\n<!-- end schema -->\nafter\n";
  const std::string fresh = withGeneratedKeyTables(doc);
  expectHas(fresh, {"intro\n<!-- schema: [gravity] -->\n| key |", "| `g` |", "[-9.81, 0.0, 0.0]",
                    "<!-- end schema -->\nafter\n"});
  EXPECT_EQ(fresh.find("stale"), std::string::npos);
  EXPECT_EQ(withGeneratedKeyTables(fresh), fresh);
  EXPECT_THROW(withGeneratedKeyTables("<!-- schema: [nope] -->\n<!-- end schema -->\n"),
               InvalidArgument);
  EXPECT_THROW(withGeneratedKeyTables("<!-- schema: [gravity] -->\n"), InvalidArgument);
}

// [analysis]: the deposit grid and substrate, the conductivity's options; a species'
// conductivity. Echoed always, read back the same; bad values name the key.
TEST(Scenario, AnalysisSection) {
  const std::string wall =
      kMinimal + "\n[[walls]]\npoint = [0, 0, -1]\nnormal = [0, 0, 1]\nspecies = \"a\"\n";
  const Scenario d = parseScenario(kMinimal, "in.toml");
  EXPECT_FALSE(d.analysis.conductivity);
  EXPECT_EQ(d.species[0].conductivity, 1.0);
  EXPECT_EQ(d.analysis.conductivityOptions.cgTolerance, 1e-10);
  EXPECT_TRUE(std::isinf(d.analysis.conductivityOptions.electrodeConductivity));
  expectHas(resolvedToml(d),
            {"conductivity = 1.0", "[analysis]\ncell_size = 0.0",
             "electrodes = \"substrate_to_top\"\ntop_depth = 0.0", "electrode_conductivity = inf"});
  const Scenario s =
      parseScenario(wall + "\n[analysis]\ncell_size = 0.01\nconductivity = true\n"
                           "conductivity_axis = \"z\"\nelectrodes = \"box\"\n"
                           "box_lo = [-1, -1, 0]\nbox_hi = [1, 1, 2]\ncg_tolerance = 1e-8\n"
                           "cg_max_iterations = 50\nelectrode_conductivity = 3.0\n",
                    "in.toml", std::vector<std::string>{"species[0].conductivity=5"});
  EXPECT_EQ(s.species[0].conductivity, 5.0);
  EXPECT_TRUE(s.analysis.conductivity);
  const ConductivityOptions o = conductivityOptions(s.analysis);
  EXPECT_EQ(o.electrodes, ElectrodeLayout::Box);
  EXPECT_EQ(o.axis, ConductivityAxis::Z);
  EXPECT_EQ(o.boxHi.z, 2.0);
  EXPECT_EQ(o.cellSize, 0.01);
  EXPECT_EQ(o.cgMaxIterations, 50u);
  EXPECT_EQ(o.electrodeConductivity, 3.0);
  const std::string once = resolvedToml(s);
  EXPECT_EQ(resolvedToml(parseScenario(once, "resolved.toml")), once);
  EXPECT_EQ(build(s).species[0].conductivity, 5.0);

  expectHas(errorOf(kMinimal + "\n[analysis]\nsubstrate_wall = 1\n"),
            {"analysis.substrate_wall", "no such wall", "there are none"});
  expectHas(errorOf(wall + "\n[analysis]\nconductivity = true\nconductivity_axis = \"x\"\n"),
            {"analysis.conductivity_axis", "not along the substrate's normal"});
  expectHas(errorOf(kMinimal + "\n[analysis]\nconductivity = true\n"),
            {"analysis.conductivity", "no substrate wall"});
  expectHas(errorOf(kMinimal + "\n[analysis]\nelectrodes = \"box\"\nbox_lo = [0, 0, 0]\n"
                               "box_hi = [1, 1, 0]\n"),
            {"analysis.box_hi", "each component > box_lo's"});
  expectHas(errorOf(kMinimal + "\n[analysis]\nbox_lo = [0, 0, 0]\n"),
            {"analysis.box_lo", "electrodes = \"box\""});
  expectHas(errorOf(kMinimal, {"species[0].conductivity=0"}),
            {"species[0].conductivity", "finite and > 0"});
  expectHas(errorOf(kMinimal + "\n[analysis]\ncg_tolerance = 0\n"), {"analysis.cg_tolerance"});
}

// ------------------------------------------------------------ [[feed]]

namespace {

const std::string kFeed = R"(
[scenario]
name = "f"
duration = 0.01

[[species]]
name = "a"
density = 1000.0

[[feed]]
exit = "rectangle"
size = [0.2, 0.1]
speed = 1.0
speed_spread = 0.5
cone_angle = 30.0
stop = 0.5
path = "polyline"
points = [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 1.0]]
speeds = [2.0, 0.5]
members = [
  { species = "a", radius = 0.01, count_rate = 100.0 },
  { species = "a", radius = 0.02, mass_rate = 0.5, sign = -1 },
]
)";

} // namespace

TEST(ScenarioFeed, ReadsEchoesAndBuilds) {
  const Scenario s = parseScenario(kFeed, "f.toml"); // a feed alone is a particle source
  ASSERT_EQ(s.feeds.size(), 1u);
  EXPECT_EQ(s.feeds[0].points.size(), 3u);
  const std::string once = resolvedToml(s);
  EXPECT_EQ(resolvedToml(parseScenario(once, "r.toml")), once);
  const BuiltScenario b = build(s);
  ASSERT_EQ(b.feeds.size(), 1u);
  const FeedParams& p = b.feeds[0];
  EXPECT_EQ(p.path.kind, NozzlePath::Kind::Polyline);
  EXPECT_EQ(p.exit, FeedParams::Exit::Rectangle);
  EXPECT_DOUBLE_EQ(p.coneAngle, std::numbers::pi / 6.0);
  EXPECT_EQ(p.members[1].sign, -1);
  // mass_rate / (rho 4/3 pi R^3)
  EXPECT_DOUBLE_EQ(p.members[1].countRate,
                   0.5 / (1000.0 * 4.0 / 3.0 * std::numbers::pi * 0.02 * 0.02 * 0.02));
  EXPECT_EQ(b.particles.size(), 0u);
}

TEST(ScenarioFeed, BadKeysAreRefused) {
  expectHas(errorOf(kFeed, {"feed[0].cone_angle=95"}), {"feed[0].cone_angle", "[0, 90]"});
  expectHas(errorOf(kFeed, {"feed[0].speed_spread=2.0"}), {"feed[0].speed_spread", "<= speed"});
  expectHas(errorOf(kFeed, {"feed[0].stop=-1.0"}), {"feed[0].stop", ">= start"});
  expectHas(errorOf(kFeed, {"feed[0].speeds=[1.0]"}), {"feed[0].speeds", "wrong length"});
  expectHas(errorOf(kFeed, {"feed[0].members[0].mass_rate=1.0"}),
            {"feed[0].members[0].mass_rate", "exactly one of count_rate"});
  expectHas(errorOf(kFeed, {"feed[0].members[0].species=\"b\""}),
            {"feed[0].members[0].species", "unknown species"});
  expectHas(errorOf(kFeed, {"feed[0].path=\"line\""}), {"feed[0].origin", "missing"});
  expectHas(errorOf(kFeed, {"feed[0].radius=0.1"}), {"feed[0].radius", "exit = \"disk\""});
}

// Velocity Verlet with a magnetic field that its step does not resolve (omega dt > 1 for the
// fastest gyration) is run with a warning naming the particle, omega dt and the step that
// would resolve it; a resolved one, or the implicit scheme, gets none. The particle: R = 0.1,
// rho = 2000 (m = 8.378 kg), q = 100 x 4 pi R^2 = 12.57 C: omega = 1.5 B.
TEST(Scenario, AnUnresolvedGyrationUnderVerletIsWarnedOf) {
  const std::string verlet = kMinimal + "\n[integrator]\nscheme = \"verlet\"\ndt = 0.01\n";
  const BuiltScenario fast =
      build(parseScenario(verlet + "\n[electric]\nB = [0.0, 0.0, 100.0]\n", "in.toml"));
  ASSERT_EQ(fast.warnings.size(), 1u);
  expectHas(fast.warnings[0], {"[integrator] dt = 0.01 s", "particles.inline[0]", "omega dt = 1.5",
                               "dt <= 0.00667 s"});
  EXPECT_TRUE(build(parseScenario(verlet + "\n[electric]\nB = [0.0, 0.0, 10.0]\n", "in.toml"))
                  .warnings.empty());
  EXPECT_TRUE(build(parseScenario(kMinimal + "\n[electric]\nB = [0.0, 0.0, 100.0]\n", "in.toml"))
                  .warnings.empty());
}
