// electrodem: the command-line front end. Thin: it parses the command line, turns signals into
// stop requests, shows the progress line and maps failures to exit codes; the run driver
// (electrodem/driver/run_session.hpp) runs a scenario into its output folder.
#include "electrodem/core/error.hpp"
#include "electrodem/driver/analyze.hpp"
#include "electrodem/driver/cost.hpp"
#include "electrodem/driver/processes.hpp"
#include "electrodem/driver/run_session.hpp"
#include "electrodem/driver/sweep.hpp"
#include "electrodem/driver/threads.hpp"
#include "electrodem/io/resources.hpp"
#include "electrodem/io/scenario.hpp"

#include <CLI/CLI.hpp>

#include <atomic>
#include <charconv>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <new>
#include <optional>
#include <string>
#include <string_view>
#include <unistd.h>
#include <utility>
#include <vector>

namespace fs = std::filesystem;
using namespace electrodem;
using driver::kExitBadInput, driver::kExitNumerical, driver::kExitOk, driver::kExitOutputError,
    driver::kExitOutOfMemory;

namespace {

// The signal that asked us to stop (0: none). Once the run has started (gRunning), the run
// finishes its step, writes its outputs and a checkpoint and exits 128 + signal (130 for
// SIGINT, 143 for SIGTERM), the shell convention. Before that (parsing, a blocking read,
// packing, list building, the output folder's checks) nothing is worth keeping: the handler
// says so and ends the process at once, with the same code. Temporary files a
// write in flight leaves are removed by the next run in that folder.
std::atomic<int> gInterrupted{0};
std::atomic<bool> gRunning{false};
// Set once the process has reported how it ended and only waits for the other ranks of a
// distributed run: a launcher's SIGTERM then (another rank exited with a code other than 0)
// ends it with that code and no second report.
std::atomic<int> gEndedWith{-1};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
              "the signal handler may only touch lock-free atomics");
extern "C" void onSignal(int sig) {
  if (const int ended = gEndedWith.load(); ended >= 0) ::_exit(ended);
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

/// The progress on stderr: a live line redrawn in place on a terminal; elsewhere (a pipe, a
/// file, nohup, a batch job) a line every `every` seconds of wall time, so a log shows that
/// the run is alive and when it will end (docs/running.md).
class Progress {
public:
  enum class Mode { Off, Live, Lines };
  Progress(Mode mode, double duration, double every)
      : mode_(mode), duration_(duration), every_(every) {}
  void update(const StepRecord& rec, double wall) {
    if (mode_ == Mode::Off || wall - last_ < (mode_ == Mode::Live ? 0.25 : every_)) return;
    last_ = wall;
    const double frac = duration_ > 0 ? rec.t / duration_ : 1.0;
    const double eta = frac > 0 ? wall * (1.0 - frac) / frac : 0.0;
    if (mode_ == Mode::Live)
      std::fprintf(stderr, "\r  t = %.5g s (%5.1f%%)  dt %.3g  K %d  wall %.1f s  ETA %.0f s   ",
                   rec.t, 100.0 * frac, rec.dt, rec.sweeps, wall, eta);
    else
      std::fprintf(stderr,
                   "electrodem: progress: t = %.5g s of %.5g s (%.1f%%), dt %.3g s, wall %.3g s, "
                   "ETA %.3g s\n",
                   rec.t, duration_, 100.0 * frac, rec.dt, wall, eta);
  }
  void done() {
    if (mode_ == Mode::Live) std::fputc('\n', stderr);
  }

private:
  Mode mode_;
  double duration_, every_, last_ = 0.0;
};

int check(const driver::RunRequest& o, bool estimate) {
  const io::Scenario sc = io::loadScenario(o.scenario, o.overrides);
  for (const std::string& w : sc.warnings) std::cerr << "electrodem: warning: " << w << "\n";
  io::BuiltScenario b = io::build(sc);
  for (const std::string& w : b.warnings) std::cerr << "electrodem: warning: " << w << "\n";
  std::cout << o.scenario << ": valid (" << b.particles.size() << " particles, " << b.species.size()
            << " species, duration " << b.duration << " s)\n";
  if (estimate) std::cout << driver::describeCost(driver::estimateCost(std::move(b))) << std::flush;
  return kExitOk;
}

int run(const driver::RunRequest& o, double progressEvery) {
  std::optional<Progress> progress;
  driver::RunHooks hooks;
  hooks.started = [&](double duration) {
    gRunning = true; // from here a signal ends the run after its step, with its outputs
    if (!driver::processes().root()) return; // distributed: rank 0 shows the progress
    using Mode = Progress::Mode;
    const Mode mode = o.quiet                 ? Mode::Off
                      : isatty(STDERR_FILENO) ? Mode::Live
                      : progressEvery > 0.0   ? Mode::Lines
                                              : Mode::Off;
    progress.emplace(mode, duration, progressEvery);
  };
  hooks.stopRequested = [] { return gInterrupted.load() != 0; };
  hooks.stopSignal = [] { return gInterrupted.load(); };
  hooks.progress = [&](const StepRecord& rec, double wall) {
    if (progress) progress->update(rec, wall);
  };
  hooks.progressDone = [&] {
    if (progress) progress->done();
  };
  const driver::RunResult r = driver::runScenario(o, hooks);
  if (!r.summary.empty()) std::cout << r.summary << "\n";
  return r.exitCode;
}

} // namespace

namespace {

/// Only `run` is distributed: another command started by an MPI launcher with several ranks
/// would do its whole work once per rank (a sweep every point into one folder, a check or
/// an analysis the same report N times): refused as bad input, saying why and what to do.
void refuseMpiLaunch(const char* command, const char* why, const char* accepted) {
  const int ranks = driver::launchedRanks();
  if (ranks <= 1) return;
  throw InvalidArgument(std::string("electrodem ") + command + " was started as " +
                        std::to_string(ranks) + " MPI ranks: " + why + "; accepted: " + accepted +
                        " (docs/parallel.md)");
}

} // namespace

int main(int argc, char** argv) {
  // Before anything else: it may execute the program again (driver/threads.hpp).
  driver::choosePassiveWaitPolicy(argv);
  installSignalHandlers(); // first: parsing, a blocking read and packing can be interrupted
  // Under a small `ulimit -v` the OpenMP runtime could not create its threads and ended the
  // process (exit 1): fewer threads instead.
  io::fitThreadsToAddressSpace();
  CLI::App app{"electrodem: discrete element simulation of electrically driven deposition of "
               "ionized polydisperse powders (Zohdi, J. Comput. Phys. 340, 2017)"};
  app.set_version_flag("--version", std::string("electrodem ") + ELECTRODEM_VERSION);
  app.require_subcommand(1);
  driver::RunRequest o;
  double progressEvery = 10.0; // seconds between progress lines off a terminal
  CLI::App* runCmd = app.add_subcommand("run", "run a scenario");
  runCmd->add_option("scenario", o.scenario, "scenario file (TOML); none with --resume");
  runCmd->add_option("--out", o.out, "output folder (default out/<scenario name>)");
  runCmd->add_flag("--overwrite", o.overwrite,
                   "remove the outputs of an earlier run in the output folder first (only the "
                   "files electrodem writes); without it such a folder is refused");
  runCmd->add_option("--set", o.overrides,
                     "override a key, checked like the file: --set integrator.tol=1e-6");
  runCmd
      ->add_option("--halo-margin", o.haloMargin,
                   "under mpirun: how far [m] a particle may move before the particles are "
                   "placed over the ranks anew (default: the lists' skin; larger: more ghosts, "
                   "fewer placements; docs/parallel.md)")
      ->check(CLI::NonNegativeNumber);
  runCmd
      ->add_option("--rebalance-threshold", o.rebalanceThreshold,
                   "under mpirun: partition the particles anew at a placement when the ranks' "
                   "busy time was out of balance by more than this (max / mean; default 1.03; "
                   "1: at every placement; docs/parallel.md)")
      ->check(CLI::Range(1.0, 1e300));
  runCmd
      ->add_option("--balance-weight", o.balanceWeight,
                   "under mpirun: what the partition balances: pairs (each particle 1 plus its "
                   "partners in the lists; default) or count")
      ->check(CLI::IsMember({"pairs", "count"}));
  runCmd
      ->add_option("--balance-every", o.balanceEvery,
                   "under mpirun: after this many steps without a placement, compare the "
                   "ranks' busy time and place the particles anew if out of balance (default "
                   "500; 0: only when movement forces a placement)")
      ->check(CLI::NonNegativeNumber);
  runCmd->add_flag("--speed-shares", o.speedShares,
                   "under mpirun: give each rank a share of the weight in proportion to its "
                   "measured speed, so a slower or shared core gets less (default: equal "
                   "shares; docs/parallel.md)");
  runCmd->add_flag("-q,--quiet", o.quiet, "no progress line");
  const CLI::Validator seconds(
      [](std::string& v) {
        double x = -1.0;
        const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
        return ec == std::errc{} && end == v.data() + v.size() && x >= 0.0 && std::isfinite(x)
                   ? std::string()
                   : "got " + v + "; accepted: a number of seconds >= 0 (0: no lines)";
      },
      "SECONDS");
  runCmd
      ->add_option("--progress-every", progressEvery,
                   "when stderr is not a terminal: a progress line every this many seconds of "
                   "wall time (default 10; 0: none)")
      ->check(seconds);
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
      ->check(CLI::Validator([](std::string& v) { return driver::checkCheckpointEvery(v); },
                             "DURATION"));
  runCmd->add_option("--resume", o.resume,
                     "continue the run in its output folder DIR from its newest valid checkpoint "
                     "(the final state is the same, bit for bit, as without the interruption)");
  CLI::App* checkCmd = app.add_subcommand(
      "check", "validate a scenario without running it, and estimate what a run costs "
               "(particles, pairs, steps, wall time from a few calibration steps)");
  checkCmd->add_option("scenario", o.scenario, "scenario file (TOML)")->required();
  checkCmd->add_option("--set", o.overrides, "override a key (repeatable)");
  bool noEstimate = false;
  checkCmd->add_flag("--no-estimate", noEstimate,
                     "only read, pack and build: no cost estimate (no calibration steps)");
  driver::AnalyzeRequest analyzeReq;
  CLI::App* analyzeCmd = app.add_subcommand(
      "analyze", "deposit metrics and effective conductivity of a saved frame of a run, into "
                 "OUTDIR/analysis.json (docs/analysis.md)");
  analyzeCmd->add_option("outdir", analyzeReq.out, "the run's output folder")->required();
  analyzeCmd->add_option("--frame", analyzeReq.frame,
                         "final (final.csv, the default), a frame index N (frames/frame_N.vtp) or "
                         "a file (CSV as final.csv, or a .vtp frame)");
  analyzeCmd->add_option("--set", analyzeReq.overrides,
                         "override a key of the run's scenario: --set analysis.electrodes=box");
  driver::SweepRequest sw;
  std::string emitDir, collectDir;
  CLI::App* sweepCmd = app.add_subcommand(
      "sweep", "run a scenario over a grid of --set values, in parallel, resumable "
               "(docs/sweep.md)");
  sweepCmd->add_option("scenario", sw.scenario, "scenario file (TOML); none with --collect");
  // One value per occurrence, so that a scenario after `--vary K=V` is not taken for a value.
  sweepCmd
      ->add_option("--vary", sw.vary,
                   "KEY=v1,v2,...: a key (as --set takes it) and its values; repeatable: "
                   "the grid of all combinations")
      ->allow_extra_args(false);
  sweepCmd->add_flag("--zip", sw.zip, "the k-th values of every --vary together, not the grid");
  sweepCmd->add_option("--set", sw.overrides, "override a key for every point (repeatable)")
      ->allow_extra_args(false);
  sweepCmd->add_option("--out", sw.out, "sweep folder (default out/<scenario name>_sweep)");
  sweepCmd->add_option("-j,--jobs", sw.jobs, "points run at once (default 1)")
      ->check(CLI::PositiveNumber);
  sweepCmd
      ->add_option("--metric", sw.metrics,
                   "a run.json number to plot, as sweep.csv names it (repeatable; default: "
                   "deposited fraction, footprint area, mean thickness)")
      ->allow_extra_args(false);
  sweepCmd->add_option("--checkpoint-every", sw.checkpointEvery, "passed to every run")
      ->check(CLI::Validator([](std::string& v) { return driver::checkCheckpointEvery(v); },
                             "DURATION"));
  sweepCmd->add_option("--series-every", sw.seriesEvery, "passed to every run")
      ->check(CLI::PositiveNumber);
  sweepCmd->add_flag("--retry-failed", sw.retryFailed, "run the points that failed again");
  sweepCmd->add_option("--emit", emitDir,
                       "write one resolved scenario per point, sweep.json and a Slurm job-array "
                       "script sweep.slurm into DIR; run nothing");
  sweepCmd
      ->add_option("--ranks", sw.ranks,
                   "with --emit: each point one run over N MPI ranks (#SBATCH --ntasks=N; "
                   "started by mpirun -np N, or the launcher in $ELECTRODEM_MPIRUN)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1} << 20));
  sweepCmd
      ->add_option("--sbatch", sw.sbatch,
                   "with --emit: sbatch options for sweep.slurm's #SBATCH lines, e.g. "
                   "--sbatch=\"--time=02:00:00 --mem=4G\" (repeatable)")
      ->allow_extra_args(false);
  sweepCmd->add_option("--collect", collectDir,
                       "gather the points of the sweep in DIR into DIR/sweep.csv and the plots");
  sweepCmd->add_flag("-q,--quiet", sw.quiet, "no progress bar or lines");
  sweepCmd
      ->add_option("--progress-every", sw.progressEvery,
                   "when stderr is not a terminal: a progress line every this many seconds of "
                   "wall time (default 10; 0: none)")
      ->check(seconds);
  app.footer(
      "Examples:\n"
      "  electrodem run scenarios/example4_field_ionization.toml\n"
      "  electrodem run scenarios/quickstart.toml --set scenario.duration=0.05\n"
      "  electrodem check scenarios/example3_ionization.toml   # valid? and what a run costs\n"
      "  electrodem run scenarios/quickstart.toml --checkpoint-every 0.05s --out out/q\n"
      "  electrodem run --resume out/q\n"
      "  electrodem analyze out/q --frame 3\n"
      "  electrodem sweep scenarios/quickstart.toml --vary near_field.cutoff=0.3,0.5,1.0 \\\n"
      "      --vary electric.E=[-50,0,0],[-100,0,0] --jobs 2 --out out/qs\n"
      "Exit codes: 0 success, 2 bad input (also an output folder that cannot be created or\n"
      "written, or that holds another run's outputs: give another --out or --overwrite),\n"
      "3 numerical failure (NaN/Inf, dt below integrator.dt_min, a particle leaving\n"
      "[domain] with on_exit = \"error\"; on_exit = \"remove\" removes it and counts it lost;\n"
      "the message names the time, the particles (by id) and the likely cause, and the last\n"
      "accepted state is kept as a frame and a checkpoint), 4 output error during the run (disk\n"
      "full, file size limit: the message names the file; no partial files are left),\n"
      "6 out of memory (std::bad_alloc; a run that does not fit is refused before it starts,\n"
      "exit 2, with the estimate),\n"
      "130 (SIGINT) or 143 (SIGTERM) interrupted (outputs so far and a checkpoint are kept;\n"
      "continue with --resume DIR; before the first step nothing is kept). A run locks its\n"
      "output folder: a second writer gets exit 2. Failures: docs/failures.md.\n"
      "sweep: 5 when some points failed (the others ran; sweep.csv says which).\n"
      "Sweeps: docs/sweep.md.\n"
      "Checkpoints: docs/checkpoint.md.\n"
      "Scenario keys: docs/scenario.md.");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitBadInput;
  }
  // Outlives the reports below: under mpirun no rank ends before rank 0 has written its report.
  std::optional<driver::MpiScope> mpi;
  const int code = [&]() -> int {
    try {
      if (analyzeCmd->parsed()) {
        refuseMpiLaunch("analyze", "an analysis is one process's work, and each rank would do it",
                        "electrodem analyze without mpirun (on a folder a distributed run wrote)");
        std::cout << driver::analyzeRun(analyzeReq).summary << "\n";
        return kExitOk;
      }
      if (sweepCmd->parsed()) {
        refuseMpiLaunch("sweep",
                        "a sweep's points are separate runs, and each rank would run every point "
                        "into the same folder",
                        "one process (each point then runs on its threads), or `sweep --emit` for "
                        "many runs on a cluster, each of which may be an `mpirun electrodem run`");
        if (!emitDir.empty() && !collectDir.empty())
          throw InvalidArgument("sweep: give --emit DIR or --collect DIR, not both");
        if (sw.ranks > 1 && emitDir.empty())
          throw InvalidArgument("sweep --ranks " + std::to_string(sw.ranks) +
                                ": the points of a sweep run here are separate processes; "
                                "accepted: --ranks with --emit (each point then an mpirun)");
        if (!sw.sbatch.empty() && emitDir.empty())
          throw InvalidArgument("sweep --sbatch: the options go into the script of --emit DIR; "
                                "accepted: --sbatch with --emit");
        if ((!emitDir.empty() || !collectDir.empty()) && !sw.out.empty())
          throw InvalidArgument("sweep: --emit and --collect name the sweep folder: give no --out");
        sw.emit = !emitDir.empty();
        sw.collect = !collectDir.empty();
        if (sw.emit) sw.out = emitDir;
        if (sw.collect) sw.out = collectDir;
        sw.program = fs::read_symlink("/proc/self/exe"); // the points run with this very program
        gRunning = true; // a signal is forwarded to the runs, which checkpoint and stop
        driver::SweepHooks sh;
        sh.stopRequested = [] { return gInterrupted.load() != 0; };
        sh.stopSignal = [] { return gInterrupted.load(); };
        return driver::runSweep(sw, sh);
      }
      if (checkCmd->parsed()) {
        refuseMpiLaunch("check", "a check is one process's work, and each rank would do it",
                        "electrodem check without mpirun (its estimate is for the scenario, "
                        "whatever the rank count)");
        return check(o, !noEstimate);
      }
      // Started by an MPI launcher with several ranks: one run spread over them
      // (docs/parallel.md "Running distributed"); a build without MPI refuses.
      mpi.emplace(argc, argv);
      return run(o, progressEvery);
    } catch (const driver::PeerFailure& e) { // another process of the run reported it
      return e.exitCode;
    } catch (const std::bad_alloc&) {
      // Past the estimate of build() (docs/failures.md): another process took the memory, or a
      // part the estimate does not model. During a run the driver keeps its outputs and says so.
      const char* doing = analyzeCmd->parsed() ? "analyzing the run's frame"
                          : sweepCmd->parsed() ? "running the sweep"
                          : checkCmd->parsed()
                              ? "checking the scenario (reading, packing, the calibration steps)"
                          : gRunning.load() ? "running the scenario"
                                            : "reading the scenario, packing or building the "
                                              "lists, before the run started; nothing was run";
      std::cerr << "electrodem: out of memory (std::bad_alloc) while " << doing
                << "; accepted: fewer particles (a member's count, a feed's rate), a smaller "
                   "near_field.cutoff, or more memory (ulimit -v, the machine)\n";
      return kExitOutOfMemory;
    } catch (const InvalidArgument& e) { // ScenarioError and bad parameters: nothing ran
      std::cerr << "electrodem: " << e.what() << "\n";
      return kExitBadInput;
    } catch (const OutputError& e) {
      std::cerr << "electrodem: output error: " << e.what() << "\n";
      return kExitOutputError;
    } catch (const fs::filesystem_error& e) {
      std::cerr << "electrodem: output error: " << e.what() << "\n";
      return kExitOutputError;
    } catch (const std::exception& e) {
      std::cerr << "electrodem: " << e.what() << "\n";
      return kExitNumerical;
    }
  }();
  if (mpi) {
    gEndedWith = code;
    mpi->end();
  }
  return code;
}
