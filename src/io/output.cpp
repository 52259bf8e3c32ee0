#include "electrodem/io/output.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/system/system.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fcntl.h>
#include <stdexcept>
#include <sys/stat.h>
#include <unistd.h>

namespace electrodem {

namespace fs = std::filesystem;

namespace {

void putNumber(std::string& out, double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

template <class Int>
void putInt(std::string& out, Int v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

std::string xmlEscape(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    switch (c) {
    case '&':
      out += "&amp;";
      break;
    case '<':
      out += "&lt;";
      break;
    case '>':
      out += "&gt;";
      break;
    case '"':
      out += "&quot;";
      break;
    case '\'':
      out += "&apos;";
      break;
    default:
      out += c;
    }
  }
  return out;
}

std::string jsonNumber(double v) {
  return std::isfinite(v) ? formatNumber(v) : "null";
}

} // namespace

// ---------------------------------------------------------------- time series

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

// ---------------------------------------------------------------- VTK

namespace {

void openArray(std::string& out, const char* type, const char* name, int components) {
  out += "        <DataArray type=\"";
  out += type;
  out += "\" Name=\"";
  out += name;
  out += "\" NumberOfComponents=\"";
  putInt(out, components);
  out += "\" format=\"ascii\">\n";
}

void closeArray(std::string& out) {
  out += "\n        </DataArray>\n";
}

template <class Get>
void scalarArray(std::string& out, const char* type, const char* name, std::size_t n, Get get) {
  openArray(out, type, name, 1);
  for (std::size_t i = 0; i < n; ++i) {
    if (i) out += ' ';
    if constexpr (std::is_floating_point_v<decltype(get(i))>)
      putNumber(out, get(i));
    else
      putInt(out, get(i));
  }
  closeArray(out);
}

// The per-particle arrays list v[order[k]] for k = 0, 1, ...: particles in id order.
void imageArray(std::string& out, std::span<const ImageCount> v,
                std::span<const std::size_t> order) {
  openArray(out, "Int32", "image", 3);
  for (std::size_t k = 0; k < order.size(); ++k) {
    for (int d = 0; d < 3; ++d) {
      if (k || d) out += ' ';
      putInt(out, v[order[k]][static_cast<std::size_t>(d)]);
    }
  }
  closeArray(out);
}

void vectorArray(std::string& out, const char* name, std::span<const Vec3> v,
                 std::span<const std::size_t> order) {
  openArray(out, "Float64", name, 3);
  for (std::size_t k = 0; k < order.size(); ++k) {
    const Vec3& x = v[order[k]];
    if (k) out += ' ';
    putNumber(out, x.x);
    out += ' ';
    putNumber(out, x.y);
    out += ' ';
    putNumber(out, x.z);
  }
  closeArray(out);
}

} // namespace

std::string vtpFrame(const System& sys, const StateAnalysis& a, FrameFields fields) {
  const ParticleStore& s = sys.particles();
  const std::size_t n = s.size();
  auto perParticle = [n](const auto& v, const char* what) {
    if (v.size() != n)
      throw std::invalid_argument(std::string("vtpFrame: ") + what + " has " +
                                  std::to_string(v.size()) + " entries for " + std::to_string(n) +
                                  " particles");
  };
  perParticle(a.contactCount, "contact count");
  perParticle(a.bondCount, "bond count");
  perParticle(a.clusters.id, "cluster id");

  std::string out;
  out.reserve(256 + n * 220);
  out += "<?xml version=\"1.0\"?>\n"
         "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" "
         "header_type=\"UInt64\">\n"
         "  <PolyData>\n"
         "    <FieldData>\n"
         "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" "
         "format=\"ascii\">";
  putNumber(out, sys.time());
  out += "</DataArray>\n    </FieldData>\n    <Piece NumberOfPoints=\"";
  putInt(out, n);
  out += "\" NumberOfVerts=\"";
  putInt(out, n);
  out += "\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n";

  out += "      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n";
  // Particles in id order (the store's order unless it was sorted by cell).
  const std::vector<std::size_t> ord = s.idOrder();
  scalarArray(out, "Float64", "radius", n, [&](std::size_t k) { return s.radius(ord[k]); });
  scalarArray(out, "UInt32", "species", n, [&](std::size_t k) { return s.species(ord[k]); });
  vectorArray(out, "velocity", s.velocities(), ord);
  vectorArray(out, "angular_velocity", s.angularVelocities(), ord);
  scalarArray(out, "Float64", "charge", n, [&](std::size_t k) { return s.charge(ord[k]); });
  scalarArray(out, "UInt32", "contacts", n, [&](std::size_t k) { return a.contactCount[ord[k]]; });
  scalarArray(out, "UInt32", "bonds", n, [&](std::size_t k) { return a.bondCount[ord[k]]; });
  scalarArray(out, "UInt32", "cluster_id", n, [&](std::size_t k) { return a.clusters.id[ord[k]]; });
  if (fields.ids) scalarArray(out, "UInt64", "id", n, [&](std::size_t k) { return s.id(ord[k]); });
  if (fields.images) imageArray(out, s.images(), ord);
  out += "      </PointData>\n      <Points>\n";
  vectorArray(out, "Points", s.positions(), ord);
  out += "      </Points>\n      <Verts>\n";
  scalarArray(out, "Int64", "connectivity", n, [](std::size_t i) { return std::int64_t(i); });
  scalarArray(out, "Int64", "offsets", n, [](std::size_t i) { return std::int64_t(i + 1); });
  out += "      </Verts>\n    </Piece>\n  </PolyData>\n</VTKFile>\n";
  return out;
}

std::string vtpFrame(const System& sys, FrameFields fields) {
  return vtpFrame(sys, analyze(sys), fields);
}

std::string pvdCollection(const std::vector<std::pair<double, std::string>>& frames) {
  std::string out = "<?xml version=\"1.0\"?>\n"
                    "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
                    "  <Collection>\n";
  for (const auto& [t, file] : frames) {
    out += "    <DataSet timestep=\"";
    putNumber(out, t);
    out += "\" group=\"\" part=\"0\" file=\"";
    out += xmlEscape(file);
    out += "\"/>\n";
  }
  out += "  </Collection>\n</VTKFile>\n";
  return out;
}

std::string frameFileName(std::size_t index) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "frame_%04zu.vtp", index);
  return buf;
}

FrameSeriesWriter::FrameSeriesWriter(fs::path outDir, FrameFields fields)
    : dir_(std::move(outDir)), fields_(fields) {
  std::error_code ec;
  fs::create_directories(dir_ / "frames", ec);
  if (ec)
    throw OutputError("cannot create directory '" + (dir_ / "frames").string() +
                      "': " + ec.message());
}

fs::path FrameSeriesWriter::write(const System& sys, const StateAnalysis& analysis) {
  const std::string rel = "frames/" + frameFileName(frames_.size());
  const fs::path file = dir_ / rel;
  writeFileAtomically(file, vtpFrame(sys, analysis, fields_));
  frames_.emplace_back(sys.time(), rel);
  writeFileAtomically(dir_ / "frames.pvd", pvdCollection(frames_));
  return file;
}

// ---------------------------------------------------------------- final state, run record

std::string finalCsv(const ParticleStore& s, bool images) {
  std::string out = images ? "id,species,radius,x,y,z,vx,vy,vz,wx,wy,wz,ix,iy,iz\n"
                           : "id,species,radius,x,y,z,vx,vy,vz,wx,wy,wz\n";
  out.reserve(out.size() + s.size() * 260);
  for (const std::size_t i : s.idOrder()) { // by id, whatever the store's order
    putInt(out, s.id(i));
    out += ',';
    putInt(out, s.species(i));
    out += ',';
    putNumber(out, s.radius(i));
    for (const Vec3* v : {&s.position(i), &s.velocity(i), &s.angularVelocity(i)}) {
      out += ',';
      putNumber(out, v->x);
      out += ',';
      putNumber(out, v->y);
      out += ',';
      putNumber(out, v->z);
    }
    if (images)
      for (const std::int32_t c : s.image(i)) {
        out += ',';
        putInt(out, c);
      }
    out += '\n';
  }
  return out;
}

std::string formatUtc(std::chrono::system_clock::time_point t) {
  const std::time_t tt = std::chrono::system_clock::to_time_t(t);
  std::tm tm{};
  ::gmtime_r(&tt, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string runJson(const RunInfo& r) {
  std::string out = "{\n";
  auto field = [&](const char* key, const std::string& value, bool last = false) {
    out += "  \"";
    out += key;
    out += "\": ";
    out += value;
    out += last ? "\n" : ",\n";
  };
  field("version", quotedString(r.version));
  field("git_commit", quotedString(r.gitCommit));
  field("scenario", quotedString(r.scenario));
  field("start_time", quotedString(formatUtc(r.start)));
  field("wall_time_s", jsonNumber(r.wallSeconds));
  field("simulated_time_s", jsonNumber(r.simulatedTime));
  field("steps", std::to_string(r.steps));
  field("restarts", std::to_string(r.restarts));
  if (r.threads > 0)
    field("threads", "{\"count\": " + std::to_string(r.threads) +
                         ", \"wait_policy\": " + quotedString(r.waitPolicy) +
                         ", \"set_by\": " + quotedString(r.waitPolicySetBy) + "}");
  if (r.removal) {
    field("lost", std::to_string(r.lost));
    std::string ids = "[";
    for (std::size_t k = 0; k < r.lostIds.size(); ++k)
      ids += (k ? ", " : "") + std::to_string(r.lostIds[k]);
    field("lost_ids", ids + "]");
    if (r.lostFar) field("lost_far", std::to_string(*r.lostFar));
  }
  if (!r.deposit.empty()) field("deposit", r.deposit);
  if (!r.conductivity.empty()) field("conductivity", r.conductivity);
  if (!r.impacts.empty()) field("impacts", r.impacts);
  if (!r.line.empty()) field("line", r.line);
  field("exit_code", std::to_string(r.exitCode));
  field("exit_status", quotedString(r.exitStatus));
  field("message", quotedString(r.message), true);
  out += "}\n";
  return out;
}

std::string depositCsvHeader(const std::vector<std::string>& speciesNames) {
  std::string h = "t,deposited,in_flight,lost,deposited_mass,footprint_area,radius_of_gyration,"
                  "centroid_offset,mean_thickness,max_thickness,roughness,coverage,"
                  "largest_overlap,bonded_fraction";
  for (const std::string& s : speciesNames)
    h += ",deposited_" + s + ",in_flight_" + s + ",deposited_mass_" + s + ",in_flight_mass_" + s;
  // The later measures, after the first ones (whose columns keep their places).
  h += ",packing_fraction,solid_volume,envelope_volume";
  for (const std::string& s : speciesNames)
    h += ",mass_fraction_" + s + ",feed_mass_fraction_" + s + ",enrichment_" + s + ",impacts_" + s +
         ",mean_impact_speed_" + s;
  return h + "\n";
}

std::string depositCsvRow(double t, const DepositMetrics& m, std::span<const SpeedStats> impacts) {
  std::size_t flying = 0;
  for (const std::size_t c : m.inFlightCount) flying += c;
  // Appended piece by piece: GCC 12's -Wrestrict misfires on "," + std::string.
  std::string row = formatNumber(t);
  auto cell = [&row](const std::string& v) {
    row += ',';
    row += v;
  };
  cell(std::to_string(m.depositedTotal()));
  cell(std::to_string(flying));
  cell(std::to_string(m.lost.value_or(0)));
  for (const double v : {m.depositedMassTotal(), m.footprintArea, m.radiusOfGyration,
                         m.centroidOffset, m.meanThickness, m.maxThickness, m.roughness, m.coverage,
                         m.largestOverlap, m.bondedFraction})
    cell(formatNumber(v));
  for (std::size_t s = 0; s < m.depositedCount.size(); ++s) {
    cell(std::to_string(m.depositedCount[s]));
    cell(std::to_string(m.inFlightCount[s]));
    cell(formatNumber(m.depositedMass[s]));
    cell(formatNumber(m.inFlightMass[s]));
  }
  for (const double v : {m.packingFraction, m.solidVolume, m.envelopeVolume}) cell(formatNumber(v));
  auto at = [](const std::vector<double>& v, std::size_t s) {
    return s < v.size() ? v[s] : std::nan("");
  };
  for (std::size_t s = 0; s < m.depositedCount.size(); ++s) {
    cell(formatNumber(at(m.depositMassFraction, s)));
    cell(formatNumber(at(m.feedMassFraction, s)));
    cell(formatNumber(at(m.enrichment, s)));
    cell(std::to_string(s < impacts.size() ? impacts[s].count : 0));
    cell(formatNumber(s < impacts.size() ? impacts[s].mean : 0.0));
  }
  row += '\n';
  return row;
}

std::string lineCsvHeader() {
  return "t,along_lo,along_hi,peak_height,width,left_edge,right_edge,centre_offset,"
         "mean_thickness,cross_section,overspray_fraction,ler_left,ler_right,ler,ler_3sigma,"
         "centre_wander,slices,slices_used,thickness_cv\n";
}

std::string lineCsvRow(double t, const LineMetrics& m) {
  std::string row = formatNumber(t);
  for (const double v : {m.sLo, m.sHi, m.peak, m.width, m.leftEdge, m.rightEdge, m.centreOffset,
                         m.meanThickness, m.crossSection, m.oversprayFraction, m.lerLeft,
                         m.lerRight, m.ler, m.ler3Sigma, m.centreWander}) {
    row += ',';
    row += formatNumber(v);
  }
  row += ',';
  row += std::to_string(m.slices);
  row += ',';
  row += std::to_string(m.slicesUsed);
  row += ',';
  row += formatNumber(m.thicknessCv);
  row += '\n';
  return row;
}

std::string lineProfileAcrossCsv(const LineMetrics& m) {
  std::string out = "w,height\n";
  for (std::size_t k = 0; k < m.profileW.size(); ++k)
    out += formatNumber(m.profileW[k]) + "," + formatNumber(m.profileH[k]) + "\n";
  return out;
}

std::string lineProfileAlongCsv(const LineMetrics& m) {
  std::string out = "s,mean_height,left_edge,right_edge\n";
  for (std::size_t j = 0; j < m.sliceS.size(); ++j)
    out += formatNumber(m.sliceS[j]) + "," + formatNumber(m.sliceH[j]) + "," +
           formatNumber(m.sliceLeft[j]) + "," + formatNumber(m.sliceRight[j]) + "\n";
  return out;
}

std::string lineJson(const LineMetrics& m) {
  std::string out = "{\n";
  auto field = [&](const char* key, const std::string& value) {
    out += "    \"";
    out += key;
    out += "\": ";
    out += value;
    out += ",\n";
  };
  auto vec = [](const Vec3& v) {
    return "[" + jsonNumber(v.x) + ", " + jsonNumber(v.y) + ", " + jsonNumber(v.z) + "]";
  };
  field("valid", m.valid ? "true" : "false");
  field("direction", vec(m.along));
  field("across", vec(m.across));
  field("point_m", vec(m.origin));
  const std::array<std::pair<const char*, double>, 23> numbers{{
      {"along_lo_m", m.sLo},
      {"along_hi_m", m.sHi},
      {"fraction", m.fraction},
      {"bin_width_m", m.binWidth},
      {"slice_length_m", m.sliceLength},
      {"peak_height_m", m.peak},
      {"peak_w_m", m.peakW},
      {"width_m", m.width},
      {"left_edge_m", m.leftEdge},
      {"right_edge_m", m.rightEdge},
      {"centre_offset_m", m.centreOffset},
      {"mean_thickness_m", m.meanThickness},
      {"thickness_cv", m.thicknessCv},
      {"cross_section_m2", m.crossSection},
      {"deposited_mass_kg", m.depositedMass},
      {"overspray_mass_kg", m.outsideMass},
      {"overspray_fraction", m.oversprayFraction},
      {"ler_left_m", m.lerLeft},
      {"ler_right_m", m.lerRight},
      {"ler_m", m.ler},
      {"ler_3sigma_m", m.ler3Sigma},
      {"centre_wander_m", m.centreWander},
      {"slices", static_cast<double>(m.slices)},
  }};
  for (const auto& [key, v] : numbers) field(key, jsonNumber(v));
  out += "    \"slices_used\": " + std::to_string(m.slicesUsed) + "\n  }";
  return out;
}

std::string heightMapCsv(const HeightMap& map) {
  std::string out = "u,v,height\n";
  for (std::size_t iv = 0; iv < map.nv; ++iv)
    for (std::size_t iu = 0; iu < map.nu; ++iu) {
      const std::size_t c = iu + map.nu * iv;
      if (!map.covered[c]) continue;
      out += formatNumber(map.u0 + (static_cast<double>(iu) + 0.5) * map.h) + "," +
             formatNumber(map.v0 + (static_cast<double>(iv) + 0.5) * map.h) + "," +
             formatNumber(map.height[c]) + "\n";
    }
  return out;
}

std::string depositJson(const DepositMetrics& m, const std::vector<std::string>& speciesNames) {
  std::string out = "{\n";
  auto field = [&](const std::string& key, const std::string& value, bool last = false) {
    out += "    " + quotedString(key) + ": " + value + (last ? "\n" : ",\n");
  };
  std::size_t flying = 0;
  for (const std::size_t c : m.inFlightCount) flying += c;
  field("has_substrate", m.hasSubstrate ? "true" : "false");
  field("deposited", std::to_string(m.depositedTotal()));
  field("in_flight", std::to_string(flying));
  if (m.lost) field("lost", std::to_string(*m.lost)); // as run.json's: with removal only
  field("deposited_mass_kg", jsonNumber(m.depositedMassTotal()));
  std::string species = "{";
  for (std::size_t s = 0; s < m.depositedCount.size(); ++s) {
    // Appended piece by piece: GCC 12's -Wrestrict misfires on one long concatenation.
    if (s > 0) species += ", ";
    species += quotedString(s < speciesNames.size() ? speciesNames[s] : std::to_string(s));
    species += ": {\"deposited\": ";
    species += std::to_string(m.depositedCount[s]);
    species += ", \"in_flight\": ";
    species += std::to_string(m.inFlightCount[s]);
    species += ", \"deposited_mass_kg\": ";
    species += jsonNumber(m.depositedMass[s]);
    species += ", \"in_flight_mass_kg\": ";
    species += jsonNumber(m.inFlightMass[s]);
    // The composition against the feed (docs/analysis.md "Mass fractions"); NaN is null.
    const std::array<std::pair<const char*, const std::vector<double>*>, 6> comp{
        {{"feed_mass_kg", &m.feedMass},
         {"mass_fraction", &m.depositMassFraction},
         {"feed_mass_fraction", &m.feedMassFraction},
         {"enrichment", &m.enrichment},
         {"ratio_to_first", &m.depositRatioToFirst},
         {"feed_ratio_to_first", &m.feedRatioToFirst}}};
    for (const auto& [key, values] : comp) {
      species += ", \"";
      species += key;
      species += "\": ";
      species += jsonNumber(s < values->size() ? (*values)[s] : std::nan(""));
    }
    species += "}";
  }
  field("species", species + "}");
  field("footprint_area_m2", jsonNumber(m.footprintArea));
  field("footprint_area_bound_m2", jsonNumber(m.footprintAreaBound));
  field("radius_of_gyration_m", jsonNumber(m.radiusOfGyration));
  field("centroid_offset_m", jsonNumber(m.centroidOffset));
  field("mean_thickness_m", jsonNumber(m.meanThickness));
  field("max_thickness_m", jsonNumber(m.maxThickness));
  field("roughness_m", jsonNumber(m.roughness));
  field("coverage", jsonNumber(m.coverage));
  field("grid_cell_m", jsonNumber(m.map.h));
  field("packing_fraction", jsonNumber(m.packingFraction));
  field("solid_volume_m3", jsonNumber(m.solidVolume));
  field("sphere_volume_m3", jsonNumber(m.sphereVolume));
  field("envelope_volume_m3", jsonNumber(m.envelopeVolume));
  field("envelope_volume_bound_m3", jsonNumber(m.envelopeVolumeBound));
  field("largest_overlap", jsonNumber(m.largestOverlap));
  field("bonded_fraction", jsonNumber(m.bondedFraction), true);
  return out + "  }";
}

std::string conductivityJson(const ConductivityResult& r, const ConductivityOptions& o) {
  std::string out = "{\n";
  // One member per line at run.json's second level; appended piece by piece (GCC 12's
  // -Wrestrict misfires on one long concatenation).
  auto field = [&out](const char* key, const std::string& value, bool last = false) {
    for (const std::string_view part :
         {std::string_view("    \""), std::string_view(key), std::string_view("\": "),
          std::string_view(value), std::string_view(last ? "\n" : ",\n")})
      out += part;
  };
  auto count = [](std::size_t v) { return std::to_string(v); };
  const bool box = o.electrodes == ElectrodeLayout::Box;
  std::string message;
  if (!r.connected)
    message = "no contact path joins the electrodes: sigma* = 0";
  else if (!r.converged)
    message = "the conjugate gradients stopped after " + std::to_string(r.iterations) +
              " iterations at the relative residual " + formatNumber(r.residual) +
              " above cg_tolerance " + formatNumber(o.cgTolerance) + ": sigma* is inexact";
  field("electrodes", quotedString(box ? "box" : "substrate_to_top"));
  field("axis", "[" + jsonNumber(r.axis.x) + ", " + jsonNumber(r.axis.y) + ", " +
                    jsonNumber(r.axis.z) + "]");
  field("electrode_lo_m", jsonNumber(r.lo));
  field("electrode_hi_m", jsonNumber(r.hi));
  field("gap_m", jsonNumber(r.gap));
  field("cross_section_m2", jsonNumber(r.crossSection));
  field("connected", r.connected ? "true" : "false");
  field("converged", r.converged ? "true" : "false");
  field("sigma_star_S_per_m", jsonNumber(r.sigmaStar));
  field("conductance_S", jsonNumber(r.conductance));
  field("current_A", jsonNumber(r.current));
  field("current_lo_A", jsonNumber(r.currentLo));
  field("current_hi_A", jsonNumber(r.currentHi));
  field("current_imbalance", jsonNumber(r.currentImbalance));
  field("particles", count(r.particles));
  field("percolating", count(r.percolating));
  field("percolating_fraction", jsonNumber(r.percolatingFraction));
  field("contacts", count(r.contacts));
  field("touching_lo", count(r.touchingLo));
  field("touching_hi", count(r.touchingHi));
  field("unknowns", count(r.unknowns));
  field("cg_iterations", count(r.iterations));
  field("cg_residual", jsonNumber(r.residual));
  field("cg_tolerance", jsonNumber(o.cgTolerance));
  field("message", quotedString(message), true);
  return out + "  }";
}

std::string conductivityErrorJson(const std::string& message) {
  return "{\n    \"error\": " + quotedString(message) + "\n  }";
}

} // namespace electrodem
