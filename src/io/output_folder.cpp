#include "electrodem/io/output_folder.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/io/checkpoint.hpp"
#include "electrodem/io/output.hpp"
#include "electrodem/io/saved_run.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <string_view>
#include <sys/file.h>
#include <thread>
#include <unistd.h>

namespace electrodem {

namespace fs = std::filesystem;

namespace {

constexpr std::string_view kWriteTest = ".electrodem-write-test";

std::string reason(int err) {
  return std::strerror(err);
}

/// A folder that must be a folder if it is there (a symbolic link to one is fine).
void requireFolderIfPresent(const fs::path& p, const std::string& option, const fs::path& dir) {
  std::error_code ec;
  const fs::file_status link = fs::symlink_status(p, ec);
  if (ec || link.type() == fs::file_type::not_found) return;
  const fs::file_status target = fs::status(p, ec);
  if (ec)
    throw InvalidArgument(option + " " + dir.string() + ": " + p.string() + " cannot be reached: " +
                          ec.message() + "; accepted: a folder (or no entry of that name)");
  if (target.type() != fs::file_type::directory)
    throw InvalidArgument(option + " " + dir.string() + ": " + p.string() +
                          " exists and is not a folder; accepted: a folder (or no entry of "
                          "that name)");
}

} // namespace

namespace {

/// flock without waiting, retried on EINTR; 0 or the errno.
int tryFlock(int fd, int op) {
  int rc;
  do {
    rc = ::flock(fd, op | LOCK_NB);
  } while (rc != 0 && errno == EINTR);
  return rc == 0 ? 0 : errno;
}

/// The pid a writer left in the lock file ("unknown" when there is none).
std::string holderPid(int fd) {
  char buf[32] = {};
  const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
  std::string pid;
  for (ssize_t k = 0; k < n && buf[k] >= '0' && buf[k] <= '9'; ++k) pid += buf[k];
  return pid.empty() ? std::string("unknown") : pid;
}

/// Whether the lock on file is held by readers only: a shared lock of our own is granted then
/// (and released at once), never while a writer holds it.
bool heldByReaders(const fs::path& file) {
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) return false;
  const bool readers = tryFlock(fd, LOCK_SH) == 0;
  ::close(fd);
  return readers;
}

} // namespace

OutputFolderLock::OutputFolderLock(const fs::path& dir, const std::string& option, Mode mode)
    : OutputFolderLock(dir, option, mode, std::chrono::milliseconds(0), {}) {}

OutputFolderLock::OutputFolderLock(const fs::path& dir, const std::string& option,
                                   std::chrono::milliseconds wait,
                                   const std::function<bool()>& stop)
    : OutputFolderLock(dir, option, Mode::Exclusive, wait, stop) {}

OutputFolderLock::OutputFolderLock(const fs::path& dir, const std::string& option, Mode mode,
                                   std::chrono::milliseconds wait,
                                   const std::function<bool()>& stop) {
  const fs::path file = dir / kLockFileName;
  const bool shared = mode == Mode::Shared;
  fd_ = ::open(file.c_str(), (shared ? O_RDONLY : O_RDWR) | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (fd_ < 0)
    throw InvalidArgument(option + " " + dir.string() + ": cannot create the lock file " +
                          file.string() + ": " + reason(errno));
  // Polled, not a blocking flock: the wait is bounded and a stop request is seen at once.
  const auto deadline = std::chrono::steady_clock::now() + wait;
  int err = 0;
  for (;;) {
    err = tryFlock(fd_, shared ? LOCK_SH : LOCK_EX);
    if (err != EWOULDBLOCK || std::chrono::steady_clock::now() >= deadline || (stop && stop()))
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (err != 0) {
    const std::string pid = err == EWOULDBLOCK ? holderPid(fd_) : std::string();
    ::close(fd_);
    fd_ = -1;
    if (err != EWOULDBLOCK)
      throw InvalidArgument(option + " " + dir.string() + ": cannot lock " + file.string() + ": " +
                            reason(err));
    if (shared)
      throw InvalidArgument(option + " " + dir.string() +
                            ": the output folder is being written by an electrodem run (pid " +
                            pid + "); accepted: a folder no run writes (wait for that run to end)");
    if (heldByReaders(file))
      throw InvalidArgument(option + " " + dir.string() +
                            ": the output folder is being read by `electrodem analyze`; "
                            "accepted: a folder no other electrodem process uses (wait for it "
                            "to end)");
    throw InvalidArgument(
        option + " " + dir.string() +
        ": the output folder is in use by another electrodem run (pid " + pid +
        (wait.count() > 0 ? ", still holding it after waiting " +
                                formatNumber(static_cast<double>(wait.count()) / 1000.0) + " s"
                          : std::string()) +
        "); accepted: a folder no other run writes (" +
        (option == "--resume"      ? std::string("wait for that run to end")
         : option == "sweep point" ? std::string("wait for that run to end, then run the "
                                                 "sweep again")
                                   : std::string("wait for that run, or give another --out")) +
        ")");
  }
  if (shared) return; // readers leave the writer's pid as it is
  // The holder's pid, for the message of a second writer; not needed for the lock itself.
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) == 0) {
    [[maybe_unused]] const ssize_t w = ::pwrite(fd_, pid.data(), pid.size(), 0);
  }
}

OutputFolderLock::~OutputFolderLock() {
  if (fd_ >= 0) ::close(fd_); // closing the last descriptor releases the flock
}

bool isOwnTemporaryName(const std::string& name) {
  if (name.rfind(kWriteTest, 0) == 0) return true;
  if (name.size() > 8 && name.ends_with(".png.tmp")) return true;
  // ".NAME.tmp.XXXXXX": writeFileAtomically's mkstemp template.
  constexpr std::string_view kMid = ".tmp.";
  if (name.size() < 1 + 1 + kMid.size() + 6 || name[0] != '.') return false;
  const std::size_t at = name.size() - 6 - kMid.size();
  if (name.compare(at, kMid.size(), kMid) != 0) return false;
  for (std::size_t k = name.size() - 6; k < name.size(); ++k) {
    const char c = name[k];
    const bool alnum = (c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z');
    if (!alnum) return false;
  }
  return true;
}

std::vector<fs::path> removeStaleTemporaries(const fs::path& dir) {
  std::vector<fs::path> removed;
  for (const fs::path& d : {dir, dir / "frames", dir / "nozzle", dir / "checkpoints"}) {
    std::error_code ec;
    fs::directory_iterator it(d, ec);
    if (ec) continue; // absent or unreadable: nothing of ours to remove there
    for (; it != fs::directory_iterator(); it.increment(ec)) {
      if (ec) break;
      const std::string name = it->path().filename().string();
      std::error_code tec;
      // Regular files only (symlink_status: a link named like a temporary is not followed).
      if (!isOwnTemporaryName(name) || !fs::is_regular_file(fs::symlink_status(it->path(), tec)))
        continue;
      if (fs::remove(it->path(), tec)) removed.push_back(it->path());
    }
  }
  return removed;
}

void createOutputFolder(const fs::path& dir, const std::string& option) {
  std::error_code ec;
  const fs::file_status link = fs::symlink_status(dir, ec);
  if (!ec && fs::is_symlink(link) && !fs::exists(fs::status(dir, ec))) {
    std::error_code rec;
    const fs::path target = fs::read_symlink(dir, rec);
    throw InvalidArgument(option + " " + dir.string() + ": is a symbolic link to " +
                          (rec ? std::string("an unreadable target") : target.string()) +
                          ", which does not exist; accepted: a folder, a link to one, or a "
                          "path that does not exist yet");
  }
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw InvalidArgument(option + " " + dir.string() + ": exists and is not a folder");
  fs::create_directories(dir, ec);
  if (ec)
    throw InvalidArgument(option + " " + dir.string() +
                          ": cannot create the output folder: " + ec.message());
  if (!fs::is_directory(dir, ec))
    throw InvalidArgument(option + " " + dir.string() + ": exists and is not a folder");
  requireFolderIfPresent(dir / "frames", option, dir);
  requireFolderIfPresent(dir / "checkpoints", option, dir);
}

void checkOutputFolderWritable(const fs::path& dir, const std::string& option,
                               const OutputFolderLock& /*held*/) {
  const fs::path probe = dir / std::string(kWriteTest);
  try {
    writeFileAtomically(probe, "electrodem\n");
  } catch (const OutputError& e) {
    throw InvalidArgument(option + " " + dir.string() +
                          ": the output folder cannot be written: " + e.what());
  }
  std::error_code ec;
  fs::remove(probe, ec);
  fs::create_directories(dir / "frames", ec);
  if (ec)
    throw InvalidArgument(option + " " + dir.string() + ": cannot create " +
                          (dir / "frames").string() + ": " + ec.message());
}

namespace {

// The files a run and `analyze` write directly in the output folder (src/driver/outputs/,
// src/driver/analyze.cpp), the ones a message names first at the front.
constexpr std::array<std::string_view, 29> kRunFiles = {"run.json",
                                                        "frames.pvd",
                                                        "timeseries.csv",
                                                        "scenario.resolved.toml",
                                                        "final.csv",
                                                        "walls.vtp",
                                                        "nozzle_path.vtp",
                                                        "nozzle.pvd",
                                                        "field.vti",
                                                        "field_B.vti",
                                                        "paraview_state.py",
                                                        "deposit.csv",
                                                        "height_map.csv",
                                                        "height_map.png",
                                                        "deposit.png",
                                                        "line.csv",
                                                        "line_profile_across.csv",
                                                        "line_profile_along.csv",
                                                        "top_view.png",
                                                        "cross_section.png",
                                                        "clusters.csv",
                                                        "cluster_events.csv",
                                                        "impacts.csv",
                                                        "balance.csv",
                                                        "timestep.png",
                                                        "energy.png",
                                                        "montage.png",
                                                        "top_montage.png",
                                                        "analysis.json"};

/// PREFIX, one or more digits, then one of the suffixes: frame_0003.png, checkpoint_N.edc.
bool numberedName(std::string_view name, std::string_view prefix,
                  std::initializer_list<std::string_view> suffixes) {
  if (!name.starts_with(prefix)) return false;
  std::size_t k = prefix.size();
  while (k < name.size() && name[k] >= '0' && name[k] <= '9') ++k;
  if (k == prefix.size()) return false;
  const std::string_view rest = name.substr(k);
  return std::find(suffixes.begin(), suffixes.end(), rest) != suffixes.end();
}

/// Whether NAME in the output folder (sub: "", "frames", "nozzle" or "checkpoints") is a run's
/// output.
bool isRunOutputName(std::string_view sub, std::string_view name) {
  if (sub == "frames")
    return numberedName(name, "frame_", {".vtp", ".png"}) || numberedName(name, "top_", {".png"});
  if (sub == "nozzle") return numberedName(name, "nozzle_", {".vtp"});
  if (sub == "checkpoints") {
    // checkpoint_N.edc.piece-R: a rank's piece of a checkpoint written in pieces.
    const std::size_t piece = name.rfind(".piece-");
    if (piece != std::string_view::npos && checkpointPieceRank(name.substr(0, piece), name))
      return numberedName(name.substr(0, piece), "checkpoint_", {".edc"});
    return numberedName(name, "checkpoint_", {".edc", ".edc.corrupt", ".clusters"});
  }
  // analyze --frame K: analysis_frame_0003.json (or the stem of the frame file given)
  if (name.starts_with("analysis_") && name.ends_with(".json") && name.size() > 14) return true;
  return std::find(kRunFiles.begin(), kRunFiles.end(), name) != kRunFiles.end();
}

/// The rank of a found entry in messages: kRunFiles' order, then the rest by name.
std::size_t rank(const fs::path& dir, const fs::path& p) {
  if (p.parent_path() != dir) return kRunFiles.size() + 1;
  const auto at = std::find(kRunFiles.begin(), kRunFiles.end(), p.filename().string());
  return static_cast<std::size_t>(at - kRunFiles.begin());
}

} // namespace

std::vector<fs::path> runOutputsIn(const fs::path& dir) {
  std::vector<fs::path> found;
  for (const std::string_view sub : {"", "frames", "nozzle", "checkpoints"}) {
    const fs::path d = sub.empty() ? dir : dir / sub;
    std::error_code ec;
    fs::directory_iterator it(d, ec);
    if (ec) continue; // absent (or not a folder: createOutputFolder says so)
    for (; it != fs::directory_iterator(); it.increment(ec)) {
      if (ec) break;
      std::error_code tec;
      const fs::file_status st = fs::symlink_status(it->path(), tec);
      if (tec || fs::is_directory(st)) continue; // a folder of that name is not a run's file
      if (isRunOutputName(sub, it->path().filename().string())) found.push_back(it->path());
    }
  }
  std::sort(found.begin(), found.end(), [&](const fs::path& a, const fs::path& b) {
    const std::size_t ra = rank(dir, a), rb = rank(dir, b);
    return ra != rb ? ra < rb : a < b;
  });
  return found;
}

void refuseOtherRun(const fs::path& dir, const std::string& option,
                    const std::vector<fs::path>& found) {
  std::string names;
  std::size_t frames = 0, nozzles = 0, checkpoints = 0;
  constexpr std::size_t kNamed = 4;
  for (std::size_t k = 0; k < found.size(); ++k) {
    const std::string parent = found[k].parent_path().filename().string();
    if (found[k].parent_path() != dir)
      (parent == "frames" ? frames : parent == "nozzle" ? nozzles : checkpoints) += 1;
    if (k < kNamed) names += (k ? ", " : "") + found[k].lexically_relative(dir).string();
  }
  if (found.size() > kNamed) names += " and " + std::to_string(found.size() - kNamed) + " more";
  std::string reached;
  try { // what that run was: how far its run.json says it got (a broken one: not said)
    const fs::path record = dir / "run.json";
    std::error_code ec;
    if (fs::is_regular_file(record, ec))
      reached =
          ", a run that reached t = " + formatNumber(io::readRunRecord(record).simulatedTime) +
          " s";
  } catch (const std::exception&) { // NOLINT(bugprone-empty-catch): the message says less
  }
  const std::string what =
      std::to_string(found.size()) + " file(s)" +
      (frames ? ", " + std::to_string(frames) + " in frames/" : "") +
      (nozzles ? ", " + std::to_string(nozzles) + " in nozzle/" : "") +
      (checkpoints ? ", " + std::to_string(checkpoints) + " in checkpoints/" : "");
  throw InvalidArgument(
      option + " " + dir.string() + ": holds the outputs of another run" + reached + " (" + what +
      ": " + names +
      "); a run into it would mix its files with that run's; accepted: a folder without them: "
      "another --out, or --overwrite to remove that run's outputs first (only the files "
      "electrodem writes; docs/running.md)" +
      (checkpoints ? ", or electrodem run --resume " + dir.string() +
                         " to continue that run from its checkpoint"
                   : std::string()));
}

void removeRunOutputs(const fs::path& dir, const std::string& option,
                      const std::vector<fs::path>& found) {
  for (const fs::path& p : found) {
    std::error_code ec;
    fs::remove(p, ec);
    if (ec)
      throw InvalidArgument(option + " " + dir.string() + ": --overwrite cannot remove " +
                            p.string() + ": " + ec.message() +
                            "; accepted: a folder whose earlier outputs can be removed");
  }
  for (const char* sub : {"frames", "nozzle", "checkpoints"}) {
    std::error_code ec;
    const fs::path d = dir / sub;
    // A real folder only (a link the user made stays), and only when empty.
    if (fs::is_directory(fs::symlink_status(d, ec)) && fs::is_empty(d, ec) && !ec)
      fs::remove(d, ec);
  }
}

} // namespace electrodem
