// The time series: timeseries.csv (TimeSeriesWriter), with the feeds' columns.
#include "output_internal.hpp"

#include <chrono>
#include <optional>
#include <string>
#include <utility>

namespace electrodem {

namespace fs = std::filesystem;
using namespace io::internal;

TimeSeriesWriter::TimeSeriesWriter(fs::path path, double autoFlushSeconds, bool lostColumn,
                                   std::string extraHeader)
    : path_(std::move(path)), lostColumn_(lostColumn), autoFlush_(autoFlushSeconds),
      lastFlush_(std::chrono::steady_clock::now()) {
  content_.append(header(lostColumn_));
  content_.append(extraHeader);
  content_ += '\n';
}

TimeSeriesWriter::~TimeSeriesWriter() {
  try {
    flush();
  } catch (...) { // NOLINT(bugprone-empty-catch): a destructor must not throw
  }
}

std::string TimeSeriesWriter::header(bool lostColumn) {
  std::string h = "step,t,dt,sweeps,error,restarts,ke_translational,ke_rotational,contacts,bonds,"
                  "clusters,substrate_contacts,largest_eps,clusters_ge20";
  if (lostColumn) h += ",lost"; // at the end: the other columns keep their positions
  return h;
}

std::string TimeSeriesWriter::row(std::size_t step, const StepRecord& rec, const Observables& obs,
                                  std::optional<std::uint64_t> lost) {
  std::string r;
  r.reserve(160);
  putInt(r, step);
  r += ',';
  putNumber(r, rec.t);
  r += ',';
  putNumber(r, rec.dt);
  r += ',';
  putInt(r, rec.sweeps);
  r += ',';
  putNumber(r, rec.error);
  r += ',';
  putInt(r, rec.restarts);
  r += ',';
  putNumber(r, rec.kineticTranslational);
  r += ',';
  putNumber(r, rec.kineticRotational);
  r += ',';
  putInt(r, obs.contacts);
  r += ',';
  putInt(r, obs.bonds);
  r += ',';
  putInt(r, obs.clusters);
  r += ',';
  putInt(r, obs.substrateContacts);
  r += ',';
  putNumber(r, obs.largestEps);
  r += ',';
  putInt(r, obs.clustersAtLeast20);
  if (lost) {
    r += ',';
    putInt(r, *lost);
  }
  return r;
}

void TimeSeriesWriter::append(std::size_t step, const StepRecord& rec, const Observables& obs,
                              std::uint64_t lost, std::string_view extra) {
  content_ += row(step, rec, obs, lostColumn_ ? std::optional<std::uint64_t>(lost) : std::nullopt);
  content_ += extra;
  content_ += '\n';
  ++rows_;
  dirty_ = true;
  if (std::chrono::steady_clock::now() - lastFlush_ >= autoFlush_) flush();
}

std::string feedSeriesHeader(std::size_t feeds) {
  std::string h;
  for (std::size_t k = 0; k < feeds; ++k)
    for (const char* c : {"nozzle_x", "nozzle_y", "nozzle_z", "requested", "inserted", "shortfall"})
      h += ",feed" + std::to_string(k) + "_" + c;
  return h;
}

std::string feedSeriesColumns(std::span<const Feed> feeds, double t) {
  std::string r;
  for (const Feed& f : feeds) {
    const Vec3 p = f.nozzlePosition(t);
    for (const double x : {p.x, p.y, p.z}) {
      r += ',';
      putNumber(r, x);
    }
    for (const std::uint64_t n : {f.state().requested, f.state().inserted, f.state().shortfall}) {
      r += ',';
      putInt(r, n);
    }
  }
  return r;
}

void TimeSeriesWriter::resume(std::string content, std::size_t rows) {
  content_ = std::move(content);
  rows_ = rows;
  dirty_ = true;
}

void TimeSeriesWriter::flush() {
  if (!dirty_) return;
  writeFileAtomically(path_, content_);
  dirty_ = false;
  lastFlush_ = std::chrono::steady_clock::now();
}

} // namespace electrodem
