// Unit tests of the output folder: the lock against a second writer, the names of
// this program's own temporary files and their removal, the checks before the run.
#include "electrodem/core/error.hpp"
#include "electrodem/io/output.hpp"
#include "electrodem/io/output_folder.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <unistd.h>

using namespace electrodem;
namespace fs = std::filesystem;

namespace {

class OutputFolder : public ::testing::Test {
protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "electrodem_folder_XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    dir = tmpl;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  void touch(const fs::path& p) { std::ofstream(p) << "x"; }
  fs::path dir;
};

std::string messageOf(const fs::path& dir) {
  try {
    OutputFolderLock second(dir, "--out");
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return {};
}

} // namespace

TEST_F(OutputFolder, SecondLockIsRefusedNamingFolderAndPidUntilTheFirstIsReleased) {
  {
    // flock belongs to the open file description: a second open in the same process
    // conflicts as a second process would.
    OutputFolderLock first(dir, "--out");
    const std::string msg = messageOf(dir);
    EXPECT_NE(msg.find(dir.string()), std::string::npos) << msg;
    EXPECT_NE(msg.find("in use by another electrodem run (pid " + std::to_string(::getpid())),
              std::string::npos)
        << msg;
  }
  EXPECT_EQ(messageOf(dir), "") << "the lock outlived its holder";
  EXPECT_TRUE(fs::exists(dir / kLockFileName)); // kept: removing a lock file races
}

TEST_F(OutputFolder, WaitingLockTakesTheFolderWhenItsHolderLetsGo) {
  using namespace std::chrono_literals;
  std::optional<OutputFolderLock> first(std::in_place, dir, "--out");
  std::thread release([&] {
    std::this_thread::sleep_for(200ms);
    first.reset();
  });
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_NO_THROW(OutputFolderLock(dir, "sweep point", 10s));
  release.join();
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 150ms);
}

TEST_F(OutputFolder, WaitingLockStillHeldSaysHowLongItWaitedAndAStopEndsTheWait) {
  using namespace std::chrono_literals;
  const OutputFolderLock first(dir, "--out");
  try {
    OutputFolderLock second(dir, "sweep point", 100ms);
    ADD_FAILURE() << "taken while held";
  } catch (const InvalidArgument& e) {
    const std::string msg = e.what();
    EXPECT_NE(
        msg.find("(pid " + std::to_string(::getpid()) + ", still holding it after waiting 0.1 s)"),
        std::string::npos)
        << msg;
  }
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_THROW(OutputFolderLock(dir, "sweep point", 60s, [] { return true; }), InvalidArgument);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 5s);
}

TEST_F(OutputFolder, ReadersShareTheLockAndNoWriterIsLetInBesideThem) {
  const auto shared = OutputFolderLock::Mode::Shared;
  auto refused = [&](OutputFolderLock::Mode mode) {
    try {
      OutputFolderLock other(dir, mode == shared ? "analyze" : "--resume", mode);
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  {
    OutputFolderLock writer(dir, "--out");
    const std::string msg = refused(shared);
    EXPECT_NE(msg.find("analyze " + dir.string() +
                       ": the output folder is being written by an electrodem run (pid " +
                       std::to_string(::getpid()) + ")"),
              std::string::npos)
        << msg;
  }
  {
    OutputFolderLock reader(dir, "analyze", shared);
    OutputFolderLock second(dir, "analyze", shared); // readers read along
    const std::string msg = refused(OutputFolderLock::Mode::Exclusive);
    EXPECT_NE(msg.find("--resume " + dir.string() +
                       ": the output folder is being read by `electrodem analyze`"),
              std::string::npos)
        << msg;
  }
  EXPECT_EQ(refused(OutputFolderLock::Mode::Exclusive), "") << "the readers' lock outlived them";
}

TEST_F(OutputFolder, LockInAFolderThatIsNotThereIsBadInput) {
  EXPECT_THROW(OutputFolderLock(dir / "absent", "--resume"), InvalidArgument);
}

TEST_F(OutputFolder, OwnTemporaryNamesAreExactlyTheWritersPatterns) {
  // writeFileAtomically's mkstemp names, the old fixed PNG name, the write test.
  for (const char* n : {".timeseries.csv.tmp.AbC123", ".frame_0001.vtp.tmp.x1y2z3",
                        ".checkpoint_000000000400.edc.tmp.QQQQQQ", "frame_0000.png.tmp",
                        ".electrodem-write-test", "..electrodem-write-test.tmp.a1b2c3"})
    EXPECT_TRUE(isOwnTemporaryName(n)) << n;
  for (const char* n : {"timeseries.csv", "notes.tmp", ".mine.tmp.toolong", ".x.tmp.abc-12",
                        "timeseries.csv.tmp.AbC123", ".png.tmp", ".tmp.AbC123", "final.csv"})
    EXPECT_FALSE(isOwnTemporaryName(n)) << n;
}

TEST_F(OutputFolder, StaleTemporariesAreRemovedInTheThreeFoldersOnly) {
  fs::create_directories(dir / "frames");
  fs::create_directories(dir / "checkpoints");
  fs::create_directories(dir / "elsewhere");
  touch(dir / ".timeseries.csv.tmp.AbC123");
  touch(dir / "frames" / ".frame_0001.vtp.tmp.x1y2z3");
  touch(dir / "checkpoints" / ".checkpoint_1.edc.tmp.QQQQQQ");
  touch(dir / "elsewhere" / ".user.csv.tmp.AbC123"); // not a folder this program writes
  touch(dir / "notes.tmp");
  touch(dir / "final.csv");
  fs::create_symlink(dir / "final.csv", dir / ".link.csv.tmp.ZZZZZZ"); // a link is not ours
  EXPECT_EQ(removeStaleTemporaries(dir).size(), 3u);
  EXPECT_FALSE(fs::exists(dir / ".timeseries.csv.tmp.AbC123"));
  EXPECT_FALSE(fs::exists(dir / "frames" / ".frame_0001.vtp.tmp.x1y2z3"));
  EXPECT_FALSE(fs::exists(dir / "checkpoints" / ".checkpoint_1.edc.tmp.QQQQQQ"));
  EXPECT_TRUE(fs::exists(dir / "elsewhere" / ".user.csv.tmp.AbC123"));
  EXPECT_TRUE(fs::exists(dir / "notes.tmp"));
  EXPECT_TRUE(fs::exists(dir / "final.csv"));
  EXPECT_TRUE(fs::is_symlink(dir / ".link.csv.tmp.ZZZZZZ"));
}

TEST_F(OutputFolder, CreateRefusesADanglingLinkAndAFileWhereFramesGo) {
  fs::create_symlink(dir / "nowhere", dir / "dangling");
  try {
    createOutputFolder(dir / "dangling", "--out");
    FAIL() << "a dangling link was accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("which does not exist"), std::string::npos) << e.what();
  }
  fs::create_directories(dir / "run");
  touch(dir / "run" / "frames");
  EXPECT_THROW(createOutputFolder(dir / "run", "--out"), InvalidArgument);
  createOutputFolder(dir / "new" / "run", "--out");
  EXPECT_TRUE(fs::is_directory(dir / "new" / "run"));
}

TEST_F(OutputFolder, WritableCheckCreatesFramesAndLeavesNoTestFile) {
  std::optional<OutputFolderLock> lock;
  lock.emplace(dir, "--out");
  checkOutputFolderWritable(dir, "--out", *lock);
  EXPECT_TRUE(fs::is_directory(dir / "frames"));
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_TRUE(e.path().filename() == kLockFileName || e.path().filename() == "frames")
        << e.path();
}
