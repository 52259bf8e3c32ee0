// Hardening, the input side: input files that are not regular files or are too
// large, the digests of what build() read, and bad inputs that once crashed or misled (each
// test names its case). Every message must name the file (or --set), the key or line, the
// bad value and what is accepted.
#include "electrodem/force/models/dissipation.hpp"
#include "electrodem/io/checkpoint.hpp"
#include "electrodem/io/input_file.hpp"
#include "electrodem/io/particle_csv.hpp"
#include "electrodem/io/scenario.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <sys/stat.h>
#include <unistd.h>

using namespace electrodem;
using namespace electrodem::io;
namespace fs = std::filesystem;

namespace {

void expectHas(const std::string& msg, std::initializer_list<std::string> parts) {
  for (const std::string& p : parts)
    EXPECT_NE(msg.find(p), std::string::npos) << msg << "\n  lacks: " << p;
}

/// A fresh folder, removed again at the end of the test.
class TempDir {
public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "electrodem_hardening_XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }
  fs::path write(const std::string& name, const std::string& text) const {
    std::ofstream f(path_ / name, std::ios::binary);
    f << text;
    return path_ / name;
  }

private:
  fs::path path_;
};

/// The ScenarioError message of f() (fails the test when f succeeds or throws another type).
template <class F>
std::string errorOf(F&& f) {
  try {
    f();
  } catch (const ScenarioError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not a ScenarioError: " << e.what();
    return {};
  }
  ADD_FAILURE() << "accepted";
  return {};
}

const std::string kBase = R"([scenario]
name = "t"
duration = 0.01

[[species]]
name = "a"
)";

const std::string kInline = R"(
[[particles.inline]]
position = [0.0, 0.0, 0.0]
radius = 0.1
species = "a"
)";

} // namespace

// ------------------------------------------------------------------ A: input files

TEST(InputFile, ReadsARegularFileAndASymlinkToOne) {
  const TempDir d;
  const fs::path p = d.write("a.txt", "hello\n");
  EXPECT_EQ(readInputFile(p, "test file", 100), "hello\n");
  fs::create_symlink(p, d.path() / "link.txt");
  EXPECT_EQ(readInputFile(d.path() / "link.txt", "test file", 100), "hello\n");
  EXPECT_EQ(readInputFile(d.write("empty.txt", ""), "test file", 100), "");
  // Exactly the limit is accepted.
  EXPECT_EQ(readInputFile(d.write("ten.txt", "0123456789"), "test file", 10).size(), 10u);
}

TEST(InputFile, RefusesADirectoryAFifoAndADevice) {
  const TempDir d;
  expectHas(errorOf([&] { readInputFile(d.path(), "scenario file", 100); }),
            {"scenario file: ", d.path().string() + ": is a directory",
             "accepted: a readable "
             "regular file"});
  // A FIFO is never opened (opening it would wait for a writer: this test would hang).
  const fs::path fifo = d.path() / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  expectHas(errorOf([&] { readInputFile(fifo, "particles.csv", 100); }),
            {"particles.csv: ", fifo.string() + ": is a FIFO"});
  if (fs::exists("/dev/zero"))
    expectHas(errorOf([&] { readInputFile("/dev/zero", "particles.csv", 100); }),
              {"/dev/zero: is a character device"});
}

TEST(InputFile, RefusesAMissingFileAndOneAboveTheLimit) {
  const TempDir d;
  expectHas(errorOf([&] { readInputFile(d.path() / "none.toml", "scenario file", 100); }),
            {"none.toml: cannot open: No such file or directory"});
  const fs::path big = d.write("big.csv", std::string(101, 'x'));
  expectHas(errorOf([&] { readInputFile(big, "particles.csv", 100); }),
            {"big.csv: is 101 bytes, more than the limit of 100 bytes"});
}

// A directory as the scenario was "missing required key"; /dev/zero read until bad_alloc;
// a FIFO hung.
TEST(InputFile, LoadScenarioRefusesWhatIsNotARegularFile) {
  const TempDir d;
  expectHas(errorOf([&] { loadScenario(d.path().string()); }),
            {"scenario file: " + d.path().string() + ": is a directory", "16 MiB"});
  if (fs::exists("/dev/zero"))
    expectHas(errorOf([&] { loadScenario("/dev/zero"); }), {"/dev/zero: is a character device"});
  EXPECT_EQ(kMaxScenarioBytes, 16u << 20); // documented in docs/scenario.md
}

// A directory as particles.csv was "empty CSV"; /dev/zero read until bad_alloc.
TEST(InputFile, ParticlesCsvThatIsNotARegularFile) {
  const TempDir d;
  fs::create_directory(d.path() / "dir.csv");
  const fs::path scn = d.write("s.toml", kBase + "[particles]\ncsv = \"dir.csv\"\n");
  const Scenario s = loadScenario(scn.string());
  expectHas(errorOf([&] { build(s); }),
            {scn.string() + ": particles.csv: ", "dir.csv: is a directory", "1 GiB"});
  const Scenario z = parseScenario(kBase + "[particles]\ncsv = \"/dev/zero\"\n", scn.string());
  if (fs::exists("/dev/zero"))
    expectHas(errorOf([&] { build(z); }), {"/dev/zero: is a character device"});
}

// build() says which files it read and digests exactly the bytes it used.
TEST(InputFile, BuildRecordsTheCsvItRead) {
  const TempDir d;
  const std::string csv = "x,y,z,radius,species\n0,0,0,0.1,a\n1,0,0,0.1,a\n";
  d.write("p.csv", csv);
  const fs::path scn = d.write("s.toml", kBase + "[particles]\ncsv = \"p.csv\"\n");
  const BuiltScenario b = build(loadScenario(scn.string()));
  ASSERT_EQ(b.inputFiles.size(), 1u);
  EXPECT_EQ(b.inputFiles[0].role, "particles.csv");
  EXPECT_EQ(fs::path(b.inputFiles[0].path), d.path() / "p.csv");
  EXPECT_EQ(b.inputFiles[0].bytes, csv.size());
  EXPECT_EQ(b.inputFiles[0].fnv1a64, fnv1a64(csv));
  // A changed CSV gives another digest; no CSV, no entry.
  d.write("p.csv", csv + "2,0,0,0.1,a\n");
  EXPECT_NE(build(loadScenario(scn.string())).inputFiles[0].fnv1a64, fnv1a64(csv));
  EXPECT_TRUE(build(parseScenario(kBase + kInline, "s.toml")).inputFiles.empty());
}

TEST(InputFile, EchoCutsLongTextAndEscapesControlCharacters) {
  EXPECT_EQ(echoed("abc"), "abc");
  EXPECT_EQ(echoed(std::string("a\tb\0c", 5)), "a\\tb\\x00c");
  const std::string longText(10485760, 'x');
  const std::string e = echoed(longText);
  EXPECT_EQ(e, std::string(kMaxEchoChars, 'x') + "... (10485760 bytes in all)");
  // Never cut inside a UTF-8 character.
  std::string utf8;
  for (int k = 0; k < 150; ++k) utf8 += "\xC3\xA9"; // e-acute
  const std::string cut = echoed(utf8);
  EXPECT_EQ(cut.substr(0, cut.find("...")).size() % 2, 0u) << cut;
  EXPECT_EQ(withoutBom("\xEF\xBB\xBFx"), "x");
  EXPECT_EQ(withoutBom("x"), "x");
}

// ------------------------------------------------------------------ B: bad inputs

namespace {

std::string parseError(const std::string& text, std::vector<std::string> overrides = {}) {
  return errorOf([&] { parseScenario(text, "in.toml", overrides); });
}

std::string withName(const std::string& name) {
  return "[scenario]\nname = " + name + "\nduration = 0.01\n\n[[species]]\nname = \"a\"\n" +
         kInline;
}

fs::path sourceDir() {
  return fs::path(__FILE__).parent_path() / ".." / "..";
}

} // namespace

// 4. scenario.name is the output folder out/<name>: "../../escaped" wrote outside out/.
TEST(Hardening, ScenarioNameIsAFolderNameOfItsOwn) {
  for (const std::string& bad : std::vector<std::string>{
           "\"../../escaped\"", "\"/tmp/abs\"", "\"..\"", "\".\"", "\"a/b\"", "\"-x\"", "\"_x\"",
           "\"a b\"", "\"ab\\u0000cd\"", "\"caf\\u00e9\"", "\"" + std::string(101, 'n') + "\""}) {
    const std::string msg = parseError(withName(bad));
    expectHas(msg, {"in.toml:2: scenario.name: not a valid name; got ",
                    "accepted: 1 to 100 characters from A-Z a-z 0-9 _ - ., the first a letter or "
                    "a digit"});
  }
  // Through --set the message names the override.
  expectHas(parseError(withName("\"ok\""), {"scenario.name=../../escaped"}),
            {"--set scenario.name=../../escaped: scenario.name: not a valid name"});
  for (const std::string& good :
       std::vector<std::string>{"\"a\"", "\"9\"", "\"example4_field_ionization\"", "\"run-1.2_b\"",
                                "\"" + std::string(100, 'n') + "\""})
    EXPECT_NO_THROW(parseScenario(withName(good), "in.toml")) << good;
}

// Every shipped scenario still reads (names, nesting, frame counts, normals).
TEST(Hardening, ShippedScenariosStillRead) {
  int n = 0;
  for (const char* dir : {"scenarios", "bench/scenarios", "tests/bad_inputs"})
    for (const auto& e : fs::directory_iterator(sourceDir() / dir)) {
      if (e.path().extension() != ".toml") continue;
      const std::string stem = e.path().stem().string();
      if (std::string(dir) == "tests/bad_inputs" &&
          !(stem == "base" || stem == "far_apart" || stem.starts_with("csv_")))
        continue; // the others are bad on purpose
      EXPECT_NO_THROW(loadScenario(e.path().string())) << e.path();
      ++n;
    }
  EXPECT_GT(n, 10);
}

// 5. A table header of 15000 dotted parts (a 30 KB file) crashed the message renderer's
// recursion (exit 139); 100000 parts crashed toml++ itself, parsing and freeing the tables.
TEST(Hardening, DeepKeysAreRefusedBeforeTomlSeesThem) {
  auto dotted = [](std::size_t parts) {
    std::string k = "a";
    for (std::size_t p = 1; p < parts; ++p) k += ".a";
    return k;
  };
  const std::string base = withName("\"t\"");
  const int line = static_cast<int>(std::count(base.begin(), base.end(), '\n')) + 1;
  for (std::size_t parts : {33u, 15000u, 100000u}) {
    const std::string header = parseError(base + "[" + dotted(parts) + "]\n");
    expectHas(header, {"in.toml:" + std::to_string(line) + ": a key of " + std::to_string(parts) +
                           " dotted parts; got a.a.a",
                       "accepted: keys and table headers of at most 32 parts"});
    EXPECT_LT(header.size(), 600u) << header.size();
    expectHas(parseError(base + dotted(parts) + " = 1\n"),
              {"a key of " + std::to_string(parts) + " dotted parts"});
  }
  // Inline tables and arrays count too.
  std::string inl = "x = ", arr = "x = ";
  for (int k = 0; k < 1000; ++k) inl += "{a = ", arr += "[";
  expectHas(parseError(base + inl + "1\n"),
            {"tables and arrays nested 65 deep", "accepted: at most 64 levels"});
  expectHas(parseError(base + arr + "1\n"), {"tables and arrays nested 65 deep"});
  // 32 parts are read; the message about the unknown table shows 8 levels, then "{ ... }".
  const std::string ok = parseError(base + "[" + dotted(32) + "]\nx = 1\n");
  expectHas(ok, {"a: unknown key; got { a = { a = ", "{ ... }"});
  EXPECT_LT(ok.size(), 400u);
}

// What looks like a deep key but is not one: dots inside strings, floats, times, comments
// and multi-line strings (the lexer must not refuse a valid file).
TEST(Hardening, DotsOutsideKeysAreNotKeyParts) {
  std::string many;
  for (int k = 0; k < 40; ++k) many += "a.";
  const std::string extra = "[\"" + many + "\".\"q\"]\n" + "s = \"" + many + "\"\n" + "l = '" +
                            many + "'\n" + "m = \"\"\"\n" + many + " = 1\n\"\"\"\"\n" +
                            "n = '''\n" + many + "'''\n" +
                            "f = [1.5, 2.5, 3.5, 4.5, 5.5, 6.5, 7.5, 8.5, 9.5, " +
                            "1.5, 2.5, 3.5, 4.5, 5.5, 6.5, 7.5, 8.5, 9.5, 1.5, 2.5, 3.5, 4.5, " +
                            "5.5, 6.5, 7.5, 8.5, 9.5, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5, 7.5, 8.5]\n" +
                            "t = 1979-05-27 07:32:00.999999-07:00\n" + "# " + many + "\n";
  // The table is unknown, so the reader refuses it: as an unknown key, not as a deep key.
  const std::string msg = parseError(withName("\"t\"") + extra);
  expectHas(msg, {"unknown key"});
  EXPECT_EQ(msg.find("dotted parts"), std::string::npos) << msg;
}

// 5 (--set). The override's key path is bounded too.
TEST(Hardening, DeepOverrideKeyPath) {
  std::string key = "a";
  for (int p = 1; p < 15000; ++p) key += ".a";
  const std::string msg = parseError(withName("\"t\""), {key + "=1"});
  expectHas(msg, {"--set a.a.a", "bytes in all): a key path of more than 32 parts"});
  EXPECT_LT(msg.size(), 1000u);
  expectHas(parseError(withName("\"t\""), {"scenario.duration=" + std::string(500, '[') + "1"}),
            {"--set scenario.duration=[[[", "nested"});
}

// 8. Species: add() and setPair() recombined every pair (O(n^3): 3001 species took three
// minutes in `check`). The bound is loose (a debug build, a busy machine): the old table
// needed about 4e9 combinations here, the new one 1e6.
TEST(Hardening, ThousandsOfSpeciesInQuadraticTime) {
  constexpr std::size_t n = 1500;
  const auto t0 = std::chrono::steady_clock::now();
  SpeciesTable t;
  for (std::size_t k = 0; k < n; ++k) {
    Species s;
    s.name = std::to_string(k); // ("s" + std::to_string(k): GCC 12's -Wrestrict false alarm)
    s.density = 1000.0 + static_cast<double>(k);
    s.poisson = 0.1 + 0.3 * static_cast<double>(k) / n;
    t.add(s);
  }
  PairParams p = SpeciesTable::combine(t[0], t[1]);
  p.pp = 3.5;
  p.restitution = 0.9;
  for (std::size_t k = 0; k < n; ++k) t.setPair(k, (k * 7) % n, p);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(seconds, 20.0);
  // The values are those of the combination rule and the overrides, in both orders.
  for (std::size_t a = 0; a < n; a += 97)
    for (std::size_t b = 0; b < n; b += 89) {
      const bool over = (a * 7) % n == b || (b * 7) % n == a;
      const PairParams want = over ? p : SpeciesTable::combine(t[a], t[b]);
      EXPECT_EQ(t.pair(a, b).pp, want.pp);
      EXPECT_EQ(t.pair(b, a).youngsStar, t.pair(a, b).youngsStar);
      EXPECT_EQ(t.pair(a, b).tsujiAlpha, tsujiAlpha(want.restitution));
    }
}

TEST(Hardening, ThousandsOfSpeciesThroughTheReader) {
  std::string text = "[scenario]\nname = \"many\"\nduration = 0.01\n";
  constexpr int n = 2000;
  for (int k = 0; k < n; ++k) text += "[[species]]\nname = \"s" + std::to_string(k) + "\"\n";
  for (int k = 0; k + 1 < n; k += 2)
    text += "[[species_pairs]]\nbetween = [\"s" + std::to_string(k) + "\", \"s" +
            std::to_string(k + 1) + "\"]\npp = 3.0\n";
  text += kInline;
  text.replace(text.rfind("species = \"a\""), 13, "species = \"s1999\"");
  const auto t0 = std::chrono::steady_clock::now();
  const BuiltScenario b = build(parseScenario(text, "many.toml"));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(seconds, 20.0);
  EXPECT_EQ(b.species.size(), static_cast<std::size_t>(n));
  EXPECT_EQ(b.species.pair(1, 0).pp, 3.0);
  EXPECT_EQ(b.particles.species(0), 1999u);
  // The duplicate check still names both entries.
  expectHas(parseError(text + "[[species]]\nname = \"s7\"\n"),
            {"species[2000].name: duplicate species name", "species[7] has it"});
}

// 12. A particle's mass of 0 (density 5e-324, or radius 1e-300) from RSA said only
// "particle 0: mass must be finite and > 0, got 0".
TEST(Hardening, RsaParticleErrorsNameTheMemberTheSpeciesAndTheRadius) {
  const std::string rsa = R"([scenario]
name = "t"
duration = 0.01

[[species]]
name = "a"

[[particles.rsa]]
region = "box"
lo = [0.0, 0.0, 0.0]
hi = [1.0, 1.0, 1.0]
members = [{ species = "a", count = 2, radius = 0.05 }, { species = "a", count = 3, radius = 0.01 }]
)";
  const Scenario tiny =
      parseScenario(rsa, "rsa.toml", std::vector<std::string>{"species.0.density=5e-324"});
  expectHas(errorOf([&] { build(tiny); }),
            {"rsa.toml:8: particles.rsa[0].members[0]: species \"a\" (density 5e-324 kg/m^3), "
             "radius 0.05 m: particle 0: mass must be finite and > 0, got 0; accepted: "});
  std::string small = rsa;
  small.replace(small.find("radius = 0.01"), 13, "radius = 1e-300");
  expectHas(errorOf([&] { build(parseScenario(small, "rsa.toml")); }),
            {"rsa.toml:8: particles.rsa[0].members[1]: species \"a\" (density 2000 kg/m^3), "
             "radius 1e-300 m: particle 2: mass"});
  // A charge that is not finite (qbar times a huge mass) names [charge] and qbar.
  const Scenario q = parseScenario(rsa + "[charge]\nrule = \"per_unit_mass\"\nqbar = 1e300\n",
                                   "rsa.toml", std::vector<std::string>{"species.0.density=1e300"});
  expectHas(errorOf([&] { build(q); }),
            {"rsa.toml:13: charge: qbar = 1e+300 (rule \"per_unit_mass\"): particle 0: charge "
             "must be finite, got inf"});
}

// 13. --set: blanks around the key, tables the override creates, a strict key grammar.
TEST(Hardening, OverrideKeyPathGrammar) {
  const std::string base = withName("\"t\"");
  EXPECT_EQ(parseScenario(base, "in.toml", std::vector<std::string>{" scenario.duration = 0.1 "})
                .duration,
            0.1);
  EXPECT_EQ(parseScenario(base, "in.toml", std::vector<std::string>{"\tspecies[0].density=5"})
                .species[0]
                .density,
            5.0);
  EXPECT_EQ(parseScenario(base, "in.toml", std::vector<std::string>{"species.0.density=6"})
                .species[0]
                .density,
            6.0);
  // A table the override creates is the override's: the message does not blame in.toml.
  const std::string created = parseError(base, {"new_section.key=1"});
  expectHas(created, {"--set new_section.key=1: new_section: unknown key; got { key = 1 }"});
  EXPECT_EQ(created.find("in.toml"), std::string::npos) << created;
  expectHas(parseError(base, {"scenario.new.deeper=1"}),
            {"--set scenario.new.deeper=1: scenario.new: unknown key"});
  // Both were taken for species[0].density.
  expectHas(parseError(base, {"species[0.density=1"}),
            {"--set species[0.density=1: malformed key path at character 10 ('.' where ']' must "
             "close the index); accepted: a key path of parts separated by '.'"});
  expectHas(parseError(base, {"species]0[.density=1"}),
            {"--set species]0[.density=1: malformed key path at character 8 (']' where '.' or "
             "the end must follow a part)"});
  for (const std::string& bad : std::vector<std::string>{
           "species..density=1", ".a=1", "a.=1", "species[x].density=1", "species[].density=1",
           "scenario .duration=1", "scenario.\"duration\"=1", "species[0][1].density=1"})
    expectHas(parseError(base, {bad}), {"--set " + bad + ": malformed key path at character "});
  expectHas(parseError(base, {"species.0=1"}), {"the key path ends in an index"});
  expectHas(parseError(base, {" =1"}), {"--set  =1: no key"});
}

// 15. The accepted range says "3 finite numbers, not all zero": [1e300, 1e300, 0] was
// refused ("got 0") and [1e-160, 0, 0] became 1.0000055664551362 long.
TEST(Hardening, WallNormalNormalizedWithoutOverflowOrUnderflow) {
  auto normalOf = [](const std::string& n) {
    const std::string text = withName("\"t\"") + "[[walls]]\npoint = [-1.0, -1.0, -1.0]\n" +
                             "normal = " + n + "\nspecies = \"a\"\n";
    return parseScenario(text, "in.toml").walls.at(0).normal;
  };
  const Vec3 big = normalOf("[1e300, 1e300, 0.0]");
  EXPECT_DOUBLE_EQ(big.x, std::sqrt(0.5));
  EXPECT_DOUBLE_EQ(big.y, std::sqrt(0.5));
  EXPECT_EQ(big.z, 0.0);
  EXPECT_EQ(normalOf("[1e-160, 0.0, 0.0]"), (Vec3{1.0, 0.0, 0.0}));
  EXPECT_EQ(normalOf("[5e-324, 0.0, 0.0]"), (Vec3{1.0, 0.0, 0.0}));
  EXPECT_EQ(normalOf("[0.0, -1e308, 0.0]"), (Vec3{0.0, -1.0, 0.0}));
  // A unit normal is kept bit for bit (a resolved file reads back the same).
  const Vec3 unit{0.6, 0.8, 0.0};
  EXPECT_EQ(normalOf("[0.6, 0.8, 0.0]"), unit);
  const Vec3 odd = normalOf("[1.0, 2.0, 3.0]");
  EXPECT_EQ(normalOf("[" + detail::concat(odd.x) + ", " + detail::concat(odd.y) + ", " +
                     detail::concat(odd.z) + "]"),
            odd);
  expectHas(
      parseError(withName("\"t\"") + "[[walls]]\nnormal = [0.0, 0.0, 0.0]\nspecies = \"a\"\n"),
      {"walls[0].normal: value out of range; got [ 0.0, 0.0, 0.0 ]; accepted: 3 finite "
       "numbers, not all zero"});
}

// 16. A UTF-8 byte order mark (editors on Windows write one).
TEST(Hardening, ByteOrderMarkIsSkipped) {
  ParticleStore p;
  SpeciesTable t;
  Species a;
  a.name = "a";
  t.add(a);
  parseParticleCsv("\xEF\xBB\xBFx,y,z,radius,species\n0,0,0,0.1,a\n", "in.csv", t, 300.0, p);
  EXPECT_EQ(p.size(), 1u);
  EXPECT_EQ(parseScenario("\xEF\xBB\xBF" + withName("\"t\""), "in.toml").name, "t");
  const TempDir d;
  d.write("p.csv", "\xEF\xBB\xBFx,y,z,radius,species\n0,0,0,0.1,a\n");
  const fs::path scn = d.write("s.toml", "\xEF\xBB\xBF" + kBase + "[particles]\ncsv = \"p.csv\"\n");
  EXPECT_EQ(build(loadScenario(scn.string())).particles.size(), 1u);
}

// 16. A message printed the whole value: 5-10 MB lines for a 1e6-element array or a 10 MB
// string.
TEST(Hardening, LongValuesAreCutInMessages) {
  std::string arr = "x = [";
  for (int k = 0; k < 1000000; ++k) arr += k ? ", 1" : "1";
  arr += "]\n";
  const std::string a = parseError(withName("\"t\"") + arr);
  expectHas(a, {"in.toml:", "particles.inline[0].x: unknown key; got [ 1, 1, 1",
                "... (3000002 bytes in all)"});
  EXPECT_LT(a.size(), 600u) << a.size();
  const std::string s =
      parseError("[scenario]\nname = \"t\"\nduration = \"" + std::string(10485760, 'd') + "\"\n");
  expectHas(s, {"scenario.duration: wrong type (expected a time: a number in s, or a string with a "
                "unit); got 'ddd",
                "... (10485762 bytes in all); accepted: finite and > 0 [s]"});
  EXPECT_LT(s.size(), 600u);
  // A CSV cell and a --set text are cut the same way.
  SpeciesTable t;
  Species sp;
  sp.name = "a";
  t.add(sp);
  ParticleStore p;
  const std::string cell = errorOf([&] {
    parseParticleCsv("x,y,z,radius,species\n" + std::string(100000, '7') + "x,0,0,0.1,a\n",
                     "in.csv", t, 300.0, p);
  });
  expectHas(cell, {"in.csv:2: column x: not a finite number; got \"777", "(100001 bytes in all)"});
  EXPECT_LT(cell.size(), 400u);
  const std::string set =
      parseError(withName("\"t\""), {"scenario.duration=\"" + std::string(100000, 'v') + "\""});
  expectHas(set, {"--set scenario.duration=\"vvv", "bytes in all): scenario.duration: wrong type"});
  EXPECT_LT(set.size(), 1000u);
}

// 17. A CSV cell "1 000" became 1000: blanks are trimmed at the ends only.
TEST(Hardening, CsvBlankInsideACellIsRefused) {
  SpeciesTable t;
  Species sp;
  sp.name = "a";
  t.add(sp);
  ParticleStore p;
  expectHas(errorOf([&] {
              parseParticleCsv("x,y,z,radius,species\n1 000,0,0,0.1,a\n", "in.csv", t, 300.0, p);
            }),
            {"in.csv:2: column x: a blank inside the cell; got \"1 000\"; accepted: blanks only "
             "before or after a cell's text"});
  expectHas(errorOf([&] {
              parseParticleCsv("x,y,z,radius,species\n0,0,0,0.\t1,a\n", "in.csv", t, 300.0, p);
            }),
            {"column radius: a blank inside the cell; got \"0.\\t1\""});
  parseParticleCsv(" x , y ,z,\tradius,species \r\n  1.5 ,0, 0 ,0.1 ,\ta \r\n", "in.csv", t, 300.0,
                   p);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p.position(0).x, 1.5);
}

// 17. output_interval = 1e-7 wrote 1e5 frames (duration 0.01) without a word.
TEST(Hardening, TooManyFramesAreRefused) {
  const std::string base = withName("\"t\"");
  expectHas(parseError(base, {"scenario.output_interval=1e-7"}),
            {"--set scenario.output_interval=1e-7: scenario.output_interval: too many frames: "
             "duration 0.01 s / output_interval 1e-07 s = 1e+05 intervals; got 1e-07; accepted: "
             "at most 10000 intervals (docs/scenario.md): an interval >= 1e-06 s"});
  EXPECT_NO_THROW(
      parseScenario(base, "in.toml", std::vector<std::string>{"scenario.output_interval=1e-6"}));
  // duration / 10000 itself, however it rounds.
  for (const double d : {0.3, 1.0 / 3.0, 7.77, 1e-9})
    EXPECT_NO_THROW(parseScenario(
        base, "in.toml",
        std::vector<std::string>{"scenario.duration=" + detail::concat(d),
                                 "scenario.output_interval=" + detail::concat(d / 10000.0)}))
        << d;
}
