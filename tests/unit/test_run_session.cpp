// The run driver's facade (driver/run_session.hpp) as a second front end calls it:
// a parsed scenario with overrides, the hooks (progress, frames, a stop request), the result,
// and bad input thrown before anything is written.
#include "electrodem/core/error.hpp"
#include "electrodem/driver/run_session.hpp"
#include "electrodem/io/scenario.hpp"

#include <gtest/gtest.h>

#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

using namespace electrodem;
namespace fs = std::filesystem;

namespace {

// Two spheres, no gravity: one at rest, one drifting along x.
const std::string kScenario = R"([scenario]
name = "drift"
duration = 0.01
output_interval = 0.005
[[species]]
name = "binder"
[[particles.inline]]
position = [0.0, 0.0, 0.0]
radius = 0.05
species = "binder"
[[particles.inline]]
position = [0.5, 0.0, 0.0]
velocity = [1.0, 0.0, 0.0]
radius = 0.05
species = "binder"
[gravity]
g = [0.0, 0.0, 0.0]
)";

class RunSession : public ::testing::Test {
protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "electrodem_session_XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    dir = tmpl;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  static std::string read(const fs::path& p) {
    std::ifstream in(p);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }
  fs::path dir;
};

} // namespace

TEST_F(RunSession, RunsAParsedScenarioWithOverridesAndCallsTheHooks) {
  driver::RunRequest req;
  req.parsed = io::parseScenario(kScenario, "drift.toml");
  req.overrides = {"scenario.duration=0.02"};
  req.out = (dir / "out").string();
  req.quiet = true;
  std::size_t steps = 0, frames = 0;
  double duration = 0.0;
  driver::RunHooks hooks;
  hooks.progress = [&](const StepRecord&, double) { ++steps; };
  hooks.frame = [&](const System&, std::size_t index) { EXPECT_EQ(index, frames++); };
  hooks.started = [&](double d) { duration = d; };
  const driver::RunResult r = driver::runScenario(req, hooks);
  EXPECT_EQ(r.exitCode, driver::kExitOk);
  EXPECT_EQ(r.status, "success");
  EXPECT_EQ(r.time, 0.02); // the override took
  EXPECT_EQ(duration, 0.02);
  EXPECT_EQ(r.frames, 5u);
  EXPECT_EQ(frames, 5u);
  EXPECT_EQ(r.steps, steps);
  EXPECT_GT(steps, 0u);
  EXPECT_EQ(r.out, dir / "out");
  EXPECT_NE(r.summary.find("drift: t = 0.02 s, "), std::string::npos) << r.summary;
  for (const char* f : {"timeseries.csv", "final.csv", "montage.png", "run.json", "frames.pvd",
                        "scenario.resolved.toml", "frames/frame_0004.vtp", "frames/frame_0004.png"})
    EXPECT_TRUE(fs::is_regular_file(dir / "out" / f)) << f;
  EXPECT_NE(read(dir / "out" / "scenario.resolved.toml").find("duration = 0.02"),
            std::string::npos);
  EXPECT_NE(read(dir / "out" / "run.json").find("\"scenario\": \"drift.toml\""), std::string::npos);
}

TEST_F(RunSession, AStopRequestKeepsTheOutputsAndACheckpointToResumeFrom) {
  driver::RunRequest req;
  req.parsed = io::parseScenario(kScenario, "drift.toml");
  req.out = (dir / "out").string();
  req.quiet = true;
  std::size_t steps = 0;
  driver::RunHooks hooks;
  hooks.progress = [&](const StepRecord&, double) { ++steps; };
  hooks.stopRequested = [&] { return steps == 3; };
  hooks.stopSignal = [] { return SIGTERM; };
  const driver::RunResult r = driver::runScenario(req, hooks);
  EXPECT_EQ(r.exitCode, 128 + SIGTERM);
  EXPECT_EQ(r.status, "interrupted");
  EXPECT_EQ(r.message, "SIGTERM");
  EXPECT_EQ(r.steps, 3u);
  EXPECT_TRUE(r.summary.empty());
  EXPECT_TRUE(fs::is_regular_file(dir / "out" / "checkpoints" / "checkpoint_000000000003.edc"));
  // The resumed run ends where an uninterrupted one does.
  driver::RunRequest resume;
  resume.resume = (dir / "out").string();
  resume.quiet = true;
  const driver::RunResult done = driver::runScenario(resume);
  EXPECT_EQ(done.exitCode, driver::kExitOk);
  EXPECT_EQ(done.time, 0.01);
  driver::RunRequest whole;
  whole.parsed = io::parseScenario(kScenario, "drift.toml");
  whole.out = (dir / "whole").string();
  whole.quiet = true;
  const driver::RunResult ref = driver::runScenario(whole);
  EXPECT_EQ(done.steps, ref.steps);
  EXPECT_EQ(read(dir / "out" / "final.csv"), read(dir / "whole" / "final.csv"));
  EXPECT_EQ(read(dir / "out" / "timeseries.csv"), read(dir / "whole" / "timeseries.csv"));
}

TEST_F(RunSession, BadInputThrowsBeforeAnythingIsWritten) {
  driver::RunRequest both;
  both.scenario = "drift.toml";
  both.parsed = io::parseScenario(kScenario, "drift.toml");
  both.out = (dir / "both").string();
  EXPECT_THROW(driver::runScenario(both), InvalidArgument);
  driver::RunRequest none;
  none.out = (dir / "none").string();
  EXPECT_THROW(driver::runScenario(none), InvalidArgument);
  driver::RunRequest badSet;
  badSet.parsed = io::parseScenario(kScenario, "drift.toml");
  badSet.overrides = {"scenario.duration=-1"};
  badSet.out = (dir / "bad").string();
  EXPECT_THROW(driver::runScenario(badSet), InvalidArgument);
  driver::RunRequest badEvery;
  badEvery.parsed = io::parseScenario(kScenario, "drift.toml");
  badEvery.checkpointEvery = "0s";
  badEvery.out = (dir / "every").string();
  EXPECT_THROW(driver::runScenario(badEvery), InvalidArgument);
  for (const char* d : {"both", "none", "bad", "every"}) EXPECT_FALSE(fs::exists(dir / d)) << d;
  EXPECT_EQ(driver::checkCheckpointEvery("10min"), "");
  EXPECT_NE(driver::checkCheckpointEvery("0.5s5").find("accepted"), std::string::npos);
}
