// The run driver: a scenario run into its output folder, as the command line has
// always done it. The run loop is electrodem::RunLoop; this file owns the files, the resume checks
// and the messages.
#include "electrodem/driver/run_session.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/driver/analyze.hpp"
#include "electrodem/driver/threads.hpp"
#include "electrodem/io/checkpoint.hpp"
#include "electrodem/io/output.hpp"
#include "electrodem/io/output_folder.hpp"
#include "electrodem/io/tracking_output.hpp"
#include "electrodem/render/frame_render.hpp"
#include "electrodem/render/plots.hpp"
#include "electrodem/sim/cluster_tracking.hpp"
#include "electrodem/sim/deposit.hpp"
#include "electrodem/sim/diagnose.hpp"
#include "electrodem/sim/impacts.hpp"
#include "electrodem/sim/line_metrics.hpp"
#include "electrodem/sim/observables.hpp"
#include "electrodem/sim/run.hpp"
#include "electrodem/sim/snapshot.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <memory>
#include <new>
#include <sstream>
#include <string_view>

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

/// The columns of timeseries.csv the plots need.
struct SeriesColumns {
  std::vector<double> t, dt, keTranslational, keRotational;
};

/// The columns of a CSV text found by their header names (NaN where a row lacks one; a name
/// not in the header gives a column of NaN).
std::vector<std::vector<double>> csvColumns(std::string_view text,
                                            const std::vector<std::string>& wanted) {
  std::vector<std::vector<double>> cols(wanted.size());
  std::istringstream in{std::string(text)};
  std::string line;
  if (!std::getline(in, line)) return cols;
  std::vector<std::string> names;
  {
    std::istringstream h(line);
    for (std::string cell; std::getline(h, cell, ',');) names.push_back(cell);
  }
  std::vector<std::size_t> at;
  for (const std::string& w : wanted)
    at.push_back(
        static_cast<std::size_t>(std::find(names.begin(), names.end(), w) - names.begin()));
  std::vector<double> row;
  while (std::getline(in, line)) {
    row.clear();
    std::istringstream r(line);
    for (std::string cell; std::getline(r, cell, ',');)
      row.push_back(std::strtod(cell.c_str(), nullptr));
    for (std::size_t k = 0; k < at.size(); ++k)
      cols[k].push_back(at[k] < row.size() ? row[at[k]] : std::nan(""));
  }
  return cols;
}

/// Reads t, dt, ke_translational and ke_rotational from timeseries.csv's text.
SeriesColumns seriesColumns(std::string_view text) {
  std::vector<std::vector<double>> c =
      csvColumns(text, {"t", "dt", "ke_translational", "ke_rotational"});
  return {std::move(c[0]), std::move(c[1]), std::move(c[2]), std::move(c[3])};
}

/// height_map.png's picture of the height map: the cell centres (u, v), heights of the
/// covered cells, the others blank (docs/analysis.md).
render::HeatMap heightHeatMap(const HeightMap& map, const std::string& name) {
  render::HeatMap h{.title = name + ": height map",
                    .xLabel = "u [m]",
                    .yLabel = "v [m]",
                    .valueLabel = "height [m]",
                    .x = {},
                    .y = {},
                    .value = {}};
  for (std::size_t iu = 0; iu < map.nu; ++iu)
    h.x.push_back(map.u0 + (static_cast<double>(iu) + 0.5) * map.h);
  for (std::size_t iv = 0; iv < map.nv; ++iv)
    h.y.push_back(map.v0 + (static_cast<double>(iv) + 0.5) * map.h);
  for (std::size_t c = 0; c < map.height.size(); ++c)
    h.value.push_back(map.covered[c] ? map.height[c] : std::nan(""));
  return h;
}

/// The printed line's files at the end of the run (docs/printing.md "Printed-line metrics"):
/// the two profiles, and when the range holds a deposit top_view.png (the height map with the
/// band's edges in red, the centre line dashed white and each slice's edges in green) and
/// cross_section.png (h(w), the level fraction x peak and the width at that level).
void writeLineFiles(const LineMetrics& line, const HeightMap& map, const std::string& name,
                    const fs::path& out) {
  writeFileAtomically(out / "line_profile_across.csv", lineProfileAcrossCsv(line));
  writeFileAtomically(out / "line_profile_along.csv", lineProfileAlongCsv(line));
  if (!line.valid) return;
  std::vector<render::MapLine> lines;
  auto straight = [&](double w, int colour, bool dashed) {
    const auto [u0, v0] = line.uvOf(line.sLo, w);
    const auto [u1, v1] = line.uvOf(line.sHi, w);
    lines.push_back({.x = {u0, u1}, .y = {v0, v1}, .colour = colour, .dashed = dashed});
  };
  straight(line.leftEdge, 3, false);
  straight(line.rightEdge, 3, false);
  straight(line.centreOffset, 0, true);
  for (const auto* edge : {&line.sliceLeft, &line.sliceRight}) {
    render::MapLine l{.x = {}, .y = {}, .colour = 4, .dashed = false};
    for (std::size_t j = 0; j < edge->size(); ++j) {
      if (!std::isfinite((*edge)[j])) continue;
      const auto [u, v] = line.uvOf(line.sliceS[j], (*edge)[j]);
      l.x.push_back(u);
      l.y.push_back(v);
    }
    lines.push_back(std::move(l));
  }
  render::HeatMap top = heightHeatMap(map, name);
  top.title = name + ": top view (band edges red, slice edges green)";
  render::writeHeatMap(top, out / "top_view.png", lines);
  // The profile with the two edges added as points at the level, so the width shows exactly.
  std::vector<std::pair<double, double>> pts{{line.leftEdge, line.fraction * line.peak},
                                             {line.rightEdge, line.fraction * line.peak}};
  for (std::size_t k = 0; k < line.profileW.size(); ++k)
    if (std::isfinite(line.profileH[k])) pts.emplace_back(line.profileW[k], line.profileH[k]);
  std::sort(pts.begin(), pts.end());
  std::vector<double> w, h, level, band;
  for (const auto& pt : pts) {
    w.push_back(pt.first);
    h.push_back(pt.second);
    level.push_back(line.fraction * line.peak);
    band.push_back(pt.first >= line.leftEdge && pt.first <= line.rightEdge ? level.back()
                                                                           : std::nan(""));
  }
  char widthLabel[64];
  std::snprintf(widthLabel, sizeof widthLabel, "width %.4g m", line.width);
  const std::array curves{
      render::Curve{.y = h, .label = "h(w)"},
      render::Curve{.y = level, .label = formatNumber(line.fraction) + " x peak"},
      render::Curve{.y = band, .label = widthLabel}};
  render::writeLinePlot(w, curves,
                        render::LinePlot{.title = name + ": cross-section",
                                         .xLabel = "w [m] (across the track)",
                                         .yLabel = "mean height [m]",
                                         .logY = false},
                        out / "cross_section.png");
}

/// deposit.png (docs/analysis.md): from deposit.csv's rows, the deposited share of each
/// species' feed, the mean and maximum thickness, and the footprint area against t.
void writeDepositPlot(std::string_view depositCsv, const std::vector<std::string>& species,
                      const std::vector<double>& feed, const std::string& name,
                      const fs::path& path) {
  std::vector<std::string> wanted{"t", "mean_thickness", "max_thickness", "footprint_area"};
  for (const std::string& s : species) wanted.push_back("deposited_mass_" + s);
  std::vector<std::vector<double>> c = csvColumns(depositCsv, wanted);
  for (std::size_t s = 0; s < species.size(); ++s)
    for (double& m : c[4 + s]) m = feed[s] > 0.0 ? m / feed[s] : std::nan("");
  std::vector<render::Panel> panels(3);
  panels[0].plot = {.title = name + ": deposit",
                    .xLabel = "t [s]",
                    .yLabel = "deposited / feed mass",
                    .logY = false};
  for (std::size_t s = 0; s < species.size(); ++s)
    panels[0].curves.push_back({.y = c[4 + s], .label = species[s]});
  panels[1].plot = {.title = "", .xLabel = "t [s]", .yLabel = "thickness [m]", .logY = false};
  panels[1].curves = {{.y = c[1], .label = "mean"}, {.y = c[2], .label = "max"}};
  panels[2].plot = {.title = "", .xLabel = "t [s]", .yLabel = "footprint [m^2]", .logY = false};
  panels[2].curves = {{.y = c[3], .label = "area"}};
  render::writeLinePanels(c[0], panels, path);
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

/// The particles with a marker at each feed's nozzle at 65 times from the start to the end
/// (radius: the largest member's), so that the camera frames the print ([[feed]]).
ParticleStore withNozzles(const ParticleStore& s, const std::vector<Feed>& feeds, double duration,
                          const SpeciesTable& species) {
  ParticleStore view = s;
  for (const Feed& f : feeds) {
    double r = 0.0;
    for (const FeedMember& m : f.params().members) r = std::max(r, m.radius);
    // Along the whole path (a raster's corners too, not only its start, middle and end).
    constexpr int kSamples = 64;
    for (int k = 0; k <= kSamples; ++k) {
      ParticleSpec p;
      p.position = f.nozzlePosition(duration * k / kSamples);
      p.radius = r;
      p.species = f.params().members.front().species;
      view.add(p, species);
    }
  }
  return view;
}

} // namespace

std::string checkCheckpointEvery(const std::string& given) {
  return parseCheckpointEvery(given, nullptr);
}

RunResult runScenario(const RunRequest& o, const RunHooks& hooks) {
  const auto start = std::chrono::system_clock::now();
  const auto t0 = std::chrono::steady_clock::now();
  const bool resuming = !o.resume.empty();
  const bool given = !o.scenario.empty() || o.parsed.has_value();
  if (resuming && (given || !o.overrides.empty() || !o.out.empty()))
    throw InvalidArgument("--resume DIR continues the run in DIR with DIR/scenario.resolved.toml: "
                          "give no scenario file, --set or --out with it");
  if (!resuming && !given) throw InvalidArgument("run: give a scenario file, or --resume DIR");
  if (!o.scenario.empty() && o.parsed)
    throw InvalidArgument("run: give a scenario file or a parsed scenario, not both");
  const std::string scenarioName = o.parsed && o.scenario.empty() ? o.parsed->fileName : o.scenario;
  // Bad input (exit 2) is found here, before anything is written: the scenario and, on
  // --resume, the checkpoint and the files it continues.
  fs::path out = o.resume;
  std::optional<Resumed> res;
  // The output folder's lock, held until the run ends: taken before a --resume
  // reads anything of the folder, and before a new run writes anything into it.
  std::optional<OutputFolderLock> lock;
  if (resuming) {
    std::error_code dec;
    if (!fs::is_directory(out, dec))
      throw InvalidArgument("--resume " + out.string() +
                            ": not a folder; accepted: the output folder of an earlier run");
    lock.emplace(out, "--resume");
    res = readResume(out, o.seriesEvery);
  }
  const Checkpoint* ck = res ? &res->ck : nullptr;
  const io::Scenario sc =
      resuming ? io::loadScenario((out / "scenario.resolved.toml").string(), {}) : newScenario(o);
  // A law switched by --set: the keys of the old choice that were dropped (io::Scenario).
  for (const std::string& w : sc.warnings) std::cerr << "electrodem: warning: " << w << "\n";
  io::BuiltScenario b = io::build(sc);
  if (!resuming) out = o.out.empty() ? fs::path("out") / b.name : fs::path(o.out);
  std::vector<InputRecord> inputs;
  for (const io::InputFileDigest& d : b.inputFiles)
    inputs.push_back({d.role, d.path, d.bytes, d.fnv1a64});
  if (res) checkInputs(*res, inputs);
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
    log.line(resuming ? "electrodem " + std::string(ELECTRODEM_VERSION) + " run --resume " +
                            out.string() + " from " + res->file.filename().string() +
                            " at t = " + formatNumber(ck->state.time) + " s"
                      : "electrodem " + std::string(ELECTRODEM_VERSION) + " run " + scenarioName +
                            " -> " + out.string() + " (" + std::to_string(b.particles.size()) +
                            " particles)",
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
  std::string resolvedText = res ? res->resolvedText : std::string();
  if (!resuming) {
    resolvedText = io::resolvedToml(sc);
    writeFileAtomically(out / "scenario.resolved.toml", resolvedText);
  }
  const std::uint64_t scenarioHash = fnv1a64(resolvedText);

  RunInfo info;
  info.version = ELECTRODEM_VERSION;
  info.gitCommit = ELECTRODEM_GIT_COMMIT;
  const ThreadSettings threads = threadSettings();
  info.threads = threads.count;
  info.waitPolicy = threads.waitPolicy;
  info.waitPolicySetBy = threads.setBy;
  info.scenario = ck ? ck->run.scenario : scenarioName;
  info.start = ck ? std::chrono::system_clock::from_time_t(
                        static_cast<std::time_t>(ck->run.startUnixSeconds))
                  : start;
  // [domain] on_exit = "remove": particles that leave are removed and counted, and
  // the outputs carry ids and a lost count; a periodic axis adds the image counts. Without
  // either, every output is what it was before.
  const DomainBox* domain = b.domain ? &*b.domain : nullptr;
  const bool removing = domain && domain->removes();
  const bool removingFar = domain && domain->removesFar(); // a lost_far count too
  const bool periodic = domain && domain->anyPeriodic();
  System sys(std::move(b.particles), b.species, b.model, b.neighbors);
  std::unique_ptr<Integrator> integ = b.makeIntegrator();
  // [[feed]]: the sources the run loop draws from after every step.
  std::vector<Feed> feeds;
  for (const FeedParams& p : b.feeds) feeds.emplace_back(p, sys.forceField().species());
  // Pictures: one fixed camera for the whole run, fitted to the initial state (and the
  // nozzles' path).
  const render::Camera camera = render::fitCamera(
      feeds.empty() ? sys.particles()
                    : withNozzles(sys.particles(), feeds, b.duration, sys.forceField().species()),
      sys.forceField().model().walls);
  // Deposit metrics (docs/analysis.md): the nozzle axis through the initial centre of mass
  // and the feed per species, from the scenario's particles also when resuming.
  const DepositSetup depositSetupAtStart =
      depositSetup(sys.particles(), sys.forceField().species().size(), sc.analysis.substrateWall,
                   sc.analysis.cellSize);
  const DepositOptions& depositOptions = depositSetupAtStart.options;
  const std::vector<double>& feedMass = depositSetupAtStart.initialFeed;
  // Printed-line metrics (docs/printing.md): per frame and at the end when [analysis] line
  // gives a track (by default a [[feed]] with a line path).
  auto lineTrackAt = [&](double t) -> std::optional<LineTrack> {
    const Wall* w = substrateWallOf(sys.forceField().model().walls, sc.analysis.substrateWall);
    if (!w) return std::nullopt;
    return io::lineTrack(sc, w->plane.normal, t);
  };
  const bool lineOn = lineTrackAt(0.0).has_value();
  std::string lineRows = lineCsvHeader();
  std::vector<std::string> speciesNames;
  for (std::size_t k = 0; k < sys.forceField().species().size(); ++k)
    speciesNames.push_back(sys.forceField().species()[k].name);
  // The later outputs (docs/analysis.md), from the initial state also when resuming: the
  // impact recorder (a particle created touching a wall has no impact) and the droplet
  // tracker.
  ImpactRecorder impacts(sys);
  ClusterTracker tracker(ClusterTrackingOptions{.minSize = sc.analysis.dropletMinSize});
  std::string clusterRows = clustersCsvHeader(), eventRows = clusterEventsCsvHeader();
  if (ck) {
    try {
      restore(ck->state, sys, *integ);
      if (ck->feeds.size() != feeds.size())
        throw InvalidArgument("holds the states of " + std::to_string(ck->feeds.size()) +
                              " feeds; the scenario has " + std::to_string(feeds.size()));
      for (std::size_t k = 0; k < feeds.size(); ++k) feeds[k].restore(ck->feeds[k]);
    } catch (const InvalidArgument& e) {
      throw CheckpointError("checkpoint " + res->file.string() + ": " + e.what());
    }
    if (!o.quiet)
      std::cerr << "electrodem: resuming " << out.string() << " from "
                << res->file.filename().string() << " at t = " << sys.time() << " s ("
                << ck->run.steps << " steps)\n";
  }
  std::string depositRows = depositCsvHeader(speciesNames);
  const RunLoop* run = nullptr; // the run loop, set below: the observers read its counters
  TimeSeriesWriter series(out / "timeseries.csv", 2.0, removing,
                          (feeds.empty() ? std::string() : feedSeriesHeader(feeds.size())) +
                              (removingFar ? ",lost_far" : ""));
  FrameSeriesWriter frames(out, FrameFields{.ids = removing, .images = periodic});
  std::vector<fs::path> pictures;
  std::vector<double> pictureTimes;
  RunCounters resumedCounters;
  if (ck) {
    series.resume(std::move(res->seriesText), ck->run.seriesRows);
    series.flush(); // rows the interrupted run wrote after the checkpoint are gone
    frames.resume(ck->run.frames);
    // deposit.csv and line.csv: the rows of the frames the checkpoint knows (one per frame),
    // as in series.
    auto keepRows = [&](const char* name, std::string& rows) {
      try {
        std::istringstream in(readText(out / name, name));
        std::string line, kept;
        for (std::size_t k = 0; k <= ck->run.frames.size() && std::getline(in, line); ++k)
          kept += line + "\n";
        rows = kept;
      } catch (const InvalidArgument&) { // NOLINT(bugprone-empty-catch): a missing file restarts
      }
    };
    keepRows("deposit.csv", depositRows);
    if (lineOn) keepRows("line.csv", lineRows);
    // The droplet files keep the rows of the frames the checkpoint knows; impacts.csv its
    // rows up to the checkpoint's time (written with every checkpoint); the tracker goes on
    // from the state kept beside the checkpoint (docs/analysis.md "Resume").
    const std::size_t known = ck->run.frames.size();
    for (auto [name, rows] :
         {std::pair{"clusters.csv", &clusterRows}, std::pair{"cluster_events.csv", &eventRows}}) {
      std::error_code fec;
      if (fs::is_regular_file(out / name, fec))
        *rows = keepFrameRows(readText(out / name, name), known);
    }
    std::error_code iec;
    if (fs::is_regular_file(out / "impacts.csv", iec))
      impacts.resume(readImpactsCsv(readText(out / "impacts.csv", "impacts.csv"), speciesNames,
                                    ck->state.time, (out / "impacts.csv").string()));
    const fs::path state = fs::path(res->file).replace_extension(".clusters");
    if (fs::is_regular_file(state, iec))
      tracker.restore(parseClusterState(readText(state, "--resume"), state.string()));
    else // an older checkpoint: ids go on after the kept ones; the next frame's clusters appear
      tracker.restore({.nextId = nextClusterId(clusterRows, eventRows), .members = {}});
    for (const auto& [t, file] : ck->run.frames) {
      pictures.push_back((out / file).replace_extension(".png"));
      pictureTimes.push_back(t);
    }
    resumedCounters = {
        ck->run.steps, ck->run.restarts, ck->run.seriesRows,         ck->run.warnedEps,
        ck->run.lost,  ck->run.lostIds,  ck->run.lostFar.value_or(0)};
  }
  // The feed of the deposit metrics: the initial particles and what the [[feed]]s inserted
  // so far (per frame and at the end).
  auto fedSoFar = [&] { return fedMass(feedMass, feeds); };
  // impacts.csv is an output, and what a resume needs beyond the state: written before the
  // checkpoint that points to it.
  auto writeImpacts = [&] {
    writeFileAtomically(out / "impacts.csv", impactsCsv(impacts.impacts(), speciesNames));
  };
  auto writeFrame = [&] {
    const StateAnalysis analysis = analyze(sys);
    const fs::path vtp = frames.write(sys, analysis);
    // Per frame only, never per step: the metrics cost one pass and a grid.
    DepositMetrics deposit = computeDeposit(sys, analysis, depositOptions);
    if (removing) deposit.lost = run ? run->counters().lost : 0;
    setFeed(deposit, fedSoFar());
    depositRows +=
        depositCsvRow(sys.time(), deposit, impactStats(impacts.impacts(), speciesNames.size()));
    writeFileAtomically(out / "deposit.csv", depositRows);
    if (lineOn) {
      lineRows +=
          lineCsvRow(sys.time(), computeLine(deposit, sys.particles(), *lineTrackAt(sys.time()),
                                             sc.analysis.lineOptions));
      writeFileAtomically(out / "line.csv", lineRows);
    }
    // The droplets of this frame (per frame only, as the deposit).
    const ClusterFrame droplets =
        tracker.update(sys.particles(), analysis.clusters, deposit.deposited);
    clusterRows += clustersCsvRows(sys.time(), frames.frames() - 1, droplets);
    eventRows += clusterEventsCsvRows(sys.time(), frames.frames() - 1, droplets);
    writeFileAtomically(out / "clusters.csv", clusterRows);
    writeFileAtomically(out / "cluster_events.csv", eventRows);
    writeImpacts();
    fs::path png = vtp;
    png.replace_extension(".png");
    std::vector<Vec3> nozzles;
    for (const Feed& f : feeds) nozzles.push_back(f.nozzlePosition(sys.time()));
    render::writeFramePng(sys.particles(), sys.forceField().model().walls, camera, sys.time(),
                          b.name, png, nozzles);
    pictures.push_back(png);
    pictureTimes.push_back(sys.time());
    if (hooks.frame) hooks.frame(sys, frames.frames() - 1);
  };
  // The run loop; its observers write the files. `run` is set right below.
  // Checkpoints: the complete state after an accepted step, the last two kept.
  const fs::path ckDir = out / "checkpoints";
  auto writeCheckpointNow = [&](bool impactsWritten = false) {
    series.flush();
    const RunCounters& n = run->counters();
    Checkpoint c;
    c.run.scenario = info.scenario;
    c.run.scenarioHash = scenarioHash;
    c.run.startUnixSeconds =
        static_cast<std::int64_t>(std::chrono::system_clock::to_time_t(info.start));
    c.run.wallSeconds = wall();
    c.run.steps = n.steps;
    c.run.restarts = n.restarts;
    c.run.seriesEvery = seriesEvery;
    c.run.checkpointEvery = ckSpec;
    c.run.warnedEps = n.warnedEps;
    c.run.seriesBytes = series.content().size();
    c.run.seriesRows = series.rows();
    c.run.seriesHash = fnv1a64(series.content());
    c.run.frames = frames.entries();
    c.run.inputs = inputs;
    c.run.lost = n.lost;
    c.run.lostIds = n.lostIds;
    if (removingFar) c.run.lostFar = n.lostFar;
    c.state = capture(sys, *integ);
    for (const Feed& f : feeds) c.feeds.push_back(f.state());
    fs::create_directories(ckDir);
    char name[64];
    std::snprintf(name, sizeof name, "%s%012zu%s", kCheckpointPrefix, n.steps, kCheckpointSuffix);
    const fs::path file = ckDir / name;
    // What a resume needs beyond the state, before the checkpoint that points to it: every
    // impact so far, and the tracker's state (beside the checkpoint, pruned with it).
    if (!impactsWritten) writeImpacts();
    writeFileAtomically(fs::path(file).replace_extension(".clusters"),
                        clusterStateText(tracker.state()));
    writeCheckpoint(file, c);
    const std::vector<fs::path> all = checkpointFiles(ckDir);
    for (std::size_t i = 0; i + 2 < all.size(); ++i) {
      fs::remove(all[i]);
      fs::remove(fs::path(all[i]).replace_extension(".clusters"));
    }
    return file;
  };
  RunObservers observers;
  observers.wall = wall;
  observers.step = [&](const System& s, const StepRecord& rec) {
    impacts.observe(s); // first wall contacts: per step, O(N W)
    if (hooks.progress) hooks.progress(rec, wall());
  };
  observers.seriesRow = [&](std::size_t step, const StepRecord& rec, const Observables& obs,
                            std::uint64_t lost) {
    series.append(step, rec, obs, lost,
                  (feeds.empty() ? std::string() : feedSeriesColumns(feeds, rec.t)) +
                      (removingFar ? "," + std::to_string(run->counters().lostFar) : ""));
  };
  observers.warning = [&](const std::string& msg) {
    std::fprintf(stderr, "\n%s\n", msg.c_str());
    log.line(msg, wall());
  };
  observers.removed = [&](std::span<const std::uint64_t> ids, bool far) {
    std::string list;
    for (const std::uint64_t id : ids)
      if (list.size() < 200) list += (list.empty() ? "" : ", ") + std::to_string(id);
    log.line("t = " + formatNumber(sys.time()) + " s: removed " + std::to_string(ids.size()) +
                 (far ? " particle(s) far from every nozzle (ids "
                      : " particle(s) outside [domain] (ids ") +
                 list + (list.size() >= 200 ? ", ..." : "") + "), " +
                 std::to_string(run->counters().lost) + " lost in all",
             wall());
  };
  observers.frame = [&](const System&, std::size_t index) {
    writeFrame();
    if (index == 0) return;
    series.flush();
    const RunCounters& n = run->counters();
    char msg[160];
    std::snprintf(msg, sizeof msg, "frame %zu: t = %.6g s, %zu steps, %zu restarts, dt %.3g s",
                  index, sys.time(), n.steps, n.restarts, run->lastDt());
    log.line(msg, wall());
  };
  observers.checkpoint = [&](const System& s) {
    // The outputs first, outside the try: a timeseries.csv or impacts.csv that cannot be
    // written is an output error (exit 4), not "checkpoint not written".
    series.flush();
    writeImpacts();
    try {
      const fs::path file = writeCheckpointNow(true);
      log.line("checkpoint " + file.filename().string() + " at t = " + formatNumber(s.time()) +
                   " s",
               wall());
    } catch (const std::exception& e) { // a failed checkpoint need not end the run
      std::cerr << "\nelectrodem: warning: checkpoint not written: " << e.what() << "\n";
      log.line(std::string("warning: checkpoint not written: ") + e.what(), wall());
    }
  };
  observers.stopRequested = hooks.stopRequested;
  observers.mark = [&] { return series.content().size(); };
  observers.rewound = [&](std::size_t bytes, const RunCounters& n) {
    series.resume(std::string(series.content().substr(0, bytes)), n.seriesRows);
    impacts.rewindTo(sys.time());
  };
  RunSchedule schedule;
  schedule.duration = b.duration;
  schedule.outputInterval = b.outputInterval;
  schedule.seriesEvery = seriesEvery;
  schedule.sortEvery = b.neighbors.sortEvery;
  schedule.checkpointSimSeconds = every.simSeconds;
  schedule.checkpointWallSeconds = every.wallSeconds;
  schedule.domain = domain;
  schedule.feeds = feeds.empty() ? nullptr : &feeds;
  RunLoop loop(sys, *integ, schedule, std::move(observers), std::move(resumedCounters),
               frames.frames(), frames.frames() > 0 ? frames.entries().back().first : 0.0);
  run = &loop;

  auto progressDone = [&] {
    if (hooks.progressDone) hooks.progressDone();
  };
  RunResult result;
  result.out = out;
  auto record = [&](int code, const std::string& status, const std::string& message) {
    const RunCounters& n = loop.counters();
    info.wallSeconds = wall();
    info.simulatedTime = sys.time();
    info.steps = n.steps;
    info.restarts = n.restarts;
    info.exitCode = code;
    info.exitStatus = status;
    info.message = message;
    info.removal = removing;
    info.lost = n.lost;
    info.lostIds = n.lostIds;
    if (removingFar) info.lostFar = n.lostFar;
  };
  auto ended = [&](int code) {
    result.exitCode = code;
    result.status = info.exitStatus;
    result.message = info.message;
    result.time = sys.time();
    result.steps = loop.counters().steps;
    result.restarts = loop.counters().restarts;
    result.frames = frames.frames();
    return result;
  };
  // The end of a run, however it ended: every file is tried on its own, so one that cannot be
  // written (or a frame picture that cannot be read back for the montage) does not keep the
  // others, run.json last, from being written. Such a failure turns a success into an output
  // error (exit 4); after a numerical failure or an interruption the code stays and the
  // message says what else went wrong.
  auto finish = [&](int code, std::string status, std::string message) {
    progressDone();
    std::string failed;
    auto attempt = [&](auto&& write) {
      try {
        write();
      } catch (const std::exception& e) {
        std::cerr << "\nelectrodem: output error: " << outputFailureText(e) << "\n";
        if (failed.empty()) failed = outputFailureText(e);
      }
    };
    attempt([&] { series.flush(); });
    attempt([&] { writeFileAtomically(out / "final.csv", finalCsv(sys.particles(), periodic)); });
    std::optional<DepositMetrics> finalDeposit;
    attempt([&] {
      DepositMetrics deposit = computeDeposit(sys, depositOptions);
      if (removing) deposit.lost = loop.counters().lost;
      setFeed(deposit, fedSoFar()); // run.json had the initial particles only (0 for a feed)
      info.deposit = depositJson(deposit, speciesNames);
      writeFileAtomically(out / "height_map.csv", heightMapCsv(deposit.map));
      // [analysis] conductivity (docs/analysis.md): of the final state, the footprint its
      // cross-section; a solve that fails is reported in the object.
      if (sc.analysis.conductivity)
        info.conductivity = conductivityObject(sys, sc.analysis, deposit.footprintArea);
      // height_map.png: only when something is deposited (an empty map is not an error).
      if (!deposit.map.height.empty())
        render::writeHeatMap(heightHeatMap(deposit.map, b.name), out / "height_map.png");
      finalDeposit = std::move(deposit);
    });
    if (lineOn && finalDeposit)
      attempt([&] {
        const LineMetrics line = computeLine(*finalDeposit, sys.particles(),
                                             *lineTrackAt(sys.time()), sc.analysis.lineOptions);
        info.line = lineJson(line);
        writeLineFiles(line, finalDeposit->map, b.name, out);
      });
    attempt([&] {
      info.impacts = impactsJson(impacts.impacts(), speciesNames);
      writeImpacts();
    });
    attempt([&] {
      writeDepositPlot(depositRows, speciesNames, feedMass, b.name, out / "deposit.png");
    });
    // The plots of the time series: dt against t as the paper's Fig. 13, and the
    // kinetic energies; each its own attempt.
    const SeriesColumns cols = seriesColumns(series.content());
    // A run that failed or stopped before its first series row has nothing to plot (no file,
    // as height_map.png without a deposit; not an output error).
    if (!cols.t.empty()) {
      attempt([&] {
        const std::array curves{render::Curve{.y = cols.dt, .label = "dt"}};
        render::writeLinePlot(cols.t, curves,
                              render::LinePlot{.title = b.name + ": time step",
                                               .xLabel = "t [s]",
                                               .yLabel = "dt [s]",
                                               .logY = true},
                              out / "timestep.png");
      });
      attempt([&] {
        const std::array curves{render::Curve{.y = cols.keTranslational, .label = "translational"},
                                render::Curve{.y = cols.keRotational, .label = "rotational"}};
        render::writeLinePlot(cols.t, curves,
                              render::LinePlot{.title = b.name + ": kinetic energy",
                                               .xLabel = "t [s]",
                                               .yLabel = "kinetic energy [J]",
                                               .logY = false},
                              out / "energy.png");
      });
    }
    if (!pictures.empty())
      attempt([&] { render::writeMontage(pictures, pictureTimes, out / "montage.png", 4, 0.5); });
    if (!failed.empty()) {
      if (code == kExitOk) {
        code = kExitOutputError;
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
    if (!failed.empty() && code == kExitOk) code = kExitOutputError; // run.json itself failed
    return ended(code);
  };
  // An output file could not be written (disk full, file size limit): stop, say which file,
  // and write what still can be written (each file is whole or absent: no partial files).
  // Memory that ran out during the run (std::bad_alloc) ends it the same way, with its code.
  auto outputFailure = [&](const std::string& what, int code = kExitOutputError,
                           const std::string& status = "output error") {
    progressDone();
    const std::string msg = what + "; the run stopped at t = " + formatNumber(sys.time()) +
                            " s; the files in " + out.string() +
                            " are complete (each is written whole or not at all)";
    std::cerr << "\nelectrodem: " << status << ": " << msg << "\n";
    record(code, status, msg);
    // Each on its own: one that does not fit does not keep the others from being tried.
    auto attempt = [&](auto&& write) {
      try {
        write();
      } catch (const std::exception& again) {
        std::cerr << "electrodem: output error: " << outputFailureText(again) << "\n";
      }
    };
    attempt([&] { log.line("output error: " + msg, wall()); });
    attempt([&] { writeFileAtomically(out / "final.csv", finalCsv(sys.particles(), periodic)); });
    attempt([&] { writeFileAtomically(out / "run.json", runJson(info)); });
    return ended(code);
  };
  if (hooks.started) hooks.started(b.duration); // from here a stop ends the run with its outputs
  RunLoop::Outcome outcome = RunLoop::Outcome::Finished;
  try {
    outcome = loop.advance();
  } catch (const OutputError& e) {
    return outputFailure(e.what());
  } catch (const fs::filesystem_error& e) {
    return outputFailure(e.what());
  } catch (const std::bad_alloc&) {
    return outputFailure("memory ran out during the run (std::bad_alloc): the particles, their "
                         "lists or the outputs need more than this process can get",
                         kExitOutOfMemory, "out of memory");
  }
  if (outcome == RunLoop::Outcome::Failed) {
    // The state shown is the kept one: the checkpoint, the frame and final.csv hold it.
    const RunLoop::Failure& f = *loop.failure();
    std::string report = f.report;
    char tGood[32];
    std::snprintf(tGood, sizeof tGood, "%.6g", sys.time());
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
    progressDone();
    std::cerr << "\nelectrodem: numerical failure: " << report << "\n";
    try { // a log that cannot take the report does not change what failed
      log.line("numerical failure: " + report, wall());
    } catch (const OutputError& le) {
      std::cerr << "electrodem: warning: " << le.what() << "\n";
    }
    return finish(kExitNumerical, "numerical failure", report);
  }
  if (outcome == RunLoop::Outcome::Stopped) {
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
    const int sig = hooks.stopSignal ? hooks.stopSignal() : SIGINT;
    return finish(128 + sig, "interrupted", sig == SIGTERM ? "SIGTERM" : "SIGINT");
  }
  RunResult done = finish(kExitOk, "success", "");
  if (done.exitCode != kExitOk) return done;
  std::ostringstream summary;
  summary << b.name << ": t = " << sys.time() << " s, " << loop.counters().steps << " steps, "
          << loop.counters().restarts << " restarts, final dt " << integ->currentDt() << " s, "
          << frames.frames() << " frames, ";
  if (removing) summary << loop.counters().lost << " particles lost, ";
  summary << "wall " << info.wallSeconds << " s, " << threads.count
          << (threads.count == 1 ? " thread" : " threads") << " (wait " << threads.waitPolicy
          << ") -> " << out.string();
  done.summary = summary.str();
  try {
    log.line(done.summary, wall());
  } catch (const OutputError& e) { // the run's files are complete; the log's last line is not
    std::cerr << "electrodem: output error: " << e.what() << "\n";
    done.exitCode = kExitOutputError;
    done.status = "output error";
    done.message = e.what();
  }
  return done;
}

} // namespace electrodem::driver
