// The run driver: a scenario run into its output folder, as the command line has
// always done it. The run loop is electrodem::RunLoop; this file owns the resume checks, the
// checkpoints, the log and the messages, and calls the outputs (src/driver/outputs/) at each
// point of the run.
#include "electrodem/driver/run_session.hpp"

#include "outputs/output_channel.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/driver/processes.hpp"
#include "electrodem/driver/threads.hpp"
#include "electrodem/io/checkpoint.hpp"
#include "electrodem/io/files.hpp"
#include "electrodem/io/output.hpp"
#include "electrodem/io/output_folder.hpp"
#include "electrodem/sim/observables.hpp"
#include "electrodem/sim/run.hpp"
#include "electrodem/sim/snapshot.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <functional>
#include <iostream>
#include <memory>
#include <new>
#include <optional>
#include <span>
#include <sstream>

namespace electrodem::driver {

namespace fs = std::filesystem;

namespace {

/// An output that could not be made: the exception's text, or for std::bad_alloc (whose text
/// is only "std::bad_alloc") what ran out.
std::string outputFailureText(const std::exception& e) {
  return dynamic_cast<const std::bad_alloc*>(&e)
             ? "out of memory (std::bad_alloc) while making an output file"
             : e.what();
}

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

/// The resume checks of the files a checkpoint continues (bad input, before anything is
/// written): the series' prefix, the frames it lists, --series-every.
struct Resumed {
  Checkpoint ck;
  fs::path file;
  std::string resolvedText, seriesText;
};

Resumed readResume(const fs::path& out, std::size_t seriesEvery) {
  Resumed r;
  r.resolvedText = readText(out / "scenario.resolved.toml", "--resume " + out.string());
  r.ck = loadNewestCheckpoint(out, r.file);
  const RunProgress& run = r.ck.run;
  const std::string ckName = "checkpoint " + r.file.string();
  if (run.scenarioHash != fnv1a64(r.resolvedText))
    throw CheckpointError(ckName + ": written for another " +
                          (out / "scenario.resolved.toml").string() +
                          " (its hash differs: the file was changed)");
  const fs::path seriesPath = out / "timeseries.csv";
  r.seriesText = readText(seriesPath, ckName);
  if (r.seriesText.size() < run.seriesBytes ||
      fnv1a64(std::string_view(r.seriesText).substr(0, run.seriesBytes)) != run.seriesHash)
    throw CheckpointError(ckName + ": " + seriesPath.string() + " does not begin with the " +
                          std::to_string(run.seriesBytes) +
                          " bytes the checkpoint saw (the file was changed or truncated)");
  r.seriesText.resize(run.seriesBytes);
  if (run.frames.empty()) throw CheckpointError(ckName + ": lists no frame (not even t = 0)");
  // The frames the checkpoint lists must still be there: frames.pvd would list missing
  // files, and the montage at the end reads the pictures back.
  for (const auto& [t, file] : run.frames) {
    for (const fs::path& f : {out / file, (out / file).replace_extension(".png")}) {
      std::error_code fec;
      if (!fs::is_regular_file(f, fec))
        throw CheckpointError(ckName + ": its frame at t = " + formatNumber(t) + " s, " +
                              f.string() +
                              ", is missing (the output folder was changed since the "
                              "checkpoint); accepted: the folder as the run left it");
    }
  }
  if (seriesEvery != 0 && seriesEvery != run.seriesEvery)
    throw InvalidArgument("--series-every " + std::to_string(seriesEvery) + ": the run in " +
                          out.string() + " uses --series-every " + std::to_string(run.seriesEvery) +
                          "; give that or none");
  return r;
}

/// The resume identity covers every file the scenario read, by content:
/// scenario.resolved.toml holds only their paths.
void checkInputs(const Resumed& r, const std::vector<InputRecord>& inputs) {
  if (!r.ck.run.inputsRecorded && !inputs.empty())
    std::cerr << "electrodem: warning: checkpoint " << r.file.string()
              << " (format 1) holds no digest of " << inputs.front().role << " "
              << inputs.front().path << ": whether it changed since the run started is not "
              << "checked\n";
  if (!r.ck.run.inputsRecorded) return;
  auto describe = [](const InputRecord& rec) {
    char hash[24];
    std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(rec.hash));
    return std::to_string(rec.bytes) + " bytes, FNV-1a " + hash;
  };
  for (const InputRecord& then : r.ck.run.inputs) {
    const auto now = std::find_if(inputs.begin(), inputs.end(), [&](const InputRecord& rec) {
      return rec.role == then.role && rec.path == then.path;
    });
    if (now == inputs.end())
      throw CheckpointError("checkpoint " + r.file.string() + ": the run read " + then.role + " " +
                            then.path + ", which the scenario no longer names");
    if (!(*now == then))
      throw CheckpointError("checkpoint " + r.file.string() + ": " + then.role + " " + then.path +
                            " changed since the run started (" + describe(then) + " then, " +
                            describe(*now) +
                            " now); accepted: the input files as the run read them (start a "
                            "new run for the new file)");
  }
}

/// The scenario a new run uses: the file with its overrides, or the parsed one (overrides go
/// through its resolved text, so they are checked like the file's).
io::Scenario newScenario(const RunRequest& o) {
  if (!o.parsed) return io::loadScenario(o.scenario, o.overrides);
  if (o.overrides.empty()) return *o.parsed;
  return io::parseScenario(io::resolvedToml(*o.parsed), o.parsed->fileName, o.overrides);
}

/// A run from its checks to its end. The constructor does everything before the first step
/// (bad input throws there, before anything is written); run() takes the steps and ends the
/// run. The outputs are the channels of outputChannels() (src/driver/outputs/).
class Session {
public:
  Session(const RunRequest& o, const RunHooks& hooks) : o_(o), hooks_(hooks) {
    // Distributed: every process reads the scenario; rank 0 builds the whole System the
    // outputs see, and each process the System it steps, from its share of the particles
    // where it can (buildStepped); rank 0 alone owns the folder. What fails on one process is
    // agreed on before the next collective step, so that none waits for another forever, and
    // reported once (by rank 0 when it failed too).
    agreed([&] {
      readInput();
      buildWhole();
    });
    if (procs_.count > 1) {
      disjoint_ = rootDecides(disjoint_);
      agreed([&] { buildStepped(); });
      // Before anything is written: what cannot run distributed is refused on every process.
      agreed([&] { distributeRun(); });
    }
    agreed([&] {
      if (procs_.root())
        openOutputs();
      else
        log_.emplace("", false);
      buildRun();
      noteDistribution();
      makeLoop();
    });
  }
  RunResult run();

private:
  void agreed(const std::function<void()>& part);
  void distributeRun();
  void noteDistribution();
  void buildWhole();
  void buildStepped();
  RunResult runWithoutOutputs();
  System& stepped() { return local_ ? *local_ : *sys_; }
  Integrator& steppedIntegrator() { return localInteg_ ? *localInteg_ : *integ_; }
  void readInput();
  void openOutputs();
  void clearEarlierRun(const std::string& folderOption);
  void buildRun();
  void makeLoop();
  RunObservers observers();
  double wall() const {
    return wallBefore_ +
           std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  }
  void progressDone() const {
    if (hooks_.progressDone) hooks_.progressDone();
  }
  const FrameSeriesWriter& frames() const { return *view_->frames; }
  void writeFrame();
  fs::path writeCheckpointNow(bool flushed = false, const Snapshot* head = nullptr,
                              std::span<const PieceDigest> digests = {});
  /// A periodic checkpoint's writing: the outputs flushed, a failure a warning.
  void checkpointObserved(double time, const std::function<fs::path()>& write);
  PieceDigest writePiece(const SnapshotPiece& piece);
  static std::string checkpointName(std::size_t steps);
  void record(int code, const std::string& status, const std::string& message);
  RunResult ended(int code);
  RunResult finish(int code, std::string status, std::string message);
  RunResult outputFailure(const std::string& what, int code = kExitOutputError,
                          const std::string& status = "output error");
  RunResult numericalFailure();
  RunResult stopped();
  RunResult succeeded();
  void warnOfRestarts(const RunCounters& n);

  const RunRequest& o_;
  const RunHooks& hooks_;
  const std::chrono::system_clock::time_point start_ = std::chrono::system_clock::now();
  const std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
  const bool resuming_ = !o_.resume.empty();
  std::string scenarioName_;
  fs::path out_;
  std::optional<Resumed> res_;
  const Checkpoint* ck_ = nullptr; ///< the resumed checkpoint (null: a new run)
  // The output folder's lock, held until the run ends: taken before a --resume reads
  // anything of the folder, and before a new run writes anything into it.
  std::optional<OutputFolderLock> lock_;
  std::optional<io::Scenario> sc_;
  std::optional<io::BuiltScenario> b_;
  std::vector<InputRecord> inputs_;
  std::size_t seriesEvery_ = 1;
  std::string ckSpec_;
  CheckpointEvery every_;
  double wallBefore_ = 0.0;
  std::optional<LogFile> log_;
  std::uint64_t scenarioHash_ = 0;
  RunInfo info_;
  ThreadSettings threads_;
  const DomainBox* domain_ = nullptr;
  bool removing_ = false, removingFar_ = false, periodic_ = false;
  std::optional<System> sys_;
  std::unique_ptr<Integrator> integ_;
  std::vector<Feed> feeds_; // [[feed]]: the sources the run loop draws from after every step
  std::optional<DepositSetup> deposit_;
  std::vector<std::string> species_;
  std::unique_ptr<RunView> view_;
  OutputChannels channels_;
  std::vector<OutputChannel*> stepping_; ///< the channels called per step
  std::optional<RunLoop> loop_;
  RunResult result_;
  // Distributed (docs/parallel.md "Running distributed"): on rank 0 sys_ and integ_ are the
  // whole state the outputs see and local_ the System it steps; elsewhere sys_ is stepped.
  const Processes procs_ = processes();
  std::size_t particleCount_ = 0; ///< the scenario's particles (before a resume)
  std::optional<System> local_;
  std::unique_ptr<Integrator> localInteg_;
  std::unique_ptr<RunDistribution> dist_;
  /// Each process's stepped System is built from its startShare() alone (rank 0 decides).
  bool disjoint_ = false;
};

// An exception of the part on any process ends the run on every one: the process that threw
// rethrows (rank 0's report, or another's when rank 0 did not fail), the others end with the
// worst code silently (PeerFailure).
void Session::agreed(const std::function<void()>& part) {
  if (procs_.count == 1) return part();
  std::exception_ptr error;
  int code = kExitOk;
  try {
    part();
  } catch (const PeerFailure& e) {
    error = std::current_exception();
    code = e.exitCode;
  } catch (const std::bad_alloc&) {
    error = std::current_exception();
    code = kExitOutOfMemory;
  } catch (const SolverError&) {
    error = std::current_exception();
    code = kExitNumerical;
  } catch (const InvalidArgument&) { // ScenarioError, CheckpointError: bad input
    error = std::current_exception();
    code = kExitBadInput;
  } catch (const std::exception&) { // OutputError, filesystem_error: the folder
    error = std::current_exception();
    code = kExitOutputError;
  }
  int worst = kExitOk;
  const int rootCode = agreeOnCodes(code, &worst);
  if (worst == kExitOk) return;
  if (error && (procs_.root() || rootCode == kExitOk)) std::rethrow_exception(error);
  throw PeerFailure(worst);
}

// The stores stay in id order (a cell reordering would change the sums' order): the
// distributed run gives one process's result with [neighbors] sort_every = 0.
void Session::distributeRun() {
  if (chargesEvolve(b_->charging, stepped()))
    throw InvalidArgument(
        "charging ([charging] field, contact or induction, or a [[walls]] grounded = true with a "
        "species' "
        "finite charge_relaxation_time) cannot run under MPI: the charges of other processes' "
        "particles are not exchanged; run it on one process");
  dist_ = distribute(stepped(), steppedIntegrator(), procs_.root() ? &*sys_ : nullptr,
                     procs_.root() ? integ_.get() : nullptr, o_, disjoint_);
}

void Session::noteDistribution() {
  if (!procs_.root() || procs_.count == 1) return;
  std::string start =
      "distributed start: each of the " + std::to_string(procs_.count) + " processes ";
  const std::string n = std::to_string(particleCount_);
  if (disjoint_)
    start += "built the System of its share of the " + n + " particles";
  else if (ck_)
    start += "restored the whole checkpoint";
  else
    start += "built the System of all " + n +
             " particles (particles bonded from the first step lie in two processes' shares)";
  log_->line(start, wall());
  if (b_->neighbors.sortEvery > 0) {
    const std::string note = "a run on " + std::to_string(procs_.count) +
                             " processes keeps the particles in id order: [neighbors] "
                             "sort_every = " +
                             std::to_string(b_->neighbors.sortEvery) +
                             " is not applied (the result is one process's with sort_every = 0)";
    if (!o_.quiet) std::cerr << "electrodem: note: " << note << "\n";
    log_->line(note, wall());
  }
}

void Session::readInput() {
  const bool given = !o_.scenario.empty() || o_.parsed.has_value();
  if (resuming_ && (given || !o_.overrides.empty() || !o_.out.empty() || o_.overwrite))
    throw InvalidArgument("--resume DIR continues the run in DIR with DIR/scenario.resolved.toml: "
                          "give no scenario file, --set, --out or --overwrite with it");
  if (!resuming_ && !given) throw InvalidArgument("run: give a scenario file, or --resume DIR");
  if (!o_.scenario.empty() && o_.parsed)
    throw InvalidArgument("run: give a scenario file or a parsed scenario, not both");
  scenarioName_ = o_.parsed && o_.scenario.empty() ? o_.parsed->fileName : o_.scenario;
  // Bad input (exit 2) is found here, before anything is written: the scenario and, on
  // --resume, the checkpoint and the files it continues.
  out_ = o_.resume;
  if (resuming_) {
    std::error_code dec;
    if (!fs::is_directory(out_, dec))
      throw InvalidArgument("--resume " + out_.string() +
                            ": not a folder; accepted: the output folder of an earlier run");
    if (procs_.root()) lock_.emplace(out_, "--resume");
    res_ = readResume(out_, o_.seriesEvery);
    ck_ = &res_->ck;
  }
  sc_.emplace(resuming_ ? io::loadScenario((out_ / "scenario.resolved.toml").string(), {})
                        : newScenario(o_));
  // A law switched by --set: the keys of the old choice that were dropped (io::Scenario).
  if (procs_.root())
    for (const std::string& w : sc_->warnings) std::cerr << "electrodem: warning: " << w << "\n";
  b_.emplace(io::build(*sc_));
  if (procs_.root())
    for (const std::string& w : b_->warnings) std::cerr << "electrodem: warning: " << w << "\n";
  if (!resuming_) out_ = o_.out.empty() ? fs::path("out") / b_->name : fs::path(o_.out);
  for (const io::InputFileDigest& d : b_->inputFiles)
    inputs_.push_back({d.role, d.path, d.bytes, d.fnv1a64});
  if (res_) checkInputs(*res_, inputs_);
  seriesEvery_ = ck_ ? ck_->run.seriesEvery : std::max<std::size_t>(o_.seriesEvery, 1);
  ckSpec_ = !o_.checkpointEvery.empty() ? o_.checkpointEvery
            : ck_                       ? ck_->run.checkpointEvery
                                        : std::string();
  if (!ckSpec_.empty()) {
    const std::string err = parseCheckpointEvery(ckSpec_, &every_);
    if (!err.empty()) throw InvalidArgument("--checkpoint-every: " + err);
    const double duration = b_->duration;
    if (every_.simSeconds > 0 &&
        duration / every_.simSeconds > static_cast<double>(kMaxCheckpoints))
      throw InvalidArgument("--checkpoint-every " + ckSpec_ + ": gives more than " +
                            std::to_string(kMaxCheckpoints) + " checkpoints over the duration of " +
                            formatNumber(duration) + " s; accepted: at most " +
                            std::to_string(kMaxCheckpoints) + " (an interval of at least " +
                            formatNumber(duration / static_cast<double>(kMaxCheckpoints)) + " s)");
  }
  wallBefore_ = ck_ ? ck_->run.wallSeconds : 0.0;
}

void Session::openOutputs() {
  // An unwritable log is bad input, found before anything is written: it is opened and its
  // first line written before the output folder is created (/dev/full opens, then fails).
  log_.emplace(o_.log, resuming_);
  try {
    log_->line(resuming_ ? "electrodem " + std::string(ELECTRODEM_VERSION) + " run --resume " +
                               out_.string() + " from " + res_->file.filename().string() +
                               " at t = " + formatNumber(ck_->state.time) + " s"
                         : "electrodem " + std::string(ELECTRODEM_VERSION) + " run " +
                               scenarioName_ + " -> " + out_.string() + " (" +
                               std::to_string(particleCount_) + " particles)",
               wall());
  } catch (const OutputError& e) {
    throw InvalidArgument("--log " + o_.log + ": " + e.what());
  }
  const std::string folderOption = resuming_        ? "--resume"
                                   : o_.out.empty() ? "output folder"
                                                    : "--out";
  createOutputFolder(out_, folderOption);
  if (!lock_) lock_.emplace(out_, folderOption);
  // Only with the lock held: a live writer's temporaries would go otherwise.
  const std::vector<fs::path> stale = removeStaleTemporaries(out_);
  if (!stale.empty()) {
    const std::string note = "removed " + std::to_string(stale.size()) +
                             " temporary file(s) an interrupted run left in " + out_.string() +
                             " (e.g. " + stale.front().string() + ")";
    if (!o_.quiet) std::cerr << "electrodem: " << note << "\n";
    log_->line(note, wall());
  }
  if (!resuming_) clearEarlierRun(folderOption);
  checkOutputFolderWritable(out_, folderOption, *lock_);
  std::string resolvedText = res_ ? res_->resolvedText : std::string();
  if (!resuming_) {
    resolvedText = io::resolvedToml(*sc_);
    writeFileAtomically(out_ / "scenario.resolved.toml", resolvedText);
  }
  scenarioHash_ = fnv1a64(resolvedText);
}

// One run per folder: a new run refuses a folder holding another run's outputs, or with
// --overwrite removes them (only those) first; under the lock, after the input was read.
void Session::clearEarlierRun(const std::string& folderOption) {
  const std::vector<fs::path> earlier = runOutputsIn(out_);
  if (earlier.empty()) return;
  if (!o_.overwrite) refuseOtherRun(out_, folderOption, earlier);
  for (const fs::path& p : earlier)
    for (const InputRecord& in : inputs_) {
      std::error_code ec;
      if (fs::equivalent(p, in.path, ec))
        throw InvalidArgument(folderOption + " " + out_.string() + ": --overwrite would remove " +
                              p.string() + ", which the scenario reads (" + in.role +
                              "); accepted: that file copied out of the folder and the "
                              "scenario pointed at the copy, or another --out");
    }
  removeRunOutputs(out_, folderOption, earlier);
  const std::string note = "--overwrite: removed " + std::to_string(earlier.size()) +
                           " file(s) of an earlier run's outputs in " + out_.string();
  if (!o_.quiet) std::cerr << "electrodem: " << note << "\n";
  log_->line(note, wall());
}

namespace {

// Whether a System of the whole scenario holds a pair of two particles that startShare()
// puts on different processes: pairs bonded from the first step (System's initial overlaps),
// which Systems built from the shares alone would not find.
bool historyCrossesShares(const System& whole, int processes) {
  const std::size_t n = whole.particles().size();
  std::vector<std::size_t> owner(n);
  for (int r = 0; r < processes; ++r) {
    const auto [first, last] = startShare(n, {r, processes});
    std::fill(owner.begin() + static_cast<std::ptrdiff_t>(first),
              owner.begin() + static_cast<std::ptrdiff_t>(last), static_cast<std::size_t>(r));
  }
  bool crosses = false;
  whole.history().forEachPair([&](std::uint64_t key, const ContactHistory&) {
    crosses = crosses || owner[key >> 32] != owner[key & 0xffffffffu];
  });
  return crosses;
}

} // namespace

// The whole System and its integrator: the one stepped by one process, on rank 0 of a
// distributed run the state the outputs see.
void Session::buildWhole() {
  particleCount_ = b_->particles.size();
  if (procs_.count > 1 && !procs_.root()) return;
  sys_.emplace(procs_.count > 1 ? b_->particles : std::move(b_->particles), b_->species, b_->model,
               b_->neighbors);
  integ_ = b_->makeIntegrator();
  // A fresh run starts disjoint unless that would lose a bond (resumed: the checkpoint's
  // whole state is restored into the stepped System).
  if (procs_.count > 1) disjoint_ = !ck_ && !historyCrossesShares(*sys_, procs_.count);
}

// Distributed: the System each process steps, from its share of the scenario's particles
// (disjoint) or from all of them; a resumed run restores the checkpoint into it here (the
// whole one, which the outputs see, after they were made from the initial state).
void Session::buildStepped() {
  ParticleStore mine;
  if (disjoint_) {
    const auto [first, last] = startShare(b_->particles.size(), procs_);
    mine = b_->particles.copyRange(first, last, b_->species);
  } else {
    mine = std::move(b_->particles);
  }
  b_->particles = ParticleStore();
  std::optional<System>& stepped = procs_.root() ? local_ : sys_;
  stepped.emplace(std::move(mine), b_->species, b_->model, b_->neighbors);
  (procs_.root() ? localInteg_ : integ_) = b_->makeIntegrator();
  if (ck_) try {
      restore(ck_->state, *stepped, steppedIntegrator());
    } catch (const InvalidArgument& e) {
      throw CheckpointError("checkpoint " + res_->file.string() + ": " + e.what());
    }
}

void Session::buildRun() {
  info_.version = ELECTRODEM_VERSION;
  info_.gitCommit = ELECTRODEM_GIT_COMMIT;
  threads_ = threadSettings();
  info_.threads = threads_.count;
  info_.processes = procs_.count;
  info_.waitPolicy = threads_.waitPolicy;
  info_.waitPolicySetBy = threads_.setBy;
  info_.scenario = ck_ ? ck_->run.scenario : scenarioName_;
  info_.start = ck_ ? std::chrono::system_clock::from_time_t(
                          static_cast<std::time_t>(ck_->run.startUnixSeconds))
                    : start_;
  // [domain] on_exit = "remove": particles that leave are removed and counted, and
  // the outputs carry ids and a lost count; a periodic axis adds the image counts. Without
  // either, every output is what it was before.
  domain_ = b_->domain ? &*b_->domain : nullptr;
  removing_ = domain_ && domain_->removes();
  removingFar_ = domain_ && domain_->removesFar(); // a lost_far count too
  periodic_ = domain_ && domain_->anyPeriodic();
  for (const FeedParams& p : b_->feeds) feeds_.emplace_back(p, sys_->forceField().species());
  // Deposit metrics (docs/analysis.md): the nozzle axis through the initial centre of mass
  // and the feed per species, from the scenario's particles also when resuming.
  deposit_ = depositSetup(sys_->particles(), sys_->forceField().species().size(),
                          io::depositOptions(sc_->analysis));
  for (std::size_t k = 0; k < sys_->forceField().species().size(); ++k)
    species_.push_back(sys_->forceField().species()[k].name);
  // The outputs, made from the initial state also when resuming (the camera, the impact
  // recorder: a particle created touching a wall has no impact).
  view_.reset(new RunView{.out = out_,
                          .scenario = *sc_,
                          .name = b_->name,
                          .duration = b_->duration,
                          .sys = *sys_,
                          .feeds = feeds_,
                          .species = species_,
                          .deposit = *deposit_,
                          .removing = removing_,
                          .removingFar = removingFar_,
                          .periodic = periodic_,
                          .charging = chargesEvolve(b_->charging, *sys_),
                          .info = info_,
                          .loop = nullptr,
                          .series = nullptr,
                          .frames = nullptr,
                          .depositRows = nullptr,
                          .impacts = nullptr});
  if (procs_.root()) channels_ = outputChannels(*view_);
  for (const auto& c : channels_)
    if (c->perStep()) stepping_.push_back(c.get());
  if (!ck_) {
    for (const auto& c : channels_) c->start();
    return;
  }
  try {
    if (procs_.count == 1 || procs_.root()) restore(ck_->state, *sys_, *integ_);
    if (ck_->feeds.size() != feeds_.size())
      throw InvalidArgument("holds the states of " + std::to_string(ck_->feeds.size()) +
                            " feeds; the scenario has " + std::to_string(feeds_.size()));
    for (std::size_t k = 0; k < feeds_.size(); ++k) feeds_[k].restore(ck_->feeds[k]);
  } catch (const InvalidArgument& e) {
    throw CheckpointError("checkpoint " + res_->file.string() + ": " + e.what());
  }
  if (!o_.quiet && procs_.root())
    std::cerr << "electrodem: resuming " << out_.string() << " from "
              << res_->file.filename().string() << " at t = " << sys_->time() << " s ("
              << ck_->run.steps << " steps)\n";
  const ResumeView r{.ck = *ck_, .file = res_->file, .seriesText = res_->seriesText};
  for (const auto& c : channels_) c->resume(r);
}

RunObservers Session::observers() {
  RunObservers obs;
  obs.wall = [this] { return wall(); };
  obs.step = [this](const System& s, const StepRecord& rec) {
    if (loop_->stateCurrent())
      for (OutputChannel* c : stepping_) c->step(s);
    if (hooks_.progress) hooks_.progress(rec, wall());
  };
  obs.impacts = [this](std::span<const Impact> found) {
    for (OutputChannel* c : stepping_) c->impacts(found);
  };
  obs.seriesRow = [this](std::size_t step, const StepRecord& rec, const Observables& o,
                         std::uint64_t lost) {
    for (OutputChannel* c : stepping_) c->row(step, rec, o, lost);
  };
  obs.warning = [this](const std::string& msg) {
    std::fprintf(stderr, "\n%s\n", msg.c_str());
    log_->line(msg, wall());
  };
  obs.removed = [this](std::span<const std::uint64_t> ids, bool far) {
    std::string list;
    for (const std::uint64_t id : ids)
      if (list.size() < 200) list += (list.empty() ? "" : ", ") + std::to_string(id);
    log_->line("t = " + formatNumber(sys_->time()) + " s: removed " + std::to_string(ids.size()) +
                   (far ? " particle(s) far from every nozzle (ids "
                        : " particle(s) outside [domain] (ids ") +
                   list + (list.size() >= 200 ? ", ..." : "") + "), " +
                   std::to_string(loop_->counters().lost) + " lost in all",
               wall());
  };
  obs.frame = [this](const System&, std::size_t index) {
    writeFrame();
    if (index == 0) return;
    for (const auto& c : channels_) c->afterFrame();
    const RunCounters& n = loop_->counters();
    char msg[160];
    std::snprintf(msg, sizeof msg, "frame %zu: t = %.6g s, %zu steps, %zu restarts, dt %.3g s",
                  index, sys_->time(), n.steps, n.restarts, loop_->lastDt());
    log_->line(msg, wall());
  };
  obs.checkpoint = [this](const System& s) {
    checkpointObserved(s.time(), [&] { return writeCheckpointNow(true); });
  };
  if (procs_.count > 1) { // periodic checkpoints in pieces (docs/checkpoint.md)
    obs.checkpointPiece = [this](const SnapshotPiece& piece) { return writePiece(piece); };
    obs.checkpointPieces = [this](const Snapshot& head, std::span<const PieceDigest> digests) {
      checkpointObserved(head.time, [&] {
        for (std::size_t r = 0; r < digests.size(); ++r)
          if (!digests[r].written)
            throw OutputError("process " + std::to_string(r) +
                              " could not write its piece (its message says why)");
        return writeCheckpointNow(true, &head, digests);
      });
    };
  }
  obs.stopRequested = hooks_.stopRequested;
  obs.mark = [this] { return view_->series ? view_->series->content().size() : 0; };
  obs.rewound = [this](std::size_t bytes, const RunCounters& n) {
    for (const auto& c : channels_) c->rewound(bytes, n);
  };
  return obs;
}

void Session::makeLoop() {
  RunSchedule schedule;
  schedule.duration = b_->duration;
  schedule.outputInterval = b_->outputInterval;
  schedule.seriesEvery = seriesEvery_;
  schedule.sortEvery = b_->neighbors.sortEvery;
  schedule.checkpointSimSeconds = every_.simSeconds;
  schedule.checkpointWallSeconds = every_.wallSeconds;
  schedule.domain = domain_;
  schedule.feeds = feeds_.empty() ? nullptr : &feeds_;
  schedule.charging = chargesEvolve(b_->charging, *sys_) ? &b_->charging : nullptr;
  RunCounters counters;
  if (ck_)
    counters = {ck_->run.steps, ck_->run.restarts, ck_->run.seriesRows,         ck_->run.warnedEps,
                ck_->run.lost,  ck_->run.lostIds,  ck_->run.lostFar.value_or(0)};
  // The frames so far: the frame output's on rank 0 (from the checkpoint when resuming).
  std::size_t framesSoFar = 0;
  double lastFrame = 0.0;
  if (view_->frames) {
    framesSoFar = frames().frames();
    lastFrame = framesSoFar > 0 ? frames().entries().back().first : 0.0;
  } else if (ck_ && !ck_->run.frames.empty()) {
    framesSoFar = ck_->run.frames.size();
    lastFrame = ck_->run.frames.back().first;
  }
  loop_.emplace(stepped(), steppedIntegrator(), schedule, observers(), std::move(counters),
                framesSoFar, lastFrame, dist_.get());
  view_->loop = &*loop_;
  result_.out = out_;
}

void Session::writeFrame() {
  const StateAnalysis analysis = analyze(*sys_);
  FrameView f{.analysis = analysis, .vtp = {}, .index = 0, .deposit = {}};
  for (const auto& c : channels_) c->frame(f);
  if (hooks_.frame) hooks_.frame(*sys_, f.index);
}

void Session::checkpointObserved(double time, const std::function<fs::path()>& write) {
  // The outputs first, outside the try: a timeseries.csv or impacts.csv that cannot be
  // written is an output error (exit 4), not "checkpoint not written".
  for (const auto& c : channels_) c->flush();
  try {
    const fs::path file = write();
    log_->line("checkpoint " + file.filename().string() + " at t = " + formatNumber(time) + " s",
               wall());
  } catch (const std::exception& e) { // a failed checkpoint need not end the run
    std::cerr << "\nelectrodem: warning: checkpoint not written: " << e.what() << "\n";
    log_->line(std::string("warning: checkpoint not written: ") + e.what(), wall());
  }
}

// Every process of a distributed run writes its piece of a periodic checkpoint into the
// checkpoints folder (a shared file system), atomically.
PieceDigest Session::writePiece(const SnapshotPiece& piece) {
  try {
    const fs::path dir = out_ / "checkpoints";
    fs::create_directories(dir);
    const std::string bytes = encodeCheckpointPiece(piece);
    writeFileAtomically(
        dir / checkpointPieceName(checkpointName(loop_->counters().steps), procs_.rank), bytes);
    return {bytes.size(), fnv1a64(bytes), 1};
  } catch (const std::exception& e) {
    std::cerr << "\nelectrodem: warning: process " << procs_.rank
              << " could not write its piece of a checkpoint: " << e.what() << "\n";
    return {};
  }
}

std::string Session::checkpointName(std::size_t steps) {
  char name[64];
  std::snprintf(name, sizeof name, "%s%012zu%s", kCheckpointPrefix, steps, kCheckpointSuffix);
  return name;
}

// The pieces beside checkpoint `file` (all, or those of ranks >= from: left by a run on more
// ranks that wrote the same step) go.
void removePieces(const fs::path& file, std::size_t from = 0) {
  const std::string name = file.filename().string();
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(file.parent_path(), ec)) {
    const std::optional<std::size_t> rank = checkpointPieceRank(name, e.path().filename().string());
    if (rank && *rank >= from) fs::remove(e.path(), ec);
  }
}

// Checkpoints: the complete state after an accepted step, the last two kept. With head, the
// whole state's scalars of a checkpoint in pieces, whose digests (in rank order) it lists.
fs::path Session::writeCheckpointNow(bool flushed, const Snapshot* head,
                                     std::span<const PieceDigest> digests) {
  // What a resume needs beyond the state goes before the checkpoint that points to it.
  if (!flushed)
    for (const auto& c : channels_) c->flush();
  const RunCounters& n = loop_->counters();
  Checkpoint c;
  c.run.scenario = info_.scenario;
  c.run.scenarioHash = scenarioHash_;
  c.run.startUnixSeconds =
      static_cast<std::int64_t>(std::chrono::system_clock::to_time_t(info_.start));
  c.run.wallSeconds = wall();
  c.run.steps = n.steps;
  c.run.restarts = n.restarts;
  c.run.seriesEvery = seriesEvery_;
  c.run.checkpointEvery = ckSpec_;
  c.run.warnedEps = n.warnedEps;
  c.run.inputs = inputs_;
  c.run.lost = n.lost;
  c.run.lostIds = n.lostIds;
  if (removingFar_) c.run.lostFar = n.lostFar;
  // Charges are saved only where they change: every other checkpoint keeps its format.
  c.state = head ? *head : capture(*sys_, *integ_, chargesEvolve(b_->charging, *sys_));
  for (const Feed& f : feeds_) c.feeds.push_back(f.state());
  const fs::path dir = out_ / "checkpoints";
  fs::create_directories(dir);
  const std::string name = checkpointName(n.steps);
  for (std::size_t r = 0; r < digests.size(); ++r)
    c.pieces.push_back(
        {checkpointPieceName(name, static_cast<int>(r)), digests[r].bytes, digests[r].hash});
  const fs::path file = dir / name;
  for (const auto& ch : channels_) ch->checkpoint(c, file); // and what goes beside it
  writeCheckpoint(file, c);
  removePieces(file, c.pieces.size());
  const std::vector<fs::path> all = checkpointFiles(dir);
  for (std::size_t i = 0; i + 2 < all.size(); ++i) {
    fs::remove(all[i]);
    removePieces(all[i]);
    for (const auto& ch : channels_) ch->pruned(all[i]);
  }
  return file;
}

void Session::record(int code, const std::string& status, const std::string& message) {
  const RunCounters& n = loop_->counters();
  info_.wallSeconds = wall();
  info_.simulatedTime = sys_->time();
  info_.steps = n.steps;
  info_.restarts = n.restarts;
  info_.exitCode = code;
  info_.exitStatus = status;
  info_.message = message;
  info_.removal = removing_;
  info_.lost = n.lost;
  info_.lostIds = n.lostIds;
  if (removingFar_) info_.lostFar = n.lostFar;
}

RunResult Session::ended(int code) {
  result_.exitCode = code;
  result_.status = info_.exitStatus;
  result_.message = info_.message;
  result_.time = sys_->time();
  result_.steps = loop_->counters().steps;
  result_.restarts = loop_->counters().restarts;
  result_.frames = view_->frames ? frames().frames() : loop_->frames();
  return result_;
}

// The end of a run, however it ended: every output is tried on its own, so one that cannot be
// written (or a frame picture that cannot be read back for the montage) does not keep the
// others, run.json last, from being written. Such a failure turns a success into an output
// error (exit 4); after a numerical failure or an interruption the code stays and the
// message says what else went wrong.
RunResult Session::finish(int code, std::string status, std::string message) {
  progressDone();
  std::string failed;
  EndView end;
  end.attempt = [&](const std::function<void()>& write) {
    try {
      write();
    } catch (const std::exception& e) {
      std::cerr << "\nelectrodem: output error: " << outputFailureText(e) << "\n";
      if (failed.empty()) failed = outputFailureText(e);
    }
  };
  for (const auto& c : channels_) end.attempt([&] { c->finish(end); });
  // Under mpirun: how the work was spread (docs/parallel.md, "Load balance").
  if (dist_ && procs_.root())
    if (const std::string table = dist_->balanceTable(); !table.empty())
      end.attempt([&] { writeFileAtomically(out_ / "balance.csv", table); });
  if (!failed.empty()) {
    if (code == kExitOk) {
      code = kExitOutputError;
      status = "output error";
      message = failed + "; the run reached t = " + formatNumber(sys_->time()) +
                " s; the other files in " + out_.string() + " are complete";
    } else {
      message += " (also an output error: " + failed + ")";
    }
    try {
      log_->line("output error: " + failed, wall());
    } catch (const OutputError&) { // NOLINT(bugprone-empty-catch): already reported above
    }
  }
  record(code, status, message);
  for (const auto& c : channels_) end.attempt([&] { c->record(); });
  if (!failed.empty() && code == kExitOk) code = kExitOutputError; // run.json itself failed
  return ended(code);
}

// An output file could not be written (disk full, file size limit): stop, say which file,
// and write what still can be written (each file is whole or absent: no partial files): the
// log's line and the run's record (final.csv, run.json). Memory that ran out during the run
// (std::bad_alloc) ends it the same way, with its code.
RunResult Session::outputFailure(const std::string& what, int code, const std::string& status) {
  progressDone();
  const std::string msg = what + "; the run stopped at t = " + formatNumber(sys_->time()) +
                          " s; the files in " + out_.string() +
                          " are complete (each is written whole or not at all)";
  std::cerr << "\nelectrodem: " << status << ": " << msg << "\n";
  record(code, status, msg);
  // Each on its own: one that does not fit does not keep the others from being tried.
  EndView end;
  end.attempt = [](const std::function<void()>& write) {
    try {
      write();
    } catch (const std::exception& again) {
      std::cerr << "electrodem: output error: " << outputFailureText(again) << "\n";
    }
  };
  end.attempt([&] { log_->line("output error: " + msg, wall()); });
  for (const auto& c : channels_)
    if (c->keptOnOutputError()) end.attempt([&] { c->finish(end); });
  for (const auto& c : channels_)
    if (c->keptOnOutputError()) end.attempt([&] { c->record(); });
  return ended(code);
}

RunResult Session::numericalFailure() {
  // The state shown is the kept one: the checkpoint, the frame and final.csv hold it.
  const RunLoop::Failure& f = *loop_->failure();
  std::string report = f.report;
  char tGood[32];
  std::snprintf(tGood, sizeof tGood, "%.6g", sys_->time());
  report += std::string(f.restoredKept ? "\nKept the last saved good state (saved every " +
                                             std::to_string(RunLoop::kKeepEvery) +
                                             " steps and at each frame), t = "
                                       : "\nKept the last accepted state, t = ") +
            tGood + " s:";
  std::string ckFileName;
  try { // the checkpoint before the frame: its frame list is the run's regular one
    ckFileName = writeCheckpointNow().string();
  } catch (const std::exception& ce) {
    report += std::string(" (no checkpoint: ") + ce.what() + ")";
  }
  try {
    if (frames().entries().empty() || frames().entries().back().first < sys_->time()) writeFrame();
    report += " frame " + (out_ / frames().entries().back().second).string();
  } catch (const std::exception& fe) {
    report += std::string(" (no frame: ") + fe.what() + ")";
  }
  if (!ckFileName.empty()) report += ", checkpoint " + ckFileName;
  report += ", " + (out_ / "final.csv").string() + " and " + (out_ / "run.json").string() + ".";
  if (!ckFileName.empty())
    report += " electrodem run --resume " + out_.string() +
              " would continue from that checkpoint with the same scenario and most likely "
              "fail the same way: change the scenario and run it again.";
  progressDone();
  std::cerr << "\nelectrodem: numerical failure: " << report << "\n";
  try { // a log that cannot take the report does not change what failed
    log_->line("numerical failure: " + report, wall());
  } catch (const OutputError& le) {
    std::cerr << "electrodem: warning: " << le.what() << "\n";
  }
  return finish(kExitNumerical, "numerical failure", report);
}

RunResult Session::stopped() {
  std::string kept = "outputs kept";
  try {
    const fs::path file = writeCheckpointNow();
    kept += " and checkpoint " + file.string() + " written; resume with: electrodem run --resume " +
            out_.string();
  } catch (const std::exception& e) {
    kept += "; writing the checkpoint failed: " + std::string(e.what());
  }
  std::cerr << "\nelectrodem: interrupted at t = " << sys_->time() << " s; " << kept << "\n";
  log_->line("interrupted at t = " + formatNumber(sys_->time()) + " s; " + kept, wall());
  const int sig = hooks_.stopSignal ? hooks_.stopSignal() : SIGINT;
  return finish(128 + sig, "interrupted", sig == SIGTERM ? "SIGTERM" : "SIGINT");
}

/// More than 5% of the steps restarted (docs/model.md §9: a step whose sweeps miss the
/// tolerance is retried with a smaller dt): the run took much longer than it needed to, and
/// what to change.
void Session::warnOfRestarts(const RunCounters& n) {
  if (n.steps == 0 || 20 * n.restarts <= n.steps) return;
  char msg[400];
  std::snprintf(msg, sizeof msg,
                "warning: %zu restarts in %zu steps (%.0f%%): many implicit steps missed "
                "integrator.tol and were retried with a smaller dt; a smaller integrator.dt_max "
                "(the step the controller keeps reaching for), more integrator.max_sweeps, or "
                "integrator.acceleration = \"anderson\" if it is off, would take fewer tries",
                n.restarts, n.steps, 100.0 * static_cast<double>(n.restarts) / n.steps);
  std::cerr << "electrodem: " << msg << "\n";
  log_->line(msg, wall());
}

RunResult Session::succeeded() {
  RunResult done = finish(kExitOk, "success", "");
  if (done.exitCode != kExitOk) return done;
  const RunCounters& n = loop_->counters();
  std::ostringstream summary;
  summary << b_->name << ": t = " << sys_->time() << " s, " << n.steps << " steps, " << n.restarts
          << " restarts, final dt " << integ_->currentDt() << " s, " << frames().frames()
          << " frames, ";
  if (removing_) summary << n.lost << " particles lost, ";
  summary << "wall " << info_.wallSeconds << " s, " << threads_.count
          << (threads_.count == 1 ? " thread" : " threads") << " (wait " << threads_.waitPolicy
          << ") -> " << out_.string();
  done.summary = summary.str();
  warnOfRestarts(n);
  if (dist_) log_->line("distributed: " + dist_->costs(), wall());
  try {
    log_->line(done.summary, wall());
  } catch (const OutputError& e) { // the run's files are complete; the log's last line is not
    std::cerr << "electrodem: output error: " << e.what() << "\n";
    done.exitCode = kExitOutputError;
    done.status = "output error";
    done.message = e.what();
  }
  return done;
}

// A process of a distributed run other than rank 0: it steps, rank 0 writes and reports.
RunResult Session::runWithoutOutputs() {
  // From here a signal (a launcher forwards it to every rank) waits for rank 0's stop: the
  // run ends after the step with its outputs, not this process at once.
  if (hooks_.started) hooks_.started(b_->duration);
  RunLoop::Outcome outcome = RunLoop::Outcome::Finished;
  try {
    outcome = loop_->advance();
  } catch (const PeerAbort&) {
    return ended(kExitOutputError);
  }
  if (outcome == RunLoop::Outcome::Failed) return ended(kExitNumerical);
  if (outcome == RunLoop::Outcome::Stopped)
    return ended(128 + (hooks_.stopSignal && hooks_.stopSignal() ? hooks_.stopSignal() : SIGINT));
  return ended(kExitOk);
}

RunResult Session::run() {
  if (!procs_.root()) return runWithoutOutputs();
  if (hooks_.started) hooks_.started(b_->duration); // from here a stop keeps the outputs
  RunLoop::Outcome outcome = RunLoop::Outcome::Finished;
  try {
    outcome = loop_->advance();
  } catch (const OutputError& e) {
    return outputFailure(e.what());
  } catch (const fs::filesystem_error& e) {
    return outputFailure(e.what());
  } catch (const std::bad_alloc&) {
    return outputFailure("memory ran out during the run (std::bad_alloc): the particles, their "
                         "lists or the outputs need more than this process can get",
                         kExitOutOfMemory, "out of memory");
  }
  if (outcome == RunLoop::Outcome::Failed) return numericalFailure();
  if (outcome == RunLoop::Outcome::Stopped) return stopped();
  return succeeded();
}

} // namespace

std::string checkCheckpointEvery(const std::string& given) {
  return parseCheckpointEvery(given, nullptr);
}

RunResult runScenario(const RunRequest& o, const RunHooks& hooks) {
  Session session(o, hooks); // bad input throws here, before anything is written
  const Processes procs = processes();
  if (procs.count == 1) return session.run();
  try {
    return session.run();
  } catch (const std::exception& e) {
    // Not agreed with the other processes, which may wait for this one: the job ends.
    std::cerr << "electrodem: process " << procs.rank << " of " << procs.count << ": " << e.what()
              << "; ending every process of the run\n";
    abortProcesses(kExitNumerical);
    throw;
  }
}

} // namespace electrodem::driver
