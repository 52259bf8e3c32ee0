#pragma once
// The run driver's outputs (private to src/driver): each output file family is one
// OutputChannel in its own file under src/driver/outputs/, and outputChannels() lists them.
// The driver (run_session.cpp) calls every channel at each point of a run, in the list's
// order: after resuming, per step, per frame, at a checkpoint, at the end. A channel keeps
// its own state, and on resume takes it back from the checkpoint and the folder, as it
// wrote them. Adding one: ARCHITECTURE.md "Adding an output".
#include "electrodem/io/checkpoint.hpp"
#include "electrodem/io/output.hpp"
#include "electrodem/io/scenario.hpp"
#include "electrodem/render/plots.hpp"
#include "electrodem/sim/deposit.hpp"
#include "electrodem/sim/feed.hpp"
#include "electrodem/sim/impacts.hpp"
#include "electrodem/sim/run.hpp"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace electrodem::driver {

/// The run as its outputs see it; the driver fills it before making the channels and sets
/// loop once the run loop exists. The pointers after it are published by the outputs that
/// own them (in start() or their constructor), for the driver and the other outputs.
struct RunView {
  std::filesystem::path out; ///< the output folder
  const io::Scenario& scenario;
  std::string name; ///< the scenario's name (titles of the pictures)
  double duration = 0.0;
  System& sys;
  const std::vector<Feed>& feeds;
  const std::vector<std::string>& species; ///< species names
  const DepositSetup& deposit;             ///< from the initial state, also when resuming
  bool removing = false, removingFar = false, periodic = false; ///< [domain] on_exit, images
  bool charging = false;                     ///< the charges evolve: final.csv has a charge column
  RunInfo& info;                             ///< what run.json records
  const RunLoop* loop = nullptr;             ///< the run loop's counters; set once it exists
  const TimeSeriesWriter* series = nullptr;  ///< timeseries.csv (series_output.cpp)
  const FrameSeriesWriter* frames = nullptr; ///< the frames so far (frames_output.cpp)
  const std::string* depositRows = nullptr;  ///< deposit.csv (deposit_output.cpp)
  const ImpactRecorder* impacts = nullptr;   ///< the impacts so far (impacts_output.cpp)
};

/// What a resumed run continues: the checkpoint read, its file, and timeseries.csv's text up
/// to the checkpoint.
struct ResumeView {
  const Checkpoint& ck;
  const std::filesystem::path& file;
  std::string& seriesText;
};

/// One frame, passed along the list: frames_output writes the .vtp and sets vtp and index;
/// deposit_output sets deposit; the later channels read them.
struct FrameView {
  const StateAnalysis& analysis;
  std::filesystem::path vtp;
  std::size_t index = 0;
  std::optional<DepositMetrics> deposit;
};

/// The end of the run. attempt() runs one file's writing on its own: a failure is reported
/// and remembered, the other files are still tried.
struct EndView {
  std::function<void(const std::function<void()>&)> attempt;
  std::optional<DepositMetrics> deposit; ///< the final deposit (deposit_output; line reads it)
};

class OutputChannel {
public:
  virtual ~OutputChannel() = default;
  /// A new run begins (the channels are made before a resumed state is restored, so that
  /// they see the initial state; files are made here or in resume(), once it is).
  virtual void start() {}
  /// Continues a resumed run (after the state is restored, before the first step): bad
  /// input throws (CheckpointError, InvalidArgument).
  virtual void resume(const ResumeView&) {}
  /// True: step() and row() are called (per step: keep them cheap).
  virtual bool perStep() const { return false; }
  /// After every accepted step (distributed: a step that brought the whole state up to date).
  virtual void step(const System&) {}
  /// Distributed, instead of step() at a step that did not: the impacts the processes found.
  virtual void impacts(std::span<const Impact>) {}
  /// A timeseries row, every seriesEvery-th step.
  virtual void row(std::size_t, const StepRecord&, const Observables&, std::uint64_t) {}
  /// A frame is due.
  virtual void frame(FrameView&) {}
  /// After a frame but the first, once the front end's frame hook ran.
  virtual void afterFrame() {}
  /// Makes the files a checkpoint points to current (a failure is an output error).
  virtual void flush() {}
  /// Fills this output's part of the checkpoint and writes what goes beside its file.
  virtual void checkpoint(Checkpoint&, const std::filesystem::path&) {}
  /// A checkpoint file was pruned: remove what went beside it.
  virtual void pruned(const std::filesystem::path&) {}
  /// A numerical failure restored the last good state (mark: the series' length then).
  virtual void rewound(std::size_t, const RunCounters&) {}
  /// The end of the run: this output's files, each through end.attempt or as one attempt.
  virtual void finish(EndView&) {}
  /// True: finish() and record() also run when an output error stopped the run (the run's
  /// record: final.csv, run.json); the others are not finished then.
  virtual bool keptOnOutputError() const { return false; }
  /// Once the run's end is settled in run.info (exit code, message): run.json.
  virtual void record() {}
};

using OutputChannels = std::vector<std::unique_ptr<OutputChannel>>;

/// The outputs of a run, in the order they are called (outputs.cpp).
OutputChannels outputChannels(RunView& run);

// Shared by the outputs and the driver (outputs.cpp).

/// A file of the output folder (a resume reads its own files back): InvalidArgument naming
/// `what` when it is missing, not a regular file or unreadable.
std::string readText(const std::filesystem::path& path, const std::string& what);
/// The columns of a CSV text found by their header names (NaN where a row lacks one; a name
/// not in the header gives a column of NaN).
std::vector<std::vector<double>> csvColumns(std::string_view text,
                                            const std::vector<std::string>& wanted);
/// The scene's extent, as a centre and the largest side: the particles, the nozzles along
/// their paths, the boxes and meshes and the planes' points (walls.vtp's squares reach past
/// it on every side; field.vti samples a uniform field over it).
std::pair<Vec3, double> sceneCentreAndSize(const RunView& run);
/// The picture of a deposit's height map (docs/analysis.md "Height map pictures"): the cells
/// of its main window (mainWindow(), the strays' area named in the title), heights of the
/// covered cells, the others blank; the axes named by the world axis the plane's u and v lie
/// along.
render::HeatMap heightHeatMap(const DepositMetrics& m, const std::string& name);
/// heightHeatMap()'s picture without cells: the title and the axes' and value's labels.
render::HeatMap heightPicture(const DepositMetrics& m, const std::string& name);
/// "y" ("-y") when the unit vector a is +y (-y) within 1e-9, else `fallback` ("u", "v").
std::string axisName(const Vec3& a, const char* fallback);
/// What heightHeatMap() adds to the plane coordinates (u, v): along a world axis the
/// picture's coordinate is the world's, r . u = u + p . u (p the plane's point), else 0.
std::pair<double, double> pictureOffset(const DepositMetrics& m);
/// A resume of a file with a header and one line per frame (deposit.csv, line.csv): its
/// first `frames` + 1 lines into rows; a missing file leaves rows as they are (restarted).
void keepFrameLines(const std::filesystem::path& file, std::size_t frames, std::string& rows);

} // namespace electrodem::driver
