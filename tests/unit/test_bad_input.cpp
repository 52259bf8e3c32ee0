// Bad input found by fuzzing (fuzz/, scripts/fuzz.sh) and by the bad-input table
// (docs/bad_input.md): each input that crashed, hung or threw the wrong exception type, now
// rejected with a ScenarioError naming the file (or accepted, where it was valid input).
#include "electrodem/io/particle_csv.hpp"
#include "electrodem/io/scenario.hpp"
#include "electrodem/neighbor/neighbor_list.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

using namespace electrodem;
using namespace electrodem::io;

namespace {

void expectHas(const std::string& msg, std::initializer_list<const char*> parts) {
  for (const char* p : parts)
    EXPECT_NE(msg.find(p), std::string::npos) << msg << "\n  lacks: " << p;
}

std::filesystem::path corpusDir() {
  return std::filesystem::path(__FILE__).parent_path() / ".." / ".." / "fuzz" / "corpus";
}

std::string readFile(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  EXPECT_TRUE(f) << p;
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

SpeciesTable twoSpecies() {
  SpeciesTable t;
  Species a;
  a.name = "binder";
  t.add(a);
  Species b;
  b.name = "functionalizing";
  t.add(b);
  return t;
}

/// The ScenarioError message of parsing CSV text (fails the test when it parses or throws
/// anything else).
std::string csvErrorOf(const std::string& text) {
  ParticleStore p;
  try {
    parseParticleCsv(text, "in.csv", twoSpecies(), 300.0, p);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  ADD_FAILURE() << "accepted: " << text;
  return {};
}

const std::string kBase = R"(
[scenario]
name = "t"
duration = 0.01

[[species]]
name = "a"
)";

} // namespace

// A repeated header column left fewer map entries than header cells; a row with one cell
// per entry passed the count check and was read past its end (heap overflow under ASan).
TEST(BadInput, CsvDuplicateColumn) {
  expectHas(csvErrorOf("x,y,z,radius,species,x\n0,0,0,0.1,binder\n"),
            {"in.csv:1", "duplicate column \"x\""});
  // The fuzzer's input itself.
  expectHas(csvErrorOf(readFile(corpusDir() / "particle_csv" / "crash_duplicate_column.csv")),
            {"in.csv:1", "duplicate column"});
}

// sign was cast from double to int unchecked: -6.7e23 was undefined behaviour, 1.5 became +1.
TEST(BadInput, CsvSignMustBeExactlyPlusOrMinusOne) {
  expectHas(csvErrorOf("x,y,z,radius,species,sign\n0,0,0,0.1,binder,-666666666666666666661\n"),
            {"in.csv:2", "column sign", "-666666666666666666661", "1 or -1"});
  expectHas(csvErrorOf("x,y,z,radius,species,sign\n0,0,0,0.1,binder,1.5\n"),
            {"in.csv:2", "column sign", "1.5"});
  ParticleStore p;
  parseParticleCsv("x,y,z,radius,species,sign\n0,0,0,0.1,binder,-1\n1,0,0,0.1,binder,1\n", "in.csv",
                   twoSpecies(), 300.0, p);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p.sign(0), -1);
  EXPECT_EQ(p.sign(1), 1);
  expectHas(csvErrorOf(readFile(corpusDir() / "particle_csv" / "crash_sign_overflow.csv")),
            {"in.csv:2", "column sign"});
}

// The file path and the text path give the same particles and the same messages.
TEST(BadInput, CsvFileAndTextAgree) {
  const auto dir = std::filesystem::temp_directory_path() / "electrodem_test_bad_input_csv";
  std::filesystem::create_directories(dir);
  const std::string csv = "x,y,z,radius,species\n0,0,0,0.1,a\n1,0,0,-0.1,a\n";
  {
    std::ofstream f(dir / "p.csv");
    f << csv;
  }
  const Scenario s =
      parseScenario(kBase + "[particles]\ncsv = \"p.csv\"\n", (dir / "s.toml").string());
  std::string fromFile, fromText;
  try {
    build(s);
  } catch (const ScenarioError& e) {
    fromFile = e.what();
  }
  SpeciesTable t;
  t.add(s.species[0]);
  ParticleStore p;
  try {
    parseParticleCsv(csv, s.csvPath, t, 300.0, p);
  } catch (const ScenarioError& e) {
    fromText = e.what();
  }
  EXPECT_EQ(fromFile, fromText);
  expectHas(fromFile, {"p.csv:3", "particle 1: radius"});
  std::filesystem::remove_all(dir);
}

// An array index beyond size_t in --set made std::stoul throw std::out_of_range, which the
// CLI reported as a numerical failure (exit 3).
TEST(BadInput, OverrideIndexBeyondSizeT) {
  const std::vector<std::string> o{"species[99999999999999999999].density=1"};
  try {
    parseScenario(kBase + "[[particles.inline]]\nposition = [0.0, 0.0, 0.0]\nradius = 0.1\n"
                          "species = \"a\"\n",
                  "in.toml", o);
    ADD_FAILURE() << "accepted";
  } catch (const ScenarioError& e) {
    expectHas(e.what(), {"--set species[99999999999999999999].density=1", "out of range"});
  }
}

// count = 1e8 is in range, but 1e8 spheres of radius 0.05 have 2000 times the volume of the
// cylinder: build() allocated gigabytes and packed for minutes before failing. Now it fails
// at once with the volumes.
TEST(BadInput, RsaMoreSphereVolumeThanRegion) {
  const Scenario s = parseScenario(kBase + R"(
[[particles.rsa]]
region = "cylinder"
members = [{ species = "a", count = 100000000, radius = 0.05 }]
)",
                                   "in.toml");
  const auto t0 = std::chrono::steady_clock::now();
  try {
    build(s);
    ADD_FAILURE() << "accepted";
  } catch (const ScenarioError& e) {
    expectHas(e.what(), {"in.toml:9", "particles.rsa[0]", "volume", "more than the region"});
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
}

// A NUL byte where a key starts tripped an assertion inside toml++ (debug builds only);
// release builds, and now the fuzz build, report the TOML syntax error.
TEST(BadInput, NulByteWhereAKeyStarts) {
  const std::string text = readFile(corpusDir() / "scenario" / "crash_toml_nul_key.toml");
  ASSERT_NE(text.find('\0'), std::string::npos);
  try {
    parseScenario(text, "in.toml");
    ADD_FAILURE() << "accepted";
  } catch (const ScenarioError& e) {
    expectHas(e.what(), {"in.toml:", "TOML syntax error"});
  }
}

// Finite positions whose span overflows a double (+-1e308): the cell list's grid size was
// NaN, its cast to size_t undefined (a bad_alloc: the CLI's exit 3). Valid input: it builds.
TEST(BadInput, ParticlesFartherApartThanTheLargestDouble) {
  const Scenario s = parseScenario(kBase + R"(
[[particles.inline]]
position = [1e308, 0.0, 0.0]
radius = 0.1
species = "a"

[[particles.inline]]
position = [-1e308, -1e308, 1e308]
radius = 0.1
species = "a"

[[particles.inline]]
position = [-1e308, -1e308, 1e308]
radius = 0.1
species = "a"
)",
                                   "in.toml");
  try {
    build(s);
    ADD_FAILURE() << "the two particles at the same place are not reported";
  } catch (const ScenarioError& e) {
    expectHas(e.what(), {"particles.inline[1] and particles.inline[2] overlap"});
  }
  // The list itself: the coincident pair is found, the far one is not.
  SpeciesTable t;
  Species a;
  t.add(a);
  ParticleStore p;
  for (const Vec3& x :
       {Vec3{1e308, 0, 0}, Vec3{-1e308, -1e308, 1e308}, Vec3{-1e308, -1e308, 1e308}}) {
    ParticleSpec ps;
    ps.position = x;
    ps.radius = 0.1;
    p.add(ps, t);
  }
  NeighborList list(CutoffRule{.radiusFactor = 1.0, .fixed = 0.0}, NeighborSettings{});
  list.build(p);
  EXPECT_EQ(list.neighbors(0).size(), 0u);
  ASSERT_EQ(list.neighbors(1).size(), 1u);
  EXPECT_EQ(list.neighbors(1)[0], 2u);
}

// An unknown key holding an array with a float below 0.1 (or inf, nan): the message's
// "got [ ... ]" went through toml++'s formatter, whose column count casts log10(|v|) to
// size_t unchecked (undefined). The message is rendered element by element now, in the same layout.
TEST(BadInput, UnknownKeyWithSmallFloatsInAnArray) {
  try {
    parseScenario(kBase + "[contact]\nx = [0.0625, -0.5, inf, nan, { a = [0.25] }, []]\n",
                  "in.toml");
    ADD_FAILURE() << "accepted";
  } catch (const ScenarioError& e) {
    expectHas(e.what(), {"in.toml:9: contact.x: unknown key; got [ 0.0625, -0.5, inf, nan, { a = "
                         "[ 0.25 ] }, [] ]"});
  }
  const std::string text = readFile(corpusDir() / "scenario" / "crash_render_small_float.toml");
  EXPECT_THROW(parseScenario(text, "in.toml"), ScenarioError);
}

// A non-ASCII character where whitespace may follow ("0.\u0462") reaches
// __builtin_unreachable() inside toml++ 3.3 (upstream marzer/tomlplusplus#190, #295); the
// library the release build links reports a syntax error, which must stay a ScenarioError.
TEST(BadInput, NonAsciiAfterANumber) {
  const std::string text =
      readFile(corpusDir() / "scenario" / "crash_toml_unreachable_nonascii.toml");
  try {
    parseScenario(text, "in.toml");
    ADD_FAILURE() << "accepted";
  } catch (const ScenarioError& e) {
    expectHas(e.what(), {"in.toml:11:", "TOML syntax error"});
  }
}

// Found with the bad-input table: messages showed -0.10000000000000001 for -0.1, and a --set
// without '=' said "no key".
TEST(BadInput, MessagesShowTheNumberAsTyped) {
  try {
    parseScenario(kBase + "[[particles.inline]]\nposition = [0.0, 0.0, 0.0]\nradius = -0.1\n"
                          "species = \"a\"\n",
                  "in.toml");
    ADD_FAILURE() << "accepted";
  } catch (const ScenarioError& e) {
    expectHas(e.what(), {"in.toml:10: particles.inline[0].radius: value out of range; got -0.1;"});
  }
  try {
    parseScenario(kBase + "[[particles.rsa]]\nmembers = [{ species = \"a\", count = 3.0, radius = "
                          "0.1 }]\n",
                  "in.toml");
    ADD_FAILURE() << "accepted";
  } catch (const ScenarioError& e) {
    expectHas(e.what(), {"count: wrong type (expected an integer); got 3.0;"});
  }
  const std::vector<std::string> o{"scenario.duration"};
  try {
    parseScenario(kBase, "in.toml", o);
    ADD_FAILURE() << "accepted";
  } catch (const ScenarioError& e) {
    expectHas(e.what(), {"--set scenario.duration: no '='"});
  }
}
