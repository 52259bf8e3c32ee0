// Unit tests of the readers of a run's saved outputs (io/saved_run.hpp), which `electrodem
// analyze` reads: what the run writes reads back bit for bit, and a file cut, padded or
// disagreeing with what it declares (or with run.json's count) is refused naming the file.
#include "electrodem/core/error.hpp"
#include "electrodem/io/output.hpp"
#include "electrodem/io/saved_run.hpp"
#include "electrodem/sim/deposit.hpp"
#include "electrodem/system/system.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <string>
#include <unistd.h>
#include <vector>

using namespace electrodem;
namespace fs = std::filesystem;

namespace {

SpeciesTable twoSpecies() {
  SpeciesTable sp;
  sp.add(Species{.name = "a"});
  sp.add(Species{.name = "b"});
  return sp;
}

/// Three particles with awkward doubles, at t = 0.125.
System sampleSystem() {
  const SpeciesTable sp = twoSpecies();
  ParticleStore ps;
  ps.add({{0.1, 1.0 / 3.0, 1.0}, {1e-300, -2.5, 0.1}, {0.0, 3.0, -1.0 / 7.0}, 0.05, 0}, sp);
  ps.add({{0.1 + 0.09, -1.0 / 3.0, 1.0}, {}, {}, 0.05, 1}, sp);
  ps.add({{3.0, 2.0, 0.0499999999999}, {0.3, 0.2, -0.1}, {}, 0.05 * 1.1, 1}, sp);
  ForceModel m;
  m.gravity.g = {};
  System sys(std::move(ps), sp, m);
  sys.setTime(0.125);
  return sys;
}

void expectSameState(const ParticleStore& got, const ParticleStore& want) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(got.position(i), want.position(i)) << i;
    EXPECT_EQ(got.velocity(i), want.velocity(i)) << i;
    EXPECT_EQ(got.angularVelocity(i), want.angularVelocity(i)) << i;
    EXPECT_EQ(got.radius(i), want.radius(i)) << i;
    EXPECT_EQ(got.species(i), want.species(i)) << i;
  }
}

/// The message of what `f` throws (InvalidArgument), or "" when it throws nothing.
template <class F>
std::string refusal(F&& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return {};
}

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

std::string replacedAll(std::string s, const std::string& from, const std::string& to) {
  for (auto at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size()))
    s.replace(at, from.size(), to);
  return s;
}

class Scratch : public ::testing::Test {
protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "electrodem_saved_XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    dir = tmpl;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  fs::path write(const std::string& name, const std::string& text) {
    std::ofstream(dir / name, std::ios::binary) << text;
    return dir / name;
  }
  fs::path dir;
};

} // namespace

// ------------------------------------------------------------ final.csv

TEST(FinalCsv, WhatTheRunWritesReadsBackBitForBit) {
  const System sys = sampleSystem();
  for (const bool images : {false, true}) {
    const std::string text = finalCsv(sys.particles(), images);
    const ParticleStore got =
        io::parseFinalCsv(text, "final.csv", sys.forceField().species(), 300.0, 3);
    expectSameState(got, sys.particles());
    EXPECT_LE(text.size(), io::maxFinalCsvBytes(3));
    // Line ends of a Windows editor are the same file.
    expectSameState(io::parseFinalCsv(replacedAll(text, "\n", "\r\n"), "final.csv",
                                      sys.forceField().species(), 300.0, {}),
                    sys.particles());
  }
}

// A run whose charges evolve writes a charge column last (after the image counts): read back
// bit for bit; a charge that is not a number is refused naming the column.
TEST(FinalCsv, TheChargeColumnReadsBackBitForBit) {
  System sys = sampleSystem();
  for (std::size_t i = 0; i < sys.particles().size(); ++i)
    sys.particles().setCharge(i, -1.2345678901234567e-14 * static_cast<double>(i + 1));
  const SpeciesTable& sp = sys.forceField().species();
  for (const bool images : {false, true}) {
    const std::string text = finalCsv(sys.particles(), images, true);
    EXPECT_NE(text.find(images ? "ix,iy,iz,charge\n" : "wz,charge\n"), std::string::npos) << text;
    const ParticleStore got = io::parseFinalCsv(text, "final.csv", sp, 300.0, 3);
    expectSameState(got, sys.particles());
    for (std::size_t i = 0; i < got.size(); ++i)
      EXPECT_EQ(got.charge(i), sys.particles().charge(i));
    EXPECT_LE(text.size(), io::maxFinalCsvBytes(3));
  }
  const std::string text = finalCsv(sys.particles(), false, true);
  const std::string bad = replaced(text, "-1.2345678901234567e-14\n", "inf\n");
  const std::string msg = refusal([&] { io::parseFinalCsv(bad, "f.csv", sp, 300.0, 3); });
  EXPECT_NE(msg.find("f.csv:2: column charge: not a finite number; got \"inf\""), std::string::npos)
      << msg;
  const std::string header = refusal(
      [&] { io::parseFinalCsv(replaced(text, ",charge\n", ",q\n"), "f.csv", sp, 300.0, 3); });
  EXPECT_NE(header.find("optionally followed by ,ix,iy,iz and by ,charge"), std::string::npos)
      << header;
}

TEST(FinalCsv, CutPaddedOrMiscountedFilesAreRefusedNamingTheLine) {
  const System sys = sampleSystem();
  const SpeciesTable& sp = sys.forceField().species();
  const std::string good = finalCsv(sys.particles());
  const std::string header = good.substr(0, good.find('\n') + 1);
  const std::string row2 = good.substr(good.find("2,1,"));
  struct Case {
    std::string text;
    std::optional<std::uint64_t> rows;
    std::string needle;
  };
  const std::vector<Case> cases{
      {"", 3, "f.csv: empty"},
      {good.substr(0, good.size() - 4), 3, "f.csv:4: the file ends inside a row"},
      {good.substr(0, good.size() - row2.size()) + "2", 3, "f.csv:4: the file ends inside a row"},
      {header, 3, "f.csv: 0 particle rows, but the run's record (run.json) counts 3"},
      {good.substr(0, good.size() - row2.size()), 3, "f.csv: 2 particle rows"},
      {good + row2, 3, "f.csv:5: more particle rows than the 3"},
      {good + row2, {}, "f.csv:5: id \"2\"; accepted: an integer above the previous row's id"},
      {"x,y,z,radius,species\n", {}, "f.csv:1: header \"x,y,z,radius,species\""},
      {replaced(good, "2,1,", "2,7,"), 3, "f.csv:4: species \"7\"; accepted: an index below 2"},
      {replaced(good, "2,1,", "2,1.5,"), 3, "f.csv:4: species \"1.5\""},
      {replaced(good, ",3,2,", ",nan,2,"), 3,
       "f.csv:4: column x: not a finite number; got \"nan\""},
      {replaced(good, ",3,2,", ",3,,2,"), 3, "f.csv:4: 13 cells; accepted: 12"},
      {replaced(good, ",3,2,", ",3\n,2,"), 3, "f.csv:4: 4 cells"},
      {replaced(good, "0.05,0.1,", "-0.05,0.1,"), 3, "f.csv:2: particle 0: radius"},
      {header + "\n", {}, "f.csv:2: 1 cells"},
  };
  for (const Case& c : cases) {
    const std::string msg = refusal([&] { io::parseFinalCsv(c.text, "f.csv", sp, 300.0, c.rows); });
    EXPECT_NE(msg.find(c.needle), std::string::npos) << "wanted: " << c.needle << "\ngot: " << msg;
  }
  // Without the run's count, a header alone is a state of no particles.
  EXPECT_EQ(io::parseFinalCsv(header, "f.csv", sp, 300.0, {}).size(), 0u);
}

TEST_F(Scratch, FinalCsvLargerThanTheRunsCountAllowsIsRefusedBeforeItIsRead) {
  const System sys = sampleSystem();
  const fs::path p = write("final.csv", finalCsv(sys.particles()));
  fs::resize_file(p, 200u << 20); // a sparse tail, as truncate -s writes it
  const std::string msg =
      refusal([&] { io::readFinalCsv(p, sys.forceField().species(), 300.0, 3); });
  EXPECT_NE(msg.find(p.string() + ": 209715200 bytes, more than the " +
                     std::to_string(io::maxFinalCsvBytes(3))),
            std::string::npos)
      << msg;
  // Without a count the size limit is the CSV reader's; the NUL tail is not a row.
  fs::resize_file(p, 1u << 20);
  EXPECT_NE(refusal([&] { io::readFinalCsv(p, sys.forceField().species(), 300.0, {}); }), "");
}

// ------------------------------------------------------------ VTP frames

TEST(VtpFrame, WhatTheRunWritesReadsBackBitForBit) {
  const System sys = sampleSystem();
  for (const FrameFields fields : {FrameFields{}, FrameFields{.ids = true, .images = true}}) {
    const std::string text = vtpFrame(sys, fields);
    const io::SavedState got = io::parseVtpFrame(text, "f.vtp", sys.forceField().species());
    expectSameState(got.particles, sys.particles());
    EXPECT_EQ(got.time, 0.125);
    EXPECT_EQ(io::vtpDeclaredPoints(text, text.size(), "f.vtp"), 3u);
  }
  const SpeciesTable sp = twoSpecies();
  const System empty(ParticleStore{}, sp, ForceModel{});
  EXPECT_EQ(io::parseVtpFrame(vtpFrame(empty), "f.vtp", sp).particles.size(), 0u);
}

TEST(VtpFrame, EveryFormatReadsBackBitForBit) {
  const System sys = sampleSystem();
  const SpeciesTable& sp = sys.forceField().species();
  for (const io::VtkFormat format : {io::VtkFormat::Base64, io::VtkFormat::Raw}) {
    for (const bool extra : {false, true}) {
      const std::string text =
          vtpFrame(sys, FrameFields{.ids = extra, .images = extra, .format = format});
      EXPECT_NE(text.find(std::string("<AppendedData encoding=\"") + io::vtkFormatName(format)),
                std::string::npos);
      EXPECT_EQ(text.find("format=\"ascii\">\n"), std::string::npos); // no inline point data
      const io::SavedState got = io::parseVtpFrame(text, "f.vtp", sp);
      expectSameState(got.particles, sys.particles());
      EXPECT_EQ(got.time, 0.125);
      EXPECT_EQ(io::vtpDeclaredPoints(text, text.size(), "f.vtp"), 3u);
    }
  }
}

TEST(VtpFrame, TheSpeciesNamesAreFieldDataAndMustBeTheScenarios) {
  const System sys = sampleSystem();
  const std::string text = vtpFrame(sys);
  // "a" is 97, "b" 98: each name's bytes, each ended by 0.
  EXPECT_NE(text.find("<Array type=\"String\" Name=\"species_names\" NumberOfTuples=\"2\" "
                      "format=\"ascii\">97 0 98 0</Array>"),
            std::string::npos);
  SpeciesTable other;
  other.add(Species{.name = "a"});
  other.add(Species{.name = "c"});
  const std::string msg = refusal([&] { io::parseVtpFrame(text, "f.vtp", other); });
  EXPECT_NE(msg.find("f.vtp:6: Array \"species_names\": NumberOfTuples 2, names (\"a\", \"b\"); "
                     "accepted: the scenario's species in order (\"a\", \"c\")"),
            std::string::npos)
      << msg;
  EXPECT_NE(refusal([&] {
              io::parseVtpFrame(replaced(text, ">97 0 98 0<", ">97 0 300 0<"), "f.vtp",
                                sys.forceField().species());
            }).find("\"300\" is not a byte"),
            std::string::npos);
}

TEST(VtpFrame, AppendedDataThatDisagreesWithItsTagsIsRefused) {
  const System sys = sampleSystem();
  const SpeciesTable& sp = sys.forceField().species();
  const std::string raw = vtpFrame(sys, FrameFields{.format = io::VtkFormat::Raw});
  const std::string b64 = vtpFrame(sys, FrameFields{.format = io::VtkFormat::Base64});
  const std::size_t data = raw.find('_', raw.find("<AppendedData")) + 1;
  std::string header = raw; // radius's block declares 25 bytes instead of 24
  header[data] = 25;
  std::string nan = raw; // radius[1] is NaN
  const double q = std::nan("");
  std::memcpy(&nan[data + 8 + 8], &q, sizeof q);
  struct Case {
    std::string text;
    std::string needle;
  };
  const std::vector<Case> cases{
      {header, "DataArray \"radius\": its block declares 25 bytes; accepted: 24"},
      {nan, "DataArray \"radius\": value 1 is not a finite number"},
      {replaced(raw, "offset=\"32\"", "offset=\"99999\""),
       "DataArray \"species\": offset 99999 leaves no block header"},
      {replaced(raw, "encoding=\"raw\"", "encoding=\"zlib\""),
       "AppendedData encoding \"zlib\"; accepted: raw or base64"},
      {replaced(raw, "type=\"Float64\" Name=\"radius\"", "type=\"Float128\" Name=\"radius\""),
       "DataArray \"radius\": type \"Float128\""},
      {replaced(raw, "offset=\"0\"/>", "offset=\"0\">"),
       "DataArray \"radius\" is not closed by />"},
      {replaced(raw, "   _", "   "), "AppendedData is not '_', its data and </AppendedData>"},
      {raw.substr(0, raw.find("<AppendedData")) + "</VTKFile>\n",
       "format \"appended\" but the frame has no AppendedData"},
      // Cut inside the points' block: the block runs past the data left.
      {raw.substr(0, raw.size() - 200) + "\n  </AppendedData>\n</VTKFile>\n", "runs past the"},
      {replaced(b64, "   _", "   _!"), "is not base64"},
      {b64.substr(0, b64.size() - 100) + "\n  </AppendedData>\n</VTKFile>\n", "runs past the"},
  };
  for (const Case& c : cases) {
    const std::string msg = refusal([&] { io::parseVtpFrame(c.text, "f.vtp", sp); });
    EXPECT_NE(msg.find("f.vtp"), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.needle), std::string::npos) << "wanted: " << c.needle << "\ngot: " << msg;
  }
}

TEST(VtpFrame, TheSizeBoundsHoldForTheLongestNumbers) {
  // Every double at its longest printed form (24 characters), ids and images on: the frame
  // still fits the bound vtpDeclaredPoints accepts, and a frame of short numbers its floor.
  const SpeciesTable sp = twoSpecies();
  for (const double x : {-2.2250738585072014e-308, 0.0}) {
    ParticleStore ps;
    for (int i = 0; i < 200; ++i)
      ps.add({{x, x, x}, {x, x, x}, {x, x, x}, x == 0.0 ? 1.0 : 1.2345678901234567e-100, 1}, sp);
    const System sys(std::move(ps), sp, ForceModel{});
    for (const io::VtkFormat f :
         {io::VtkFormat::Ascii, io::VtkFormat::Base64, io::VtkFormat::Raw}) {
      const std::string text = vtpFrame(sys, FrameFields{.ids = true, .images = true, .format = f});
      EXPECT_EQ(io::vtpDeclaredPoints(text, text.size(), "f.vtp"), 200u) << text.size();
    }
  }
}

TEST(VtpFrame, DeclaredSizesThatDisagreeWithTheArraysOrTheFileAreRefused) {
  const System sys = sampleSystem();
  const SpeciesTable& sp = sys.forceField().species();
  const std::string good = vtpFrame(sys);
  const std::string pts = "NumberOfPoints=\"3\"";
  struct Case {
    std::string text;
    std::string needle;
  };
  const std::vector<Case> cases{
      {replaced(good, pts, "NumberOfPoints=\"-5\""), "Piece NumberOfPoints \"-5\" is not a count"},
      {replaced(good, pts, "NumberOfPoints=\"1e12\""), "Piece NumberOfPoints \"1e12\""},
      {replaced(good, pts, "NumberOfPoints=\"99999999999999999999\""), "is not a count"},
      {replaced(good, pts, "NumberOfPoints=\"4\""), "NumberOfPoints 4 but NumberOfVerts 3"},
      {replacedAll(good, "\"3\"", "\"1000000000000\""),
       "Piece NumberOfPoints 1000000000000 needs at least 32000000000000 bytes"},
      {replacedAll(good, "\"3\"", "\"4\""), "DataArray \"radius\": 3 values; accepted: 4"},
      {replacedAll(good, "\"3\"", "\"2\""), "DataArray \"radius\": more than 2 values"},
      {good.substr(0, good.size() / 2), "does not end with </VTKFile>"},
      {good + std::string(100, '\0'), "does not end with </VTKFile>"},
      {replaced(good, "0.125", "nan"), "DataArray \"TimeValue\": value 0 is not a finite number"},
      {replaced(good, "Name=\"charge\"", "Name=\"radius\""), "DataArray \"radius\" a second time"},
      {replaced(good, "Name=\"velocity\"", "Name=\"speed\""), "no DataArray \"velocity\""},
      {replaced(good, "format=\"ascii\">\n0.05", "format=\"binary\">\n0.05"), "format \"binary\""},
      {replaced(good, ">\n0 1 1\n", ">\n0 0.5 1\n"), "point 1: species 0.5"},
      {replaced(good, ">\n0 1 1\n", ">\n0 2 1\n"), "point 1: species 2"},
      {replaced(good, "</DataArray>\n        <DataArray type=\"UInt32\" Name=\"species\"",
                "<DataArray type=\"UInt32\" Name=\"species\""),
       "DataArray \"radius\" is not closed by </DataArray>"},
      {"<VTKFile type=\"PolyData\">", "no <VTKFile type=\"PolyData\"> and <Piece ...> tags"},
  };
  for (const Case& c : cases) {
    const std::string msg = refusal([&] { io::parseVtpFrame(c.text, "f.vtp", sp); });
    EXPECT_NE(msg.find("f.vtp"), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.needle), std::string::npos) << "wanted: " << c.needle << "\ngot: " << msg;
  }
  // A frame padded (a sparse 200 MB file) is refused from its head and its size alone.
  const std::string msg = refusal([&] { io::vtpDeclaredPoints(good, 200u << 20, "f.vtp"); });
  EXPECT_NE(msg.find("f.vtp: 209715200 bytes, more than the 10472 a frame of 3 points"),
            std::string::npos)
      << msg;
}

TEST_F(Scratch, SparseFrameIsRefusedFromItsHead) {
  const System sys = sampleSystem();
  const fs::path p = write("frame_0001.vtp", vtpFrame(sys));
  fs::resize_file(p, 200u << 20);
  EXPECT_NE(refusal([&] {
              io::readVtpFrame(p, sys.forceField().species());
            }).find(p.string() + ": 209715200 bytes"),
            std::string::npos);
}

// ------------------------------------------------------------ frames.pvd, run.json

TEST(Pvd, WhatTheRunWritesReadsBackAndABrokenOneIsRefused) {
  const std::vector<std::pair<double, std::string>> frames{{0.0, "frames/frame_0000.vtp"},
                                                           {0.1, "frames/frame_0001.vtp"},
                                                           {0.2, "frames/frame_0002.vtp"}};
  const std::string good = pvdCollection(frames);
  EXPECT_EQ(io::parsePvd(good, "f.pvd"), frames);
  EXPECT_TRUE(io::parsePvd(pvdCollection({}), "f.pvd").empty());
  for (const auto& [text, needle] : std::vector<std::pair<std::string, std::string>>{
           {good.substr(0, good.size() - 30), "f.pvd: not a whole VTK collection"},
           {replaced(good, "frame_0001", "frame_0002"),
            "f.pvd:5: DataSet 1: file \"frames/frame_0002.vtp\"; accepted: frames/frame_0001.vtp"},
           {replaced(good, "timestep=\"0.1\"", "timestep=\"x\""), "DataSet 1: timestep \"x\""},
       }) {
    const std::string msg = refusal([&] { io::parsePvd(text, "f.pvd"); });
    EXPECT_NE(msg.find(needle), std::string::npos) << "wanted: " << needle << "\ngot: " << msg;
  }
}

TEST(RunRecord, TheTimeAndTheParticleCountOfRunJson) {
  const System sys = sampleSystem();
  RunInfo info;
  info.simulatedTime = 0.125;
  const std::string bare = runJson(info);
  info.deposit = depositJson(computeDeposit(sys), {"a", "b"});
  const std::string full = runJson(info);
  const io::RunRecord r = io::parseRunRecord(full, "run.json");
  EXPECT_EQ(r.simulatedTime, 0.125);
  EXPECT_EQ(r.particles, 3u);
  EXPECT_EQ(io::parseRunRecord(bare, "run.json").particles, std::nullopt);
  for (const auto& [text, needle] : std::vector<std::pair<std::string, std::string>>{
           {full.substr(0, full.size() / 2), "run.json: not a whole JSON object"},
           {replaced(full, "\"simulated_time_s\": 0.125", "\"simulated_time_s\": -1"),
            "simulated_time_s \"-1\""},
           {replaced(full, "\"in_flight\": 3", "\"in_flight\": 3.5"), "deposit.in_flight \"3.5\""},
       }) {
    const std::string msg = refusal([&] { io::parseRunRecord(text, "run.json"); });
    EXPECT_NE(msg.find(needle), std::string::npos) << "wanted: " << needle << "\ngot: " << msg;
  }
}
