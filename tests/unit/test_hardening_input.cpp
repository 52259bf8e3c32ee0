// Issue 10 ("Hardening"), the input side: input files that are not regular files or are too
// large, the digests of what build() read, and the bad inputs of the issue's items (each
// test names its item). Every message must name the file (or --set), the key or line, the
// bad value and what is accepted.
#include "electrodem/io/checkpoint.hpp"
#include "electrodem/io/input_file.hpp"
#include "electrodem/io/scenario.hpp"

#include <gtest/gtest.h>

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
