// Unit tests of the output files : atomic writes, timeseries.csv, VTK
// frames and collection, final.csv round trip, run.json.
#include "electrodem/io/output.hpp"
#include "electrodem/system/system.hpp"

#include <gtest/gtest.h>

#include <charconv>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

using namespace electrodem;
namespace fs = std::filesystem;

namespace {

/// A fresh empty directory per test, removed afterwards.
class TempDir {
public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "electrodem_out_XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

private:
  fs::path path_;
};

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream in(s);
  while (std::getline(in, cur, sep)) out.push_back(cur);
  return out;
}

double parseDouble(const std::string& s) {
  double v = 0;
  const auto res = std::from_chars(s.data(), s.data() + s.size(), v);
  EXPECT_EQ(res.ec, std::errc{}) << s;
  EXPECT_EQ(res.ptr, s.data() + s.size()) << s;
  return v;
}

std::size_t entriesIn(const fs::path& dir) {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

/// Three particles with awkward doubles; 0 and 1 touch, 2 touches the wall z = 0.
System sampleSystem() {
  SpeciesTable sp;
  sp.add(Species{});
  sp.add(Species{});
  ParticleStore ps;
  ps.add({{0.1, 1.0 / 3.0, 1.0}, {1e-300, -2.5, 0.1}, {0.0, 3.0, -1.0 / 7.0}, 0.05, 0, 1e-7}, sp);
  ps.add({{0.1 + 0.09, 1.0 / 3.0, 1.0}, {}, {}, 0.05, 1, -2e-7}, sp);
  ps.add({{3.0, 2.0, 0.0499999999999}, {0.3, 0.2, -0.1}, {}, 0.05 * 1.1, 1}, sp);
  ForceModel m;
  m.gravity.g = {}; // none (the core default is the paper's -9.81 m/s^2)
  m.walls.push_back(Wall{.plane = Plane{.point = {0.0, 0.0, 0.0}, .normal = {0.0, 0.0, 1.0}}});
  System sys(std::move(ps), sp, m);
  sys.setTime(0.125);
  return sys;
}

// ------------------------------------------------------------ atomic write

TEST(AtomicWrite, CreatesAndReplacesWithoutLeftovers) {
  TempDir d;
  const fs::path p = d.path() / "a.txt";
  writeFileAtomically(p, "first version, rather long\n");
  EXPECT_EQ(readFile(p), "first version, rather long\n");
  writeFileAtomically(p, "second\n");
  EXPECT_EQ(readFile(p), "second\n");
  writeFileAtomically(p, "");
  EXPECT_EQ(readFile(p), "");
  EXPECT_EQ(entriesIn(d.path()), 1u); // no temporary file left behind
}

TEST(AtomicWrite, FailureNamesPathAndKeepsTarget) {
  TempDir d;
  const fs::path missing = d.path() / "no_such_dir" / "x.csv";
  try {
    writeFileAtomically(missing, "data");
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(missing.string()), std::string::npos) << msg;
    EXPECT_NE(msg.find("No such file"), std::string::npos) << msg;
  }
  // Renaming onto a directory fails: the directory (the "target") stays, no temp remains.
  const fs::path target = d.path() / "target";
  fs::create_directory(target);
  EXPECT_THROW(writeFileAtomically(target, "data"), std::runtime_error);
  EXPECT_TRUE(fs::is_directory(target));
  EXPECT_EQ(entriesIn(d.path()), 1u);
}

// ------------------------------------------------------------ time series

TEST(TimeSeries, HeaderRowsAndFlushPoints) {
  TempDir d;
  const fs::path p = d.path() / "timeseries.csv";
  StepRecord rec;
  rec.t = 0.1;
  rec.dt = 1e-4;
  rec.sweeps = 3;
  rec.error = 2.5e-9;
  rec.restarts = 1;
  rec.kineticTranslational = 0.5;
  rec.kineticRotational = 0.25;
  Observables obs;
  obs.contacts = 4;
  obs.bonds = 2;
  obs.clusters = 7;
  obs.substrateContacts = 1;
  obs.largestEps = 0.0125;
  obs.clustersAtLeast20 = 0;
  {
    TimeSeriesWriter w(p, 1e9); // no automatic flush
    w.append(1, rec, obs);
    EXPECT_FALSE(fs::exists(p)); // nothing flushed yet
    w.flush();
    rec.t = 0.2;
    w.append(2, rec, obs);
    // "Crash" before the next flush: the file holds the first row, complete.
    const auto lines = split(readFile(p), '\n');
    ASSERT_EQ(lines.size(), 2u);
    EXPECT_EQ(lines[0], TimeSeriesWriter::header());
    EXPECT_EQ(lines[1], "1,0.1,1e-04,3,2.5e-09,1,0.5,0.25,4,2,7,1,0.0125,0");
  } // destructor flushes
  const auto lines = split(readFile(p), '\n');
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(split(lines[0], ',').size(), split(lines[2], ',').size());
  EXPECT_EQ(split(lines[0], ',').size(), 14u);
  EXPECT_EQ(lines[2].substr(0, 6), "2,0.2,");
  EXPECT_EQ(entriesIn(d.path()), 1u);
}

TEST(TimeSeries, AutoFlushEveryRowWhenIntervalZero) {
  TempDir d;
  const fs::path p = d.path() / "ts.csv";
  TimeSeriesWriter w(p, 0.0);
  for (std::size_t k = 1; k <= 3; ++k) {
    w.append(k, StepRecord{}, Observables{});
    EXPECT_EQ(split(readFile(p), '\n').size(), k + 1);
  }
}

// ------------------------------------------------------------ VTK

/// Tiny structural parse of a .vtp: each DataArray's name, components and value count.
struct ArrayInfo {
  int components = 1;
  std::size_t values = 0;
};
/// Value of attribute key="..." inside a tag's attribute text; empty when absent.
std::string attribute(const std::string& attrs, const std::string& key) {
  const std::string open = " " + key + "=\"";
  const auto a = attrs.find(open);
  if (a == std::string::npos) return {};
  const auto b = attrs.find('"', a + open.size());
  return attrs.substr(a + open.size(), b - a - open.size());
}

/// (attributes, body) of every <DataArray ...>body</DataArray> in document order.
std::vector<std::pair<std::string, std::string>> dataArrays(const std::string& xml) {
  std::vector<std::pair<std::string, std::string>> out;
  std::size_t pos = 0;
  while ((pos = xml.find("<DataArray", pos)) != std::string::npos) {
    const auto tagEnd = xml.find('>', pos);
    const auto close = xml.find("</DataArray>", tagEnd);
    EXPECT_NE(close, std::string::npos);
    out.emplace_back(xml.substr(pos + 10, tagEnd - pos - 10),
                     xml.substr(tagEnd + 1, close - tagEnd - 1));
    pos = close;
  }
  return out;
}

std::vector<std::string> tokens(const std::string& body) {
  std::vector<std::string> out;
  std::istringstream in(body);
  std::string tok;
  while (in >> tok) out.push_back(tok);
  return out;
}

std::map<std::string, ArrayInfo> parseArrays(const std::string& xml) {
  std::map<std::string, ArrayInfo> out;
  for (const auto& [attrs, body] : dataArrays(xml)) {
    const std::string name = attribute(attrs, "Name");
    EXPECT_FALSE(name.empty()) << attrs;
    ArrayInfo info;
    const std::string comps = attribute(attrs, "NumberOfComponents");
    if (!comps.empty()) info.components = std::stoi(comps);
    for (const auto& tok : tokens(body)) {
      parseDouble(tok);
      ++info.values;
    }
    out[name] = info;
  }
  return out;
}

/// The whitespace-separated values of the array called name.
std::vector<std::string> arrayValues(const std::string& xml, const std::string& name) {
  for (const auto& [attrs, body] : dataArrays(xml))
    if (attribute(attrs, "Name") == name) return tokens(body);
  ADD_FAILURE() << "no array " << name;
  return {};
}

TEST(Vtp, AllArraysHaveOneTuplePerParticle) {
  System sys = sampleSystem();
  const std::string xml = vtpFrame(sys);
  EXPECT_NE(xml.find("NumberOfPoints=\"3\""), std::string::npos);
  EXPECT_NE(xml.find("NumberOfVerts=\"3\""), std::string::npos);
  const auto arrays = parseArrays(xml);
  const std::map<std::string, int> expected = {
      {"radius", 1}, {"species", 1},      {"velocity", 3}, {"angular_velocity", 3},
      {"charge", 1}, {"contacts", 1},     {"bonds", 1},    {"cluster_id", 1},
      {"Points", 3}, {"connectivity", 1}, {"offsets", 1}};
  for (const auto& [name, comps] : expected) {
    ASSERT_TRUE(arrays.count(name)) << name;
    EXPECT_EQ(arrays.at(name).components, comps) << name;
    EXPECT_EQ(arrays.at(name).values, 3u * static_cast<std::size_t>(comps)) << name;
  }
  ASSERT_TRUE(arrays.count("TimeValue"));
  EXPECT_EQ(arrays.at("TimeValue").values, 1u);
  // Point data carries the analysis: 0 and 1 touch (one cluster), 2 touches the wall.
  EXPECT_EQ(arrayValues(xml, "contacts"), (std::vector<std::string>{"1", "1", "1"}));
  EXPECT_EQ(arrayValues(xml, "cluster_id"), (std::vector<std::string>{"0", "0", "1"}));
  EXPECT_EQ(arrayValues(xml, "species"), (std::vector<std::string>{"0", "1", "1"}));
}

TEST(Vtp, EmptySystemAndMismatchedAnalysis) {
  SpeciesTable sp;
  sp.add(Species{});
  System empty(ParticleStore{}, sp, ForceModel{});
  EXPECT_NE(vtpFrame(empty).find("NumberOfPoints=\"0\""), std::string::npos);
  System sys = sampleSystem();
  EXPECT_THROW(vtpFrame(sys, StateAnalysis{}), std::invalid_argument);
}

TEST(Pvd, ListsFilesWithTimes) {
  const std::string pvd = pvdCollection(
      {{0.0, "frames/frame_0000.vtp"}, {0.5, "frames/frame_0001.vtp"}, {1.0 / 7.0, "a&b.vtp"}});
  EXPECT_NE(pvd.find("type=\"Collection\""), std::string::npos);
  std::vector<std::pair<double, std::string>> got;
  for (std::size_t pos = 0; (pos = pvd.find("<DataSet", pos)) != std::string::npos; ++pos) {
    const std::string attrs = pvd.substr(pos + 8, pvd.find("/>", pos) - pos - 8);
    got.emplace_back(parseDouble(attribute(attrs, "timestep")), attribute(attrs, "file"));
  }
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0], (std::pair<double, std::string>{0.0, "frames/frame_0000.vtp"}));
  EXPECT_EQ(got[1], (std::pair<double, std::string>{0.5, "frames/frame_0001.vtp"}));
  EXPECT_EQ(got[2], (std::pair<double, std::string>{1.0 / 7.0, "a&amp;b.vtp"}));
}

TEST(FrameSeries, WritesFramesAndCollection) {
  TempDir d;
  System sys = sampleSystem();
  FrameSeriesWriter w(d.path());
  EXPECT_EQ(frameFileName(3), "frame_0003.vtp");
  EXPECT_EQ(frameFileName(12345), "frame_12345.vtp");
  w.write(sys, analyze(sys));
  sys.setTime(0.25);
  const fs::path second = w.write(sys, analyze(sys));
  EXPECT_EQ(second, d.path() / "frames" / "frame_0001.vtp");
  EXPECT_TRUE(fs::exists(d.path() / "frames" / "frame_0000.vtp"));
  const std::string pvd = readFile(d.path() / "frames.pvd");
  EXPECT_NE(pvd.find("timestep=\"0.125\" group=\"\" part=\"0\" file=\"frames/frame_0000.vtp\""),
            std::string::npos);
  EXPECT_NE(pvd.find("timestep=\"0.25\" group=\"\" part=\"0\" file=\"frames/frame_0001.vtp\""),
            std::string::npos);
  EXPECT_EQ(entriesIn(d.path()), 2u);
  EXPECT_EQ(entriesIn(d.path() / "frames"), 2u);
}

// ------------------------------------------------------------ final.csv, run.json

TEST(FinalCsv, RoundTripsExactly) {
  System sys = sampleSystem();
  const ParticleStore& s = sys.particles();
  const auto lines = split(finalCsv(s), '\n');
  ASSERT_EQ(lines.size(), s.size() + 1);
  EXPECT_EQ(lines[0], "id,species,radius,x,y,z,vx,vy,vz,wx,wy,wz");
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto f = split(lines[i + 1], ',');
    ASSERT_EQ(f.size(), 12u);
    EXPECT_EQ(f[0], std::to_string(i));
    EXPECT_EQ(f[1], std::to_string(s.species(i)));
    EXPECT_EQ(parseDouble(f[2]), s.radius(i));
    const Vec3 r{parseDouble(f[3]), parseDouble(f[4]), parseDouble(f[5])};
    const Vec3 v{parseDouble(f[6]), parseDouble(f[7]), parseDouble(f[8])};
    const Vec3 w{parseDouble(f[9]), parseDouble(f[10]), parseDouble(f[11])};
    // Exact equality: shortest round-trip formatting loses nothing.
    EXPECT_EQ(r.x, s.position(i).x);
    EXPECT_EQ(r.y, s.position(i).y);
    EXPECT_EQ(r.z, s.position(i).z);
    EXPECT_EQ(v.x, s.velocity(i).x);
    EXPECT_EQ(v.y, s.velocity(i).y);
    EXPECT_EQ(v.z, s.velocity(i).z);
    EXPECT_EQ(w.x, s.angularVelocity(i).x);
    EXPECT_EQ(w.y, s.angularVelocity(i).y);
    EXPECT_EQ(w.z, s.angularVelocity(i).z);
  }
}

TEST(RunJson, FieldsAndEscaping) {
  RunInfo info;
  info.version = "0.1.0";
  info.gitCommit = "abc123";
  info.scenario = "scen\"arios\\ex4";
  info.start = std::chrono::system_clock::time_point{} + std::chrono::seconds(1'800'000'000);
  info.wallSeconds = 12.5;
  info.simulatedTime = 1.0;
  info.steps = 1000;
  info.restarts = 3;
  info.exitCode = 3;
  info.exitStatus = "numerical failure";
  info.message = "line1\nline2";
  const std::string j = runJson(info);
  EXPECT_NE(j.find("\"version\": \"0.1.0\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"git_commit\": \"abc123\""), std::string::npos);
  EXPECT_NE(j.find("\"scenario\": \"scen\\\"arios\\\\ex4\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"start_time\": \"2027-01-15T08:00:00Z\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"wall_time_s\": 12.5"), std::string::npos);
  EXPECT_NE(j.find("\"steps\": 1000"), std::string::npos);
  EXPECT_NE(j.find("\"restarts\": 3"), std::string::npos);
  EXPECT_NE(j.find("\"exit_code\": 3"), std::string::npos);
  EXPECT_NE(j.find("\"exit_status\": \"numerical failure\""), std::string::npos);
  EXPECT_NE(j.find("\"message\": \"line1\\nline2\"\n}"), std::string::npos) << j;
  info.wallSeconds = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(runJson(info).find("\"wall_time_s\": null"), std::string::npos);
}

} // namespace
