// electrodem: the command-line front end. Thin: it parses the command line, reports progress
// and maps failures to exit codes; the scenario layer reads and validates, the output layer
// writes, the core simulates.
#include "electrodem/core/error.hpp"
#include "electrodem/io/checkpoint.hpp"
#include "electrodem/io/output.hpp"
#include "electrodem/io/output_folder.hpp"
#include "electrodem/io/scenario.hpp"
#include "electrodem/render/frame_render.hpp"
#include "electrodem/sim/diagnose.hpp"
#include "electrodem/sim/observables.hpp"
#include "electrodem/sim/run.hpp"
#include "electrodem/sim/snapshot.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

namespace fs = std::filesystem;
using namespace electrodem;

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr int kOk = 0, kBadInput = 2, kNumerical = 3, kOutputError = 4;

// The signal that asked us to stop (0: none). Once the run has started (gRunning), the run
// finishes its step, writes its outputs and a checkpoint and exits 128 + signal (130 for
// SIGINT, 143 for SIGTERM), the shell convention. Before that (parsing, a blocking read,
// packing, list building, the output folder's checks) nothing is worth keeping: the handler
// says so and ends the process at once, with the same code (issue 10). Temporary files a
// write in flight leaves are removed by the next run in that folder.
std::atomic<int> gInterrupted{0};
std::atomic<bool> gRunning{false};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
              "the signal handler may only touch lock-free atomics");
extern "C" void onSignal(int sig) {
  if (!gRunning.load()) {
    // Only async-signal-safe calls here: write(2) and _exit(2).
    const char* msg = sig == SIGTERM
                          ? "\nelectrodem: interrupted by SIGTERM before the run started; nothing "
                            "was run\n"
                          : "\nelectrodem: interrupted by SIGINT before the run started; nothing "
                            "was run\n";
    [[maybe_unused]] const ssize_t w = ::write(STDERR_FILENO, msg, std::strlen(msg));
    ::_exit(128 + sig);
  }
  gInterrupted = sig;
}
struct Interrupted {};

/// From the first instant of the process: SIGINT and SIGTERM as above; SIGPIPE and SIGXFSZ
/// ignored, so that a closed pipe on stderr (`2>&1 | head -1`) does not kill a run mid-way and
/// a file size limit (`ulimit -f`) is the write error EFBIG, reported as an output error
/// naming the file (exit 4), not a death by signal (exit 141, 153).
void installSignalHandlers() {
  struct sigaction sa {};
  sa.sa_handler = onSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART; // during the run a write or fsync in flight is restarted
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
  std::signal(SIGXFSZ, SIG_IGN);
}

struct RunOptions {
  std::string scenario, out, log;
  std::vector<std::string> overrides;
  bool quiet = false;
  std::size_t seriesEvery =
      0; ///< --series-every: observe and write every N-th step (0: not given, 1)
  std::string checkpointEvery; ///< --checkpoint-every as given ("": none)
  std::string resume;          ///< --resume DIR
};

/// --checkpoint-every: simulated seconds ("0.05s", "0.05") or wall minutes ("10min").
struct CheckpointEvery {
  double simSeconds = 0.0, wallSeconds = 0.0; ///< both 0: no periodic checkpoints
};

/// Parses a --checkpoint-every value; returns an error text (empty on success).
std::string parseCheckpointEvery(const std::string& given, CheckpointEvery* out) {
  std::string v = given;
  double scale = 1.0;
  bool wallClock = false;
  if (v.size() > 3 && v.ends_with("min")) {
    v.resize(v.size() - 3);
    wallClock = true;
    scale = 60.0;
  } else if (v.size() > 1 && v.ends_with("s")) {
    v.pop_back();
  }
  double x = 0.0;
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
  // Wall time below a second would checkpoint at every step; 5e-324 simulated seconds made
  // the next checkpoint time overflow to inf (one checkpoint, then none). The simulated
  // interval is also checked against the run's duration (kMaxCheckpoints).
  if (v.empty() || ec != std::errc() || end != v.data() + v.size() || !std::isfinite(x) ||
      x <= 0.0 || (wallClock && x * scale < 1.0))
    return "got " + given +
           "; accepted: a duration > 0 in simulated seconds (0.05s or 0.05) or wall minutes "
           "of at least 1 s (10min, 0.5min)";
  if (out) {
    *out = {};
    (wallClock ? out->wallSeconds : out->simSeconds) = x * scale;
  }
  return {};
}

/// At most this many periodic checkpoints over a run's duration (docs/checkpoint.md): a finer
/// --checkpoint-every is refused as bad input rather than writing one at every step.
constexpr std::size_t kMaxCheckpoints = 100000;

constexpr const char* kCheckpointPrefix = "checkpoint_";
constexpr const char* kCheckpointSuffix = ".edc";

/// The checkpoint files in dir, oldest first (names carry the zero-padded step count). An
/// entry whose type cannot be read (a symbolic link loop named like a checkpoint) is not a
/// checkpoint; a folder that cannot be listed gives none.
std::vector<fs::path> checkpointFiles(const fs::path& dir) {
  std::vector<fs::path> files;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return files;
  fs::directory_iterator it(dir, ec);
  for (; !ec && it != fs::directory_iterator(); it.increment(ec)) {
    const std::string name = it->path().filename().string();
    std::error_code tec;
    if (name.starts_with(kCheckpointPrefix) && name.ends_with(kCheckpointSuffix) &&
        it->is_regular_file(tec))
      files.push_back(it->path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string readText(const fs::path& path, const std::string& what) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) // a FIFO put there would block, /dev/zero never end
    throw InvalidArgument(what + ": " + path.string() +
                          (fs::exists(path, ec) ? " is not a regular file" : " is missing") +
                          "; accepted: the file as the run wrote it");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidArgument(what + ": cannot read " + path.string());
  std::ostringstream buf;
  buf << in.rdbuf();
  return buf.str();
}

/// The newest valid checkpoint under out/checkpoints; a corrupt newer one is reported, renamed
/// to *.corrupt (so it is neither pruned in place of a good one nor tried again) and the
/// older one used.
Checkpoint loadNewestCheckpoint(const fs::path& out, fs::path& used) {
  const fs::path dir = out / "checkpoints";
  const std::vector<fs::path> files = checkpointFiles(dir);
  if (files.empty())
    throw CheckpointError("--resume " + out.string() + ": no checkpoint in " + dir.string() +
                          " (files " + kCheckpointPrefix + "*" + kCheckpointSuffix + ")");
  std::string last;
  for (auto it = files.rbegin(); it != files.rend(); ++it) {
    try {
      Checkpoint c = readCheckpoint(*it);
      for (auto bad = files.rbegin(); bad != it; ++bad) {
        std::error_code ec;
        fs::rename(*bad, fs::path(bad->string() + ".corrupt"), ec);
      }
      used = *it;
      return c;
    } catch (const CheckpointError& e) {
      last = e.what();
      std::cerr << "electrodem: warning: " << last
                << (std::next(it) != files.rend() ? "; falling back to the older checkpoint\n"
                                                  : "\n");
    }
  }
  throw CheckpointError("--resume " + out.string() + ": no valid checkpoint (" + last + ")");
}

/// The live progress line on stderr (only when stderr is a terminal).
class Progress {
public:
  Progress(bool enabled, double duration) : enabled_(enabled), duration_(duration) {}
  void update(const StepRecord& rec, double wall) {
    if (!enabled_ || wall - last_ < 0.25) return;
    last_ = wall;
    const double frac = duration_ > 0 ? rec.t / duration_ : 1.0;
    const double eta = frac > 0 ? wall * (1.0 - frac) / frac : 0.0;
    std::fprintf(stderr, "\r  t = %.5g s (%5.1f%%)  dt %.3g  K %d  wall %.1f s  ETA %.0f s   ",
                 rec.t, 100.0 * frac, rec.dt, rec.sweeps, wall, eta);
  }
  void done() {
    if (enabled_) std::fputc('\n', stderr);
  }

private:
  bool enabled_;
  double duration_, last_ = -1.0;
};

/// --log FILE: a plain-text record of the run (a line per frame, warnings, the summary or
/// failure), flushed line by line so a killed run keeps everything up to its last line.
class LogFile {
public:
  LogFile(const std::string& path, bool append) : path_(path) {
    if (path.empty()) return;
    f_ = std::fopen(path.c_str(), append ? "a" : "w");
    if (!f_)
      throw InvalidArgument("--log " + path + ": cannot open for writing: " + std::strerror(errno));
  }
  ~LogFile() {
    if (f_) std::fclose(f_);
  }
  LogFile(const LogFile&) = delete;
  LogFile& operator=(const LogFile&) = delete;
  /// Throws OutputError naming the file when the line cannot be written (disk full), once:
  /// later lines are dropped so that the failure report itself is not lost to it.
  void line(const std::string& text, double wall) {
    if (!f_ || failed_) return;
    errno = 0;
    if (std::fprintf(f_, "[%9.2f s] %s\n", wall, text.c_str()) < 0 || std::fflush(f_) != 0) {
      failed_ = true;
      throw OutputError("cannot write the log '" + path_ +
                        "': " + std::strerror(errno != 0 ? errno : EIO));
    }
  }

private:
  std::FILE* f_ = nullptr;
  std::string path_;
  bool failed_ = false;
};

int check(const RunOptions& o) {
  const io::Scenario sc = io::loadScenario(o.scenario, o.overrides);
  for (const std::string& w : sc.warnings) std::cerr << "electrodem: warning: " << w << "\n";
  const io::BuiltScenario b = io::build(sc);
  std::cout << o.scenario << ": valid (" << b.particles.size() << " particles, " << b.species.size()
            << " species, duration " << b.duration << " s)\n";
  return kOk;
}

int run(const RunOptions& o) {
  const auto start = std::chrono::system_clock::now();
  const auto t0 = std::chrono::steady_clock::now();
  const bool resuming = !o.resume.empty();
  if (resuming && (!o.scenario.empty() || !o.overrides.empty() || !o.out.empty()))
    throw InvalidArgument("--resume DIR continues the run in DIR with DIR/scenario.resolved.toml: "
                          "give no scenario file, --set or --out with it");
  if (!resuming && o.scenario.empty())
    throw InvalidArgument("run: give a scenario file, or --resume DIR");
  // Bad input (exit 2) is found here, before anything is written: the scenario and, on
  // --resume, the checkpoint and the files it continues.
  fs::path out = o.resume;
  std::optional<Checkpoint> ck;
  fs::path ckFile;
  std::string resolvedText, seriesText;
  // The output folder's lock (issue 10), held until run() returns: taken before a --resume
  // reads anything of the folder, and before a new run writes anything into it.
  std::optional<OutputFolderLock> lock;
  if (resuming) {
    std::error_code dec;
    if (!fs::is_directory(out, dec))
      throw InvalidArgument("--resume " + out.string() +
                            ": not a folder; accepted: the output folder of an earlier run");
    lock.emplace(out, "--resume");
    resolvedText = readText(out / "scenario.resolved.toml", "--resume " + out.string());
    ck = loadNewestCheckpoint(out, ckFile);
    if (ck->run.scenarioHash != fnv1a64(resolvedText))
      throw CheckpointError("checkpoint " + ckFile.string() + ": written for another " +
                            (out / "scenario.resolved.toml").string() +
                            " (its hash differs: the file was changed)");
    const fs::path seriesPath = out / "timeseries.csv";
    seriesText = readText(seriesPath, "checkpoint " + ckFile.string());
    if (seriesText.size() < ck->run.seriesBytes ||
        fnv1a64(std::string_view(seriesText).substr(0, ck->run.seriesBytes)) != ck->run.seriesHash)
      throw CheckpointError("checkpoint " + ckFile.string() + ": " + seriesPath.string() +
                            " does not begin with the " + std::to_string(ck->run.seriesBytes) +
                            " bytes the checkpoint saw (the file was changed or truncated)");
    seriesText.resize(ck->run.seriesBytes);
    if (ck->run.frames.empty())
      throw CheckpointError("checkpoint " + ckFile.string() + ": lists no frame (not even t = 0)");
    // The frames the checkpoint lists must still be there: frames.pvd would list missing
    // files, and the montage at the end reads the pictures back.
    for (const auto& [t, file] : ck->run.frames) {
      for (const fs::path& f : {out / file, (out / file).replace_extension(".png")}) {
        std::error_code fec;
        if (!fs::is_regular_file(f, fec))
          throw CheckpointError("checkpoint " + ckFile.string() +
                                ": its frame at t = " + formatNumber(t) + " s, " + f.string() +
                                ", is missing (the output folder was changed since the "
                                "checkpoint); accepted: the folder as the run left it");
      }
    }
    if (o.seriesEvery != 0 && o.seriesEvery != ck->run.seriesEvery)
      throw InvalidArgument("--series-every " + std::to_string(o.seriesEvery) + ": the run in " +
                            out.string() + " uses --series-every " +
                            std::to_string(ck->run.seriesEvery) + "; give that or none");
  }
  const io::Scenario sc = resuming ? io::loadScenario((out / "scenario.resolved.toml").string(), {})
                                   : io::loadScenario(o.scenario, o.overrides);
  for (const std::string& w : sc.warnings) std::cerr << "electrodem: warning: " << w << "\n";
  io::BuiltScenario b = io::build(sc);
  if (!resuming) out = o.out.empty() ? fs::path("out") / b.name : fs::path(o.out);
  // The resume identity covers every file the scenario read, by content (issue 10):
  // scenario.resolved.toml holds only their paths.
  std::vector<InputRecord> inputs;
  for (const io::InputFileDigest& d : b.inputFiles)
    inputs.push_back({d.role, d.path, d.bytes, d.fnv1a64});
  if (ck && !ck->run.inputsRecorded && !inputs.empty())
    std::cerr << "electrodem: warning: checkpoint " << ckFile.string()
              << " (format 1) holds no digest of " << inputs.front().role << " "
              << inputs.front().path << ": whether it changed since the run started is not "
              << "checked\n";
  if (ck && ck->run.inputsRecorded) {
    auto describe = [](const InputRecord& r) {
      char hash[24];
      std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(r.hash));
      return std::to_string(r.bytes) + " bytes, FNV-1a " + hash;
    };
    for (const InputRecord& then : ck->run.inputs) {
      const auto now = std::find_if(inputs.begin(), inputs.end(), [&](const InputRecord& r) {
        return r.role == then.role && r.path == then.path;
      });
      if (now == inputs.end())
        throw CheckpointError("checkpoint " + ckFile.string() + ": the run read " + then.role +
                              " " + then.path + ", which the scenario no longer names");
      if (!(*now == then))
        throw CheckpointError("checkpoint " + ckFile.string() + ": " + then.role + " " + then.path +
                              " changed since the run started (" + describe(then) + " then, " +
                              describe(*now) +
                              " now); accepted: the input files as the run read them (start a "
                              "new run for the new file)");
    }
  }
  const std::size_t seriesEvery =
      ck ? ck->run.seriesEvery : std::max<std::size_t>(o.seriesEvery, 1);
  const std::string ckSpec = !o.checkpointEvery.empty() ? o.checkpointEvery
                             : ck                       ? ck->run.checkpointEvery
                                                        : std::string();
  CheckpointEvery every;
  if (!ckSpec.empty()) {
    const std::string err = parseCheckpointEvery(ckSpec, &every);
    if (!err.empty()) throw InvalidArgument("--checkpoint-every: " + err);
    if (every.simSeconds > 0 &&
        b.duration / every.simSeconds > static_cast<double>(kMaxCheckpoints))
      throw InvalidArgument("--checkpoint-every " + ckSpec + ": gives more than " +
                            std::to_string(kMaxCheckpoints) + " checkpoints over the duration of " +
                            formatNumber(b.duration) + " s; accepted: at most " +
                            std::to_string(kMaxCheckpoints) + " (an interval of at least " +
                            formatNumber(b.duration / static_cast<double>(kMaxCheckpoints)) +
                            " s)");
  }
  const double wallBefore = ck ? ck->run.wallSeconds : 0.0;
  auto wall = [&] {
    return wallBefore +
           std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  // An unwritable log is bad input, found before anything is written: it is opened and its
  // first line written before the output folder is created (/dev/full opens, then fails).
  LogFile log(o.log, resuming);
  try {
    log.line(resuming
                 ? "electrodem " + std::string(ELECTRODEM_VERSION) + " run --resume " +
                       out.string() + " from " + ckFile.filename().string() +
                       " at t = " + formatNumber(ck->state.time) + " s"
                 : "electrodem " + std::string(ELECTRODEM_VERSION) + " run " + o.scenario + " -> " +
                       out.string() + " (" + std::to_string(b.particles.size()) + " particles)",
             wall());
  } catch (const OutputError& e) {
    throw InvalidArgument("--log " + o.log + ": " + e.what());
  }
  const std::string folderOption = resuming        ? "--resume"
                                   : o.out.empty() ? "output folder"
                                                   : "--out";
  createOutputFolder(out, folderOption);
  if (!lock) lock.emplace(out, folderOption);
  // Only with the lock held: a live writer's temporaries would go otherwise.
  const std::vector<fs::path> stale = removeStaleTemporaries(out);
  if (!stale.empty()) {
    const std::string note = "removed " + std::to_string(stale.size()) +
                             " temporary file(s) an interrupted run left in " + out.string() +
                             " (e.g. " + stale.front().string() + ")";
    if (!o.quiet) std::cerr << "electrodem: " << note << "\n";
    log.line(note, wall());
  }
  checkOutputFolderWritable(out, folderOption, *lock);
  if (!resuming) {
    resolvedText = io::resolvedToml(sc);
    writeFileAtomically(out / "scenario.resolved.toml", resolvedText);
  }
  const std::uint64_t scenarioHash = fnv1a64(resolvedText);

  RunInfo info;
  info.version = ELECTRODEM_VERSION;
  info.gitCommit = ELECTRODEM_GIT_COMMIT;
  info.scenario = ck ? ck->run.scenario : o.scenario;
  info.start = ck ? std::chrono::system_clock::from_time_t(
                        static_cast<std::time_t>(ck->run.startUnixSeconds))
                  : start;
  // [domain] on_exit = "remove" (issue 12): particles that leave are removed and counted, and
  // the outputs carry ids and a lost count; a periodic axis adds the image counts. Without
  // either, every output is what it was before.
  const DomainBox* domain = b.domain ? &*b.domain : nullptr;
  const bool removing = domain && domain->onExit == OnExit::Remove;
  const bool periodic = domain && domain->anyPeriodic();
  System sys(std::move(b.particles), b.species, b.model, b.neighbors);
  std::unique_ptr<Integrator> integ = b.makeIntegrator();
  // Pictures: one fixed camera for the whole run, fitted to the initial state.
  const render::Camera camera = render::fitCamera(sys.particles(), sys.forceField().model().walls);
  if (ck) {
    try {
      restore(ck->state, sys, *integ);
    } catch (const InvalidArgument& e) {
      throw CheckpointError("checkpoint " + ckFile.string() + ": " + e.what());
    }
    if (!o.quiet)
      std::cerr << "electrodem: resuming " << out.string() << " from " << ckFile.filename().string()
                << " at t = " << sys.time() << " s (" << ck->run.steps << " steps)\n";
  }
  TimeSeriesWriter series(out / "timeseries.csv", 2.0, removing);
  FrameSeriesWriter frames(out, FrameFields{removing, periodic});
  std::vector<fs::path> pictures;
  std::vector<double> pictureTimes;
  bool warnedEps = false;
  std::size_t steps = 0, restarts = 0;
  // Particles removed for leaving the domain, cumulative over the run's parts (as LAMMPS'
  // thermo_modify lost ignore counts them: each particle once), and the first ones' ids.
  std::uint64_t lost = 0;
  std::vector<std::uint64_t> lostIds;
  if (ck) {
    series.resume(std::move(seriesText), ck->run.seriesRows);
    series.flush(); // rows the interrupted run wrote after the checkpoint are gone
    frames.resume(ck->run.frames);
    for (const auto& [t, file] : ck->run.frames) {
      pictures.push_back((out / file).replace_extension(".png"));
      pictureTimes.push_back(t);
    }
    warnedEps = ck->run.warnedEps;
    steps = ck->run.steps;
    restarts = ck->run.restarts;
    lost = ck->run.lost;
    lostIds = ck->run.lostIds;
  }
  auto writeFrame = [&] {
    const fs::path vtp = frames.write(sys, analyze(sys));
    fs::path png = vtp;
    png.replace_extension(".png");
    render::writeFramePng(sys.particles(), sys.forceField().model().walls, camera, sys.time(),
                          b.name, png);
    pictures.push_back(png);
    pictureTimes.push_back(sys.time());
  };
  // Checkpoints: the complete state after an accepted step, the last two kept.
  const fs::path ckDir = out / "checkpoints";
  auto nextCheckpointTime = [&](double t) {
    double next = (std::floor(t / every.simSeconds) + 1.0) * every.simSeconds;
    if (!(next > t)) next = t + every.simSeconds; // t / interval beyond a double's range
    if (!(next > t)) next = std::nextafter(t, kInfinity);
    return next;
  };
  double nextCkTime = every.simSeconds > 0 ? nextCheckpointTime(sys.time()) : 0.0;
  double lastCkWall = wall();
  auto writeCheckpointNow = [&] {
    series.flush();
    Checkpoint c;
    c.run.scenario = info.scenario;
    c.run.scenarioHash = scenarioHash;
    c.run.startUnixSeconds =
        static_cast<std::int64_t>(std::chrono::system_clock::to_time_t(info.start));
    c.run.wallSeconds = wall();
    c.run.steps = steps;
    c.run.restarts = restarts;
    c.run.seriesEvery = seriesEvery;
    c.run.checkpointEvery = ckSpec;
    c.run.warnedEps = warnedEps;
    c.run.seriesBytes = series.content().size();
    c.run.seriesRows = series.rows();
    c.run.seriesHash = fnv1a64(series.content());
    c.run.frames = frames.entries();
    c.run.inputs = inputs;
    c.run.lost = lost;
    c.run.lostIds = lostIds;
    c.state = capture(sys, *integ);
    fs::create_directories(ckDir);
    char name[64];
    std::snprintf(name, sizeof name, "%s%012zu%s", kCheckpointPrefix, steps, kCheckpointSuffix);
    const fs::path file = ckDir / name;
    writeCheckpoint(file, c);
    const std::vector<fs::path> all = checkpointFiles(ckDir);
    for (std::size_t i = 0; i + 2 < all.size(); ++i) fs::remove(all[i]);
    lastCkWall = wall();
    if (every.simSeconds > 0) nextCkTime = nextCheckpointTime(sys.time());
    return file;
  };
  // A failure report keeps a good state. The implicit scheme undoes a failed attempt itself,
  // so its state at a failure is the last accepted one; velocity Verlet updates in place, and
  // a particle leaving the [domain] is found only after its step was accepted: for those a
  // copy of the state (with the run's counters and the length of the series) is taken every
  // kKeepEvery accepted steps, so that the copy costs a small fraction of the steps (a capture
  // copies the state and sorts the contact history).
  // A removal takes a copy too, so that the kept state always holds the particles the System
  // holds (restore() cannot bring removed particles back).
  constexpr std::size_t kKeepEvery = 50;
  struct Kept {
    Snapshot state;
    std::size_t steps, restarts, seriesBytes, seriesRows;
    bool warnedEps;
    std::uint64_t lost;
    std::vector<std::uint64_t> lostIds;
  };
  std::optional<Kept> lastGood;
  auto keep = [&](const System& s) {
    lastGood = Kept{capture(s, *integ), steps,     restarts, series.content().size(),
                    series.rows(),      warnedEps, lost,     lostIds};
  };
  if (domain || !integ->keepsStateOnFailure()) keep(sys);
  // A resumed state (build() checked the initial one; with removal nothing outside is kept).
  if (domain && !removing) checkDomain(sys, *domain);
  // on_exit = "remove": the particles outside after an accepted step go, counted as lost.
  // A non-finite centre is not removed: it is a numerical failure (the next list build says so).
  auto removeLeavers = [&] {
    std::vector<std::size_t> gone = allOutside(sys.particles(), *domain);
    std::erase_if(gone, [&](std::size_t i) { return !isFinite(sys.particles().position(i)); });
    if (gone.empty()) return false;
    std::string ids;
    for (const std::size_t i : gone) {
      const std::uint64_t id = sys.particles().id(i);
      if (lostIds.size() < kLostIdsKept) lostIds.push_back(id);
      if (ids.size() < 200) ids += (ids.empty() ? "" : ", ") + std::to_string(id);
    }
    lost += gone.size();
    removeParticles(sys, *integ, gone);
    log.line("t = " + formatNumber(sys.time()) + " s: removed " + std::to_string(gone.size()) +
                 " particle(s) outside [domain] (ids " + ids + (ids.size() >= 200 ? ", ..." : "") +
                 "), " + std::to_string(lost) + " lost in all",
             wall());
    return true;
  };
  Progress progress(!o.quiet && isatty(STDERR_FILENO), b.duration);
  double lastDt = 0.0;
  auto record = [&](int code, const std::string& status, const std::string& message) {
    info.wallSeconds = wall();
    info.simulatedTime = sys.time();
    info.steps = steps;
    info.restarts = restarts;
    info.exitCode = code;
    info.exitStatus = status;
    info.message = message;
    info.removal = removing;
    info.lost = lost;
    info.lostIds = lostIds;
  };
  // The end of a run, however it ended: every file is tried on its own, so one that cannot be
  // written (or a frame picture that cannot be read back for the montage) does not keep the
  // others, run.json last, from being written. Such a failure turns a success into an output
  // error (exit 4); after a numerical failure or an interruption the code stays and the
  // message says what else went wrong.
  auto finish = [&](int code, std::string status, std::string message) {
    progress.done();
    std::string failed;
    auto attempt = [&](auto&& write) {
      try {
        write();
      } catch (const std::exception& e) {
        std::cerr << "\nelectrodem: output error: " << e.what() << "\n";
        if (failed.empty()) failed = e.what();
      }
    };
    attempt([&] { series.flush(); });
    attempt([&] { writeFileAtomically(out / "final.csv", finalCsv(sys.particles(), periodic)); });
    if (!pictures.empty())
      attempt([&] { render::writeMontage(pictures, pictureTimes, out / "montage.png", 4, 0.5); });
    if (!failed.empty()) {
      if (code == kOk) {
        code = kOutputError;
        status = "output error";
        message = failed + "; the run reached t = " + formatNumber(sys.time()) +
                  " s; the other files in " + out.string() + " are complete";
      } else {
        message += " (also an output error: " + failed + ")";
      }
      try {
        log.line("output error: " + failed, wall());
      } catch (const OutputError&) { // NOLINT(bugprone-empty-catch): already reported above
      }
    }
    record(code, status, message);
    attempt([&] { writeFileAtomically(out / "run.json", runJson(info)); });
    if (!failed.empty() && code == kOk) code = kOutputError; // run.json itself failed
    return code;
  };
  // An output file could not be written (disk full, file size limit): stop, say which file,
  // and write what still can be written (each file is whole or absent: no partial files).
  auto outputFailure = [&](const std::string& what) {
    progress.done();
    const std::string msg = what + "; the run stopped at t = " + formatNumber(sys.time()) +
                            " s; the files in " + out.string() +
                            " are complete (each is written whole or not at all)";
    std::cerr << "\nelectrodem: output error: " << msg << "\n";
    record(kOutputError, "output error", msg);
    // Each on its own: one that does not fit does not keep the others from being tried.
    auto attempt = [&](auto&& write) {
      try {
        write();
      } catch (const std::exception& again) {
        std::cerr << "electrodem: output error: " << again.what() << "\n";
      }
    };
    attempt([&] { log.line("output error: " + msg, wall()); });
    attempt([&] { writeFileAtomically(out / "final.csv", finalCsv(sys.particles(), periodic)); });
    attempt([&] { writeFileAtomically(out / "run.json", runJson(info)); });
    return kOutputError;
  };
  const StepObserver observer = [&](const System& s, const StepRecord& rec) {
    // Before the step is counted: the last good state, its checkpoint and its series row
    // are those of the previous step. With removal, s is sys: the particles that left go
    // before the step's row, which counts them.
    const bool removed = removing && removeLeavers();
    if (domain && !removing) checkDomain(s, *domain);
    ++steps;
    restarts += static_cast<std::size_t>(rec.restarts);
    lastDt = rec.dt;
    progress.update(rec, wall());
    if (steps % seriesEvery == 0) { // the observables cost a contact pass
      const Observables obs = observe(s);
      series.append(steps, rec, obs, lost);
      // Only overlaps a contact law acts on: with particle_contacts = false spheres pass
      // through each other by design.
      if (obs.largestActingEps > 0.5 && !warnedEps) {
        warnedEps = true;
        char msg[200];
        std::snprintf(msg, sizeof msg,
                      "warning: largest overlap eps = %.6g exceeds 0.5 at t = %.6g s: particles "
                      "interpenetrate, the contact law is being overwhelmed",
                      obs.largestEps, rec.t);
        std::fprintf(stderr, "\n%s\n", msg);
        log.line(msg, wall());
      }
    }
    // After the step's row, so that a checkpoint holds it and the resumed run does not.
    if (gInterrupted) throw Interrupted{};
    if ((every.simSeconds > 0 && s.time() >= nextCkTime) ||
        (every.wallSeconds > 0 && wall() - lastCkWall >= every.wallSeconds)) {
      // The series first, outside the try: a timeseries.csv that cannot be written is an
      // output error (exit 4), not "checkpoint not written".
      series.flush();
      try {
        const fs::path file = writeCheckpointNow();
        log.line("checkpoint " + file.filename().string() + " at t = " + formatNumber(s.time()) +
                     " s",
                 wall());
      } catch (const std::exception& e) { // a failed checkpoint need not end the run
        lastCkWall = wall();
        if (every.simSeconds > 0) nextCkTime = nextCheckpointTime(s.time());
        std::cerr << "\nelectrodem: warning: checkpoint not written: " << e.what() << "\n";
        log.line(std::string("warning: checkpoint not written: ") + e.what(), wall());
      }
    }
    if (lastGood && (removed || steps % kKeepEvery == 0)) keep(s);
  };
  gRunning = true; // from here a signal ends the run after its step, with its outputs
  try {
    if (frames.frames() == 0) writeFrame();
    // Until the frame at the end time is written (a resumed run may stand at the end time
    // with that frame still to write).
    for (std::size_t k = frames.frames(); frames.entries().back().first < b.duration; ++k) {
      const double target = std::min(static_cast<double>(k) * b.outputInterval, b.duration);
      advanceTo(sys, *integ, target, observer);
      writeFrame();
      if (lastGood) keep(sys); // never older than the last frame
      series.flush();
      char msg[160];
      std::snprintf(msg, sizeof msg, "frame %zu: t = %.6g s, %zu steps, %zu restarts, dt %.3g s",
                    frames.frames() - 1, sys.time(), steps, restarts, lastDt);
      log.line(msg, wall());
    }
  } catch (const SolverError& e) {
    // What the state shows where the failure left it, then back to the kept state
    // for the checkpoint, the frame and final.csv.
    const Diagnosis d = diagnose(sys, e.kind(), domain, integ->currentDt());
    std::string report = failureReport(d, e.what());
    if (lastGood) { // back to the kept state, its counters and its rows of the series
      restore(lastGood->state, sys, *integ);
      steps = lastGood->steps;
      restarts = lastGood->restarts;
      warnedEps = lastGood->warnedEps;
      lost = lastGood->lost;
      lostIds = lastGood->lostIds;
      series.resume(std::string(series.content().substr(0, lastGood->seriesBytes)),
                    lastGood->seriesRows);
    }
    char tGood[32];
    std::snprintf(tGood, sizeof tGood, "%.6g", sys.time());
    report +=
        std::string(lastGood ? "\nKept the last saved good state (saved every " +
                                   std::to_string(kKeepEvery) + " steps and at each frame), t = "
                             : "\nKept the last accepted state, t = ") +
        tGood + " s:";
    std::string ckFileName;
    try { // the checkpoint before the frame: its frame list is the run's regular one
      ckFileName = writeCheckpointNow().string();
    } catch (const std::exception& ce) {
      report += std::string(" (no checkpoint: ") + ce.what() + ")";
    }
    try {
      if (frames.entries().empty() || frames.entries().back().first < sys.time()) writeFrame();
      report += " frame " + (out / frames.entries().back().second).string();
    } catch (const std::exception& fe) {
      report += std::string(" (no frame: ") + fe.what() + ")";
    }
    if (!ckFileName.empty()) report += ", checkpoint " + ckFileName;
    report += ", " + (out / "final.csv").string() + " and " + (out / "run.json").string() + ".";
    if (!ckFileName.empty())
      report += " electrodem run --resume " + out.string() +
                " would continue from that checkpoint with the same scenario and most likely "
                "fail the same way: change the scenario and run it again.";
    progress.done();
    std::cerr << "\nelectrodem: numerical failure: " << report << "\n";
    try { // a log that cannot take the report does not change what failed
      log.line("numerical failure: " + report, wall());
    } catch (const OutputError& le) {
      std::cerr << "electrodem: warning: " << le.what() << "\n";
    }
    return finish(kNumerical, "numerical failure", report);
  } catch (const OutputError& e) {
    return outputFailure(e.what());
  } catch (const fs::filesystem_error& e) {
    return outputFailure(e.what());
  } catch (const Interrupted&) {
    std::string kept = "outputs kept";
    try {
      const fs::path file = writeCheckpointNow();
      kept += " and checkpoint " + file.string() +
              " written; resume with: electrodem run --resume " + out.string();
    } catch (const std::exception& e) {
      kept += "; writing the checkpoint failed: " + std::string(e.what());
    }
    std::cerr << "\nelectrodem: interrupted at t = " << sys.time() << " s; " << kept << "\n";
    log.line("interrupted at t = " + formatNumber(sys.time()) + " s; " + kept, wall());
    const int sig = gInterrupted;
    return finish(128 + sig, "interrupted", sig == SIGTERM ? "SIGTERM" : "SIGINT");
  }
  const int code = finish(kOk, "success", "");
  if (code != kOk) return code;
  std::ostringstream summary;
  summary << b.name << ": t = " << sys.time() << " s, " << steps << " steps, " << restarts
          << " restarts, final dt " << integ->currentDt() << " s, " << frames.frames()
          << " frames, ";
  if (removing) summary << lost << " particles lost, ";
  summary << "wall " << info.wallSeconds << " s -> " << out.string();
  std::cout << summary.str() << "\n";
  log.line(summary.str(), wall());
  return code;
}

} // namespace

int main(int argc, char** argv) {
  installSignalHandlers(); // first: parsing, a blocking read and packing can be interrupted
  CLI::App app{"electrodem: discrete element simulation of electrically driven deposition of "
               "ionized polydisperse powders (Zohdi, J. Comput. Phys. 340, 2017)"};
  app.set_version_flag("--version", std::string("electrodem ") + ELECTRODEM_VERSION);
  app.require_subcommand(1);
  RunOptions o;
  CLI::App* runCmd = app.add_subcommand("run", "run a scenario");
  runCmd->add_option("scenario", o.scenario, "scenario file (TOML); none with --resume");
  runCmd->add_option("--out", o.out, "output folder (default out/<scenario name>)");
  runCmd->add_option("--set", o.overrides,
                     "override a key, checked like the file: --set integrator.tol=1e-6");
  runCmd->add_flag("-q,--quiet", o.quiet, "no progress line");
  runCmd
      ->add_option("--series-every", o.seriesEvery,
                   "write a timeseries.csv row (and check the overlap) every N-th step only; "
                   "observables cost a contact pass per step (default 1: every step)")
      ->check(CLI::Validator(
          [](std::string& v) {
            const bool digits = !v.empty() && v.size() < 19 &&
                                v.find_first_not_of("0123456789") == std::string::npos;
            return digits && std::stoull(v) >= 1 ? std::string()
                                                 : "got " + v + "; accepted: an integer >= 1";
          },
          "INT>=1"));
  runCmd->add_option("--log", o.log,
                     "also write a plain-text log (a line per frame, warnings, summary) to FILE");
  runCmd
      ->add_option("--checkpoint-every", o.checkpointEvery,
                   "write a checkpoint of the complete state into OUT/checkpoints (the last two "
                   "kept) every X of simulated time (0.05s, or a bare number: seconds) or wall "
                   "time (10min); SIGINT/SIGTERM always write one")
      ->check(CLI::Validator([](std::string& v) { return parseCheckpointEvery(v, nullptr); },
                             "DURATION"));
  runCmd->add_option("--resume", o.resume,
                     "continue the run in its output folder DIR from its newest valid checkpoint "
                     "(the final state is the same, bit for bit, as without the interruption)");
  CLI::App* checkCmd = app.add_subcommand("check", "validate a scenario without running it");
  checkCmd->add_option("scenario", o.scenario, "scenario file (TOML)")->required();
  checkCmd->add_option("--set", o.overrides, "override a key (repeatable)");
  app.footer(
      "Examples:\n"
      "  electrodem run scenarios/example4_field_ionization.toml\n"
      "  electrodem run scenarios/quickstart.toml --set scenario.duration=0.05\n"
      "  electrodem check scenarios/example3_ionization.toml\n"
      "  electrodem run scenarios/quickstart.toml --checkpoint-every 0.05s --out out/q\n"
      "  electrodem run --resume out/q\n"
      "Exit codes: 0 success, 2 bad input (also an output folder that cannot be created or\n"
      "written), 3 numerical failure (NaN/Inf, dt below integrator.dt_min, a particle leaving\n"
      "[domain] with on_exit = \"error\"; on_exit = \"remove\" removes it and counts it lost;\n"
      "the message names the time, the particles (by id) and the likely cause, and the last\n"
      "accepted state is kept as a frame and a checkpoint), 4 output error during the run (disk\n"
      "full, file size limit: the message names the file; no partial files are left),\n"
      "130 (SIGINT) or 143 (SIGTERM) interrupted (outputs so far and a checkpoint are kept;\n"
      "continue with --resume DIR; before the first step nothing is kept). A run locks its\n"
      "output folder: a second writer gets exit 2. Failures: docs/failures.md.\n"
      "Checkpoints: docs/checkpoint.md.\n"
      "Scenario keys: docs/scenario.md.");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kOk : kBadInput;
  }
  try {
    return checkCmd->parsed() ? check(o) : run(o);
  } catch (const InvalidArgument& e) { // ScenarioError and bad parameters: nothing ran
    std::cerr << "electrodem: " << e.what() << "\n";
    return kBadInput;
  } catch (const OutputError& e) {
    std::cerr << "electrodem: output error: " << e.what() << "\n";
    return kOutputError;
  } catch (const fs::filesystem_error& e) {
    std::cerr << "electrodem: output error: " << e.what() << "\n";
    return kOutputError;
  } catch (const std::exception& e) {
    std::cerr << "electrodem: " << e.what() << "\n";
    return kNumerical;
  }
}
