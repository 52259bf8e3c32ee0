#pragma once
// The run driver: a scenario run into its output folder, exactly as the command
// line does it, for every front end (the CLI, the Python module). It reads the scenario (or
// takes a parsed one), checks a --resume against the folder, writes timeseries.csv, the frames
// (.vtp and .png, frames.pvd), checkpoints, final.csv, montage.png, run.json and the log, and
// maps the end of the run to an exit code. The run loop itself is electrodem::RunLoop
// (electrodem/sim/run.hpp); this layer owns the files. Behaviour: docs/failures.md,
// docs/checkpoint.md.
#include "electrodem/integrate/step_record.hpp"
#include "electrodem/io/scenario.hpp"

#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace electrodem {
class System;
}

namespace electrodem::driver {

/// Exit codes (the CLI's; RunResult::exitCode): 128 + signal for an interrupted run.
inline constexpr int kExitOk = 0, kExitBadInput = 2, kExitNumerical = 3, kExitOutputError = 4;
/// Memory ran out (std::bad_alloc) although the estimate before the run let it start.
inline constexpr int kExitOutOfMemory = 6;

/// What to run, as the command line gives it (`electrodem run --help`).
struct RunRequest {
  std::string scenario;               ///< scenario file; empty with resume or with `parsed`
  std::optional<io::Scenario> parsed; ///< an already-parsed scenario (e.g. from a Python dict)
  std::vector<std::string> overrides; ///< --set key=value, checked like the file
  std::string out;                    ///< output folder ("" -> out/<scenario name>)
  std::string resume;                 ///< folder to resume ("" -> a new run)
  std::size_t seriesEvery = 0;        ///< --series-every N (0: not given, 1 or the resumed one)
  std::string checkpointEvery;        ///< "" none, "0.05s" (or "0.05") simulated, "10min" wall
  std::string log;                    ///< log file, "" none
  bool quiet = false;                 ///< no notes on stderr (resuming, stale temporaries)
  /// --overwrite: a folder holding another run's outputs (io::runOutputsIn) has them removed
  /// before the run; without it such a folder is refused (bad input).
  bool overwrite = false;
  /// --halo-margin D [m]: under MPI, how far a particle may move between two placements of
  /// the particles over the ranks (DecompositionOptions::haloMargin; 0: the lists' skin).
  double haloMargin = 0.0;
  /// --rebalance-threshold: under MPI, the busy-time imbalance (max / mean over the ranks)
  /// above which a placement partitions anew (DecompositionOptions::rebalanceThreshold).
  double rebalanceThreshold = 1.03;
  /// --balance-weight: "pairs" (each particle 1 plus its list partners) or "count".
  std::string balanceWeight = "pairs";
  /// --speed-shares: each rank's share of the weight by its measured speed (default: equal).
  bool speedShares = false;
  /// --balance-every N: under MPI, steps without a placement after which the ranks compare
  /// their busy time (DecompositionOptions::balanceEvery; 0: only at placements).
  std::size_t balanceEvery = 500;
};

/// Front-end hooks; each may be empty.
struct RunHooks {
  /// After each accepted step, with the run's wall seconds (a progress line).
  std::function<void(const StepRecord&, double wallSeconds)> progress;
  /// After each frame is written (index 0: the initial state).
  std::function<void(const System&, std::size_t frameIndex)> frame;
  /// Polled after each step: true ends the run there with its outputs and a checkpoint, as
  /// exit 128 + stopSignal() (run.json: "interrupted").
  std::function<bool()> stopRequested;
  /// The signal that asked to stop (SIGINT, SIGTERM); empty: SIGINT (exit 130).
  std::function<int()> stopSignal;
  /// Once the run is about to take its first step, with the scenario's duration [s]:
  /// everything before (reading, packing, the folder's checks) is not worth keeping on a
  /// stop; from here a stop keeps the outputs.
  std::function<void(double duration)> started;
  /// Before the end-of-run messages on stderr (ends a progress line).
  std::function<void()> progressDone;
};

/// How a run ended. Everything but a successful run's summary has already been reported on
/// stderr (and in the log and run.json).
struct RunResult {
  int exitCode = kExitOk; ///< 0, 3 numerical failure, 4 output error, 128 + signal
  std::string status;     ///< run.json's exit_status: "success", "numerical failure", ...
  std::string message;    ///< run.json's message (empty on success)
  std::string summary;    ///< on success: "<name>: t = ... s, N steps, ... -> <out>"
  double time = 0.0;      ///< simulated time reached (kept state after a failure)
  std::size_t steps = 0, restarts = 0, frames = 0;
  std::filesystem::path out; ///< the output folder
};

/// Runs a request to its end. Bad input found before anything is written (the scenario, the
/// options, a --resume that does not match its folder, an unusable log or output folder)
/// throws InvalidArgument (CheckpointError, ScenarioError; exit 2); an output error before
/// the run starts throws OutputError or std::filesystem::filesystem_error (exit 4); a resumed
/// state outside an erroring [domain] throws SolverError (exit 3). Everything after the run
/// started ends in the RunResult, but for a log that cannot take an interruption's report
/// (OutputError, exit 4, as the CLI always had it). Messages (notes, warnings, the failure
/// report) go to stderr as the CLI's; the hooks run on the calling thread.
RunResult runScenario(const RunRequest& request, const RunHooks& hooks = {});

/// Parses a --checkpoint-every value ("0.05s", "0.05": simulated seconds; "10min": wall
/// minutes, at least 1 s); returns an error text naming the value and what is accepted
/// (empty on success).
std::string checkCheckpointEvery(const std::string& given);

} // namespace electrodem::driver
