#pragma once
// Output files (atomic writes and number formats: io/files.hpp): the time series, VTK frames and
// their ParaView collection, the final state and the run record. Formatting functions return the
// file content as a string; only writeFileAtomically and the writers touch the disk.
#include "electrodem/integrate/step_record.hpp"
#include "electrodem/io/files.hpp"
#include "electrodem/io/vtk_xml.hpp"
#include "electrodem/sim/conductivity.hpp"
#include "electrodem/sim/deposit.hpp"
#include "electrodem/sim/domain.hpp"
#include "electrodem/sim/feed.hpp"
#include "electrodem/sim/impacts.hpp"
#include "electrodem/sim/line_metrics.hpp"
#include "electrodem/sim/observables.hpp"

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace electrodem {

class System;
class ParticleStore;

/// timeseries.csv: one row per accepted step.
///
/// Columns (header row first): step, t, dt, sweeps, error, restarts, ke_translational,
/// ke_rotational, contacts, bonds, clusters, substrate_contacts, largest_eps, clusters_ge20,
/// and, only with a lost column ([domain] on_exit = "remove"), lost: the particles removed
/// for leaving the domain up to that step, cumulative (LAMMPS' lost atoms).
/// contacts are particle-particle contacts; bonds count particle-particle and particle-wall
/// bonds; substrate_contacts are particles touching any wall (see Observables).
///
/// Atomicity: rows accumulate in memory and flush() rewrites the whole file with
/// writeFileAtomically. append() flushes by itself when autoFlushSeconds of wall time have
/// passed since the last flush (0: every row), so after a crash the file holds every row up
/// to the last flush, complete, and the cost of rewriting is bounded by the flush interval.
/// Call flush() at output points and at the end; the destructor flushes too (errors there
/// are swallowed).
class TimeSeriesWriter {
public:
  /// extraHeader: columns after the standard ones (",a,b"; [[feed]]: feedSeriesHeader()).
  explicit TimeSeriesWriter(std::filesystem::path path, double autoFlushSeconds = 2.0,
                            bool lostColumn = false, std::string extraHeader = {});
  ~TimeSeriesWriter();
  TimeSeriesWriter(const TimeSeriesWriter&) = delete;
  TimeSeriesWriter& operator=(const TimeSeriesWriter&) = delete;

  /// The header line, without the newline (with the lost column at the end when asked).
  static std::string header(bool lostColumn = false);
  /// Formats one row (no newline); lost is written only when given.
  static std::string row(std::size_t step, const StepRecord& rec, const Observables& obs,
                         std::optional<std::uint64_t> lost = std::nullopt);

  /// Appends a row; lost goes into the lost column (ignored without one); extra (",x,y")
  /// fills the extra columns.
  void append(std::size_t step, const StepRecord& rec, const Observables& obs,
              std::uint64_t lost = 0, std::string_view extra = {});
  /// Rewrites the file with every row so far (no-op when nothing changed since the last one).
  void flush();
  std::size_t rows() const { return rows_; }
  const std::filesystem::path& path() const { return path_; }
  /// The file's content as of the next flush (header and rows).
  std::string_view content() const { return content_; }
  /// Continues a series (checkpoint resume): content (header and rows) replaces what the
  /// writer holds and is written at the next flush.
  void resume(std::string content, std::size_t rows);

private:
  std::filesystem::path path_;
  std::string content_;
  std::size_t rows_ = 0;
  bool dirty_ = true;
  bool lostColumn_ = false;
  std::chrono::duration<double> autoFlush_;
  std::chrono::steady_clock::time_point lastFlush_;
};

/// [[feed]] columns of timeseries.csv (docs/printing.md), after the others: per
/// feed k, feedK_nozzle_x/y/z (the nozzle's position at the row's time [m]) and
/// feedK_requested/inserted/shortfall (particles, cumulative over the run).
std::string feedSeriesHeader(std::size_t feeds);
std::string feedSeriesColumns(std::span<const Feed> feeds, double t);

/// Point data a frame carries beyond the standard set: both off gives the frames
/// of before, byte for byte.
struct FrameFields {
  bool ids = false;    ///< "id" (UInt64): the particles' persistent ids (particles can go)
  bool images = false; ///< "image" (Int32, 3 components): periodic image counts
  /// The point data's encoding ([output] vtk_format): ASCII inline, or appended raw or base64.
  io::VtkFormat format = io::VtkFormat::Ascii;
};

/// One frame as VTK XML PolyData (.vtp): a point and a vertex cell per particle, field data
/// TimeValue = sys.time() and species_names (a String array: the name of species code k is
/// its k-th string), and point data radius, species, velocity (3), angular_velocity (3),
/// charge, contacts, bonds, cluster_id (per-particle counts and ids from the analysis), then id
/// and image when `fields` asks for them. The field data is ASCII in every format; the point
/// data, points and vertices as fields.format says (io/vtk_xml.hpp).
std::string vtpFrame(const System& sys, const StateAnalysis& analysis, FrameFields fields = {});
/// Same, computing the analysis.
std::string vtpFrame(const System& sys, FrameFields fields = {});

/// ParaView collection (.pvd) listing (time, file) pairs; file names are written as given
/// (relative to the .pvd file) and XML-escaped.
std::string pvdCollection(const std::vector<std::pair<double, std::string>>& frames);

/// "frame_NNNN.vtp" (at least four digits).
std::string frameFileName(std::size_t index);

/// Writes frames/frame_NNNN.vtp and rewrites frames.pvd under a directory at each call, both
/// atomically. Creates the frames/ folder.
class FrameSeriesWriter {
public:
  explicit FrameSeriesWriter(std::filesystem::path outDir, FrameFields fields = {});
  /// Writes the next frame at sys.time(); returns its path.
  std::filesystem::path write(const System& sys, const StateAnalysis& analysis);
  std::size_t frames() const { return frames_.size(); }
  /// The (time, file) pairs written so far, files relative to the output folder.
  const std::vector<std::pair<double, std::string>>& entries() const { return frames_; }
  /// Continues a series (checkpoint resume): the next frame gets index frames.size().
  void resume(std::vector<std::pair<double, std::string>> frames) { frames_ = std::move(frames); }

private:
  std::filesystem::path dir_;
  FrameFields fields_;
  std::vector<std::pair<double, std::string>> frames_;
};

/// final.csv: header id,species,radius,x,y,z,vx,vy,vz,wx,wy,wz and one row per particle,
/// numbers in shortest round-trip form (reading them back gives the same doubles). id is the
/// persistent id (ParticleStore::id: the index while no particle was removed). With images
/// (a periodic [domain]) the columns ix,iy,iz follow: the image counts, so that the unwrapped
/// position is x + ix (hi.x - lo.x), and so on; x,y,z stay the wrapped position.
std::string finalCsv(const ParticleStore& particles, bool images = false, bool charges = false);

/// What run.json records.
struct RunInfo {
  std::string version;   ///< library version, e.g. "0.1.0"
  std::string gitCommit; ///< commit hash as passed in ("unknown" when not known)
  std::string scenario;  ///< scenario name or path
  std::chrono::system_clock::time_point start;
  double wallSeconds = 0.0;
  double simulatedTime = 0.0;
  std::size_t steps = 0;
  std::size_t restarts = 0;
  /// The threads (0: not recorded) and how they wait: "passive", "active", "default", and
  /// who set it ("electrodem", "environment", "" for the runtime's default).
  int threads = 0;
  std::string waitPolicy, waitPolicySetBy;
  int processes = 1;      ///< MPI ranks the run was spread over (threads per rank above)
  int exitCode = 0;       ///< process exit code (0, 2, 3, 4, 130, 143)
  std::string exitStatus; ///< "success", "numerical failure", "output error", "interrupted"
  std::string message;    ///< error message, empty on success
  /// [domain] on_exit = "remove": the particles removed so far and the ids of the first
  /// ones (at most kLostIdsKept), in the order they were lost.
  bool removal = false;
  std::uint64_t lost = 0;
  std::vector<std::uint64_t> lostIds;
  /// [domain] far_distance: of the lost, those removed far from every nozzle (none: no key).
  std::optional<std::uint64_t> lostFar;
  /// The "deposit" object (depositJson) at the end of the run; empty: no such key.
  std::string deposit;
  /// The "conductivity" object (conductivityJson) at the end of the run ([analysis]
  /// conductivity = true); empty: no such key.
  std::string conductivity;
  /// The "impacts" object (impactsJson of io/tracking_output.hpp); empty: no such key.
  std::string impacts;
  /// The "line" object (lineJson) at the end of the run; empty: no such key.
  std::string line;
};

// kLostIdsKept: electrodem/sim/domain.hpp (the run loop keeps the ids).

/// run.json: {"version", "git_commit", "scenario", "start_time" (ISO 8601 UTC),
/// "wall_time_s", "simulated_time_s", "steps", "restarts", ["lost", "lost_ids" only with
/// removal], "exit_code", "exit_status", "message"}, strings JSON-escaped.
std::string runJson(const RunInfo& info);

/// deposit.csv (docs/analysis.md): the header t,deposited,in_flight,lost,deposited_mass,
/// footprint_area,radius_of_gyration,centroid_offset,mean_thickness,max_thickness,roughness,
/// coverage,largest_overlap,bonded_fraction (lost 0 without removal) then
/// deposited_<s>,in_flight_<s>, deposited_mass_<s>,in_flight_mass_<s> per species name s, then
/// packing_fraction,solid_volume,envelope_volume and per species mass_fraction_<s>,
/// feed_mass_fraction_<s>,enrichment_<s>,impacts_<s>,mean_impact_speed_<s>; SI units.
std::string depositCsvHeader(const std::vector<std::string>& speciesNames);
/// One deposit.csv row at time t, numbers in shortest round-trip form (NaN as "nan");
/// `impacts`: per species the impacts so far (none: count and mean 0).
std::string depositCsvRow(double t, const DepositMetrics& m,
                          std::span<const SpeedStats> impacts = {});
/// height_map.csv: u,v,height [m] at the centre of every covered cell (HeightMap), rows by v
/// then u; uncovered cells (height 0) are left out.
std::string heightMapCsv(const HeightMap& map);
/// run.json's "deposit" object (indented for its place in run.json): the totals, the
/// per-species counts and masses by name ("lost" only when set), and the footprint, thickness and
/// contact measures.
std::string depositJson(const DepositMetrics& m, const std::vector<std::string>& speciesNames);

/// line.csv (docs/printing.md "Printed-line metrics"): the header t,along_lo,along_hi,
/// peak_height,width,left_edge,right_edge,centre_offset,mean_thickness,cross_section,
/// overspray_fraction,ler_left,ler_right,ler,ler_3sigma,centre_wander,slices,slices_used;
/// SI units.
std::string lineCsvHeader();
/// One line.csv row at time t (NaN as "nan" where the metrics are undefined).
std::string lineCsvRow(double t, const LineMetrics& m);
/// line_profile_across.csv: w,height (the cross-track profile h(w), one row per bin).
std::string lineProfileAcrossCsv(const LineMetrics& m);
/// line_profile_along.csv: s,mean_height,left_edge,right_edge (one row per slice).
std::string lineProfileAlongCsv(const LineMetrics& m);
/// run.json's and analysis.json's "line" object (indented for its place): the track, the
/// options used and every metric (NaN as null).
std::string lineJson(const LineMetrics& m);

/// run.json's and analysis.json's "conductivity" object (docs/analysis.md, "Effective
/// conductivity"; indented for its place in run.json): the electrodes, sigma*, G, the currents,
/// the network's counts and the solve; "message" says why sigma* is 0 or unconverged.
std::string conductivityJson(const ConductivityResult& r, const ConductivityOptions& o);
/// The "conductivity" object of options that do not fit the state: {"error": message}.
std::string conductivityErrorJson(const std::string& message);

/// ISO 8601 UTC with seconds, e.g. "2026-12-14T04:41:28Z".
std::string formatUtc(std::chrono::system_clock::time_point t);

} // namespace electrodem
