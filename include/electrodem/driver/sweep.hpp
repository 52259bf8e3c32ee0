#pragma once
// Parameter sweeps (docs/sweep.md): `electrodem sweep` runs one scenario
// over a grid (or a zip) of --set values, each point a child process `electrodem run` into its
// own folder, at most --jobs at once, resumable; or writes the points out for a Slurm job array
// (--emit) and gathers them back (--collect). Every way ends in the same sweep.csv and plots.
// The pure parts (expansion, folder names, a point's status, run.json's metrics, sweep.csv) are
// free functions here so that they are tested without processes (tests/unit/test_sweep.cpp).
#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace electrodem::driver {

/// The exit code of a sweep some of whose points failed (the others ran; sweep.csv says which).
inline constexpr int kExitSomePointsFailed = 5;

/// One --vary KEY=v1,v2,...: a scenario key (as --set takes it) and its values as TOML text.
struct SweepAxis {
  std::string key;
  std::vector<std::string> values;
};

/// Parses "KEY=v1,v2,...". The values are split at commas outside brackets, braces and quotes,
/// so an array value stays whole ("gravity.g=[0,0,-1],[0,0,-2]"). Throws InvalidArgument naming
/// the text when the key or a value is empty or a value repeats.
SweepAxis parseVary(std::string_view text);

/// One point of a sweep: a value index per axis' values (as text) and its folder name.
struct SweepPoint {
  std::size_t index = 0;
  std::vector<std::string> values; ///< one per axis, in the order of the axes
  std::string folder;              ///< under DIR/points; made by assignFolders
};

/// The points: the full grid (the last axis varies fastest), or with zip the k-th value of every
/// axis together (all axes must have as many values). Throws InvalidArgument for no axis, a key
/// given twice, or zip lists of different lengths (naming them).
std::vector<SweepPoint> expandSweep(const std::vector<SweepAxis>& axes, bool zip);

/// The --set overrides of a point: "key=value" per axis.
std::vector<std::string> pointOverrides(const std::vector<SweepAxis>& axes, const SweepPoint& p);

/// A file or folder name made of user text: letters, digits and ._+-=~ kept, anything else
/// (a '/', a control character, a space, brackets, quotes) becomes '_'; a leading '.' or '~'
/// too (no "..", no hidden name, no ~user); empty becomes "_"; longer than maxLength bytes is
/// cut and ends in "~" and 8 hex digits of the text's hash (distinct texts stay distinct).
std::string sanitizeName(std::string_view text, std::size_t maxLength = 96);

/// Names every point's folder from its values, "KEY=VALUE" per axis joined by '_' and
/// sanitised; a name taken already (also when it differs only in letter case) gets "~2", "~3",
/// ... in point order, so the names are unique and the same for the same sweep.
void assignFolders(const std::vector<SweepAxis>& axes, std::vector<SweepPoint>& points);

/// A number of run.json by its flattened name: nested keys joined by '.', array elements by
/// their index; true/false as 1/0; null (a non-finite number) as no value.
using Metric = std::pair<std::string, std::optional<double>>;

/// Every number in a run.json text, in the file's order, except exit_code (its own column) and
/// lost_ids (ids, not a measure), then deposit.deposited_fraction = deposited / (deposited +
/// in_flight + lost) when the deposit object is there. Throws InvalidArgument for text that is
/// not a JSON object.
std::vector<Metric> flattenRunJson(std::string_view json);

/// What a point's folder says of it.
enum class PointState {
  NotRun,    ///< no run.json and no checkpoint: run it (afresh)
  Resumable, ///< interrupted or killed with a checkpoint: continue it with run --resume
  Finished,  ///< run.json says success
  Failed,    ///< run.json says it ended otherwise (numerical failure, output error)
};

/// A point's status and end metrics, from its folder (readPointStatus) or from its process.
struct PointStatus {
  PointState state = PointState::NotRun;
  std::string status; ///< run.json's exit_status, or "not run", "unfinished", "bad input", ...
  std::optional<int> exitCode;
  std::string message; ///< run.json's message, or the last line of run.log
  std::optional<double> wallSeconds;
  std::vector<Metric> metrics; ///< flattenRunJson of run.json (empty without one)
};

/// A point's status from its folder: run.json (its exit_status, exit_code, message, metrics) and
/// whether checkpoints/ holds a checkpoint. A run.json that cannot be read counts as none.
PointStatus readPointStatus(const std::filesystem::path& dir);

/// One row of sweep.csv.
struct SweepRow {
  SweepPoint point;
  PointStatus status;
};

/// The metric columns of rows: `expected` first (in its order), then every other metric of the
/// rows in order of first appearance.
std::vector<std::string> metricColumns(const std::vector<SweepRow>& rows,
                                       const std::vector<std::string>& expected);

/// The abscissae of an axis in its plots and heat maps, and their label: the values when all
/// are distinct numbers (label KEY); for arrays of numbers of one length that differ in
/// exactly one component k, that component (label KEY[k], e.g. electric.E[0]); for other
/// distinct arrays of numbers their norms (|KEY|); else the value index (KEY (value index)).
struct Abscissae {
  std::vector<double> x;
  std::string label;
  bool numeric = false; ///< false: the value index
};
Abscissae axisAbscissae(const SweepAxis& axis);

/// A unit as a plot label writes it: "-" and "" none, superscripts spelt "^2" ("kg/m³" ->
/// "kg/m^3").
std::string plotUnit(std::string_view unit);

/// An axis' label on the plots: axisAbscissae's label with the key's unit from the scenario
/// schema (io::keyUnit): "near_field.cutoff [m]", "electric.E[0] [N/C]"; none by value index.
std::string axisLabel(const SweepAxis& axis);

/// A metric's label on the plots: run.json's key in words with its unit, the group before it
/// but for deposit's: "deposited fraction", "footprint area [m^2]", "wall time [s]", "steps",
/// "line: mean thickness [m]", "species binder: deposited mass [kg]".
std::string metricLabel(const std::string& metric);

/// sweep.csv: header point,folder,<each axis key>,status,exit_code,wall_time_s,<metric
/// columns>,message and one row per point (a value a point lacks is empty; text cells quoted
/// as CSV needs, the message on one line).
std::string sweepCsv(const std::vector<SweepAxis>& axes, const std::vector<SweepRow>& rows,
                     const std::vector<std::string>& metricColumns);

/// The metrics plotted unless --metric says otherwise: the deposit's main measures (no solver
/// diagnostics such as steps or the largest overlap).
std::vector<std::string> defaultSweepMetrics();

/// What a local sweep knows of its progress at one moment (docs/sweep.md "Progress"), for
/// estimateSweep.
struct SweepProgressState {
  std::size_t jobs = 1;     ///< points run at once
  std::size_t points = 0;   ///< the points this sweep runs
  std::size_t finished = 0; ///< of them, those ended (whatever their status)
  /// Per point that ran to success here: its wall seconds per simulated second (run.json's
  /// wall time over its duration; a resumed point's counts both runs).
  std::vector<double> finishedRates;
  /// Per finished point where it was seen: the wall seconds it took after its simulated time
  /// reached the duration (the final outputs: final.csv, montage, analysis).
  std::vector<double> finishedTails;
  struct Running {
    double duration = 0.0;      ///< its simulated end [s]
    std::optional<double> time; ///< its simulated time now (none: this run wrote no series yet)
    double elapsed = 0.0;       ///< wall seconds since it started
    /// Its own wall seconds per simulated second, measured over this run (none: too early)
    std::optional<double> rate;
    double tail = 0.0; ///< wall seconds since its time reached the duration (0: not yet)
  };
  std::vector<Running> running;
  std::vector<double> queued; ///< the durations of the points not started yet, in start order
};

/// The progress of a sweep: `fraction` counts each finished point as 1 and a running point as
/// its simulated fraction (at most 0.99, so 1 only when every point has ended), over the
/// points. `etaSeconds` is the wall time left: a running point's remaining simulated time at
/// its own rate (else at the finished points' rate) plus the finished points' mean time after
/// the simulated end; a queued point's duration at the finished points' rate (else the running
/// points' mean rate); the points laid out on `jobs` slots in start order. None while there is
/// no rate to go by (nothing finished, no running point has advanced), and while a point
/// writes its final outputs before any point has ended (how long that takes is not known).
struct SweepEstimate {
  double fraction = 0.0;
  std::optional<double> etaSeconds;
};
SweepEstimate estimateSweep(const SweepProgressState& state);

/// "ETA 12 s", "ETA 3.5 min", "ETA 1.2 h" (formatWallSeconds), or "ETA unknown".
std::string formatEta(const std::optional<double>& seconds);

/// What `electrodem sweep` was asked (the CLI's options).
struct SweepRequest {
  std::string scenario;               ///< scenario file (not with collect)
  std::vector<std::string> vary;      ///< --vary KEY=v1,v2,...
  bool zip = false;                   ///< --zip: the k-th values together, not the grid
  std::vector<std::string> overrides; ///< --set for every point
  std::string out;                    ///< sweep folder ("" -> out/<scenario name>_sweep)
  std::size_t jobs = 1;               ///< points run at once
  std::vector<std::string> metrics;   ///< --metric (empty: defaultSweepMetrics())
  std::string checkpointEvery;        ///< passed to every run
  std::size_t seriesEvery = 0;        ///< passed to every run (0: not given)
  bool retryFailed = false;           ///< run failed points again (afresh)
  bool emit = false;                  ///< write the points and sweep.slurm into out, run none
  std::vector<std::string> sbatch;    ///< --sbatch: the site's sbatch options for sweep.slurm
  /// --ranks N (with --emit): each point one run spread over N MPI ranks (#SBATCH
  /// --ntasks=N, started by mpirun -np N or $ELECTRODEM_MPIRUN); 1: one process
  std::size_t ranks = 1;
  bool collect = false;          ///< gather out's points into sweep.csv and plots
  std::filesystem::path program; ///< the electrodem binary the points run with
  bool quiet = false;            ///< no progress bar or lines
  /// Off a terminal: a progress line every this many wall seconds (0: none)
  double progressEvery = 10.0;
};

/// Front-end hooks (the CLI's signal flag).
struct SweepHooks {
  std::function<bool()> stopRequested; ///< polled: true forwards the signal to the runs, ends
  std::function<int()> stopSignal;     ///< the signal that asked (SIGINT if empty)
};

/// Runs, emits or collects a sweep (docs/sweep.md). Bad input (a --vary key or value the
/// scenario refuses, for any point, before anything runs; a sweep folder made by another sweep)
/// throws InvalidArgument. Returns 0 (every point succeeded), kExitSomePointsFailed, or 128 +
/// signal when stopped (the finished points are in sweep.csv; run it again to resume).
int runSweep(const SweepRequest& request, const SweepHooks& hooks = {});

} // namespace electrodem::driver
