// `electrodem analyze OUTDIR` (docs/analysis.md): a saved frame back into a System, then the
// deposit metrics and the conductivity into OUTDIR/analysis.json.
#include "electrodem/driver/analyze.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/io/input_file.hpp"
#include "electrodem/io/output.hpp"
#include "electrodem/io/particle_csv.hpp"
#include "electrodem/sim/deposit.hpp"
#include "electrodem/sim/line_metrics.hpp"
#include "electrodem/sim/system.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>

namespace electrodem::driver {

namespace fs = std::filesystem;

namespace {

/// final.csv as the particles.csv reader takes it: without the persistent id (analysis needs
/// none) and the image counts (positions are wrapped into a periodic box, and pairs are found
/// across its faces by minimum image), and with species names for final.csv's species indices.
std::string asParticleCsv(std::string_view text, const SpeciesTable& species) {
  static const std::vector<std::string_view> kDropped{"id", "ix", "iy", "iz"};
  std::string out;
  std::vector<bool> drop;
  std::size_t speciesColumn = std::string::npos;
  bool header = true;
  while (!text.empty()) {
    const auto nl = text.find('\n');
    std::string_view line = text.substr(0, nl);
    text = nl == std::string_view::npos ? std::string_view{} : text.substr(nl + 1);
    if (line.empty() || line[0] == '#') continue;
    std::size_t k = 0;
    bool first = true;
    for (;;) {
      const auto comma = line.find(',');
      const std::string_view cell = line.substr(0, comma);
      if (header) {
        drop.push_back(std::find(kDropped.begin(), kDropped.end(), cell) != kDropped.end());
        if (cell == "species") speciesColumn = k;
      }
      if (k >= drop.size() || !drop[k]) {
        if (!first) out += ',';
        std::size_t id = 0;
        const auto [end, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), id);
        const bool index = !header && k == speciesColumn && ec == std::errc{} &&
                           end == cell.data() + cell.size() && id < species.size();
        if (index)
          out += species[id].name;
        else
          out += cell;
        first = false;
      }
      ++k;
      if (comma == std::string_view::npos) break;
      line.remove_prefix(comma + 1);
    }
    out += '\n';
    header = false;
  }
  return out;
}

/// The numbers of the ascii DataArray `name` of a VTP frame as the run writes it
/// (io/output.hpp vtpFrame).
std::vector<double> vtpArray(const std::string& text, const std::string& name,
                             const std::string& file) {
  const std::string tag = "Name=\"" + name + "\"";
  const auto at = text.find(tag);
  const auto open = at == std::string::npos ? at : text.find('>', at);
  const auto close = open == std::string::npos ? open : text.find("</DataArray>", open);
  if (close == std::string::npos)
    throw InvalidArgument("analyze: " + file + ": no DataArray " + name +
                          "; accepted: a frame as `electrodem run` writes it (frames/*.vtp)");
  std::vector<double> v;
  const char* p = text.data() + open + 1;
  const char* end = text.data() + close;
  while (p < end) {
    while (p < end && (*p == ' ' || *p == '\n' || *p == '\r' || *p == '\t')) ++p;
    if (p == end) break;
    double x = 0.0;
    const auto [q, ec] = std::from_chars(p, end, x);
    if (ec != std::errc{})
      throw InvalidArgument("analyze: " + file + ": DataArray " + name + ": not a number at \"" +
                            io::echoed(std::string_view(p, std::min<std::size_t>(20, end - p))) +
                            "\"");
    v.push_back(x);
    p = q;
  }
  return v;
}

struct Frame {
  ParticleStore particles;
  std::optional<double> time;
};

/// A VTP frame's particles: positions, radii, species, velocities and spins.
Frame readVtp(const fs::path& path, const SpeciesTable& species) {
  const std::string file = path.string();
  const std::string text = io::readInputFile(path, "analyze: frame", io::kMaxCsvBytes);
  const std::vector<double> radius = vtpArray(text, "radius", file);
  const std::vector<double> sp = vtpArray(text, "species", file);
  const std::vector<double> x = vtpArray(text, "Points", file);
  const std::vector<double> v = vtpArray(text, "velocity", file);
  const std::vector<double> w = vtpArray(text, "angular_velocity", file);
  const std::size_t n = radius.size();
  if (sp.size() != n || x.size() != 3 * n || v.size() != 3 * n || w.size() != 3 * n)
    throw InvalidArgument("analyze: " + file + ": " + std::to_string(n) +
                          " radii but other arrays of other lengths; accepted: a frame as "
                          "`electrodem run` writes it");
  Frame f;
  const std::vector<double> t = vtpArray(text, "TimeValue", file);
  if (t.size() == 1) f.time = t[0];
  for (std::size_t i = 0; i < n; ++i) {
    if (!(sp[i] >= 0.0 && sp[i] < static_cast<double>(species.size())))
      throw InvalidArgument("analyze: " + file + ": particle " + std::to_string(i) + ": species " +
                            formatNumber(sp[i]) + "; accepted: an index below " +
                            std::to_string(species.size()) + " (the scenario's species)");
    f.particles.add({.position = {x[3 * i], x[3 * i + 1], x[3 * i + 2]},
                     .velocity = {v[3 * i], v[3 * i + 1], v[3 * i + 2]},
                     .angularVelocity = {w[3 * i], w[3 * i + 1], w[3 * i + 2]},
                     .radius = radius[i],
                     .species = static_cast<std::uint32_t>(sp[i])},
                    species);
  }
  return f;
}

/// run.json's simulated_time_s, if the file is there and has it.
std::optional<double> runTime(const fs::path& out) {
  std::error_code ec;
  if (!fs::is_regular_file(out / "run.json", ec)) return std::nullopt;
  const std::string text = io::readInputFile(out / "run.json", "analyze: run.json", 1u << 26);
  const std::string key = "\"simulated_time_s\": ";
  const auto at = text.find(key);
  if (at == std::string::npos) return std::nullopt;
  double t = 0.0;
  const char* p = text.data() + at + key.size();
  const auto [q, err] = std::from_chars(p, text.data() + text.size(), t);
  if (err != std::errc{}) return std::nullopt;
  return t;
}

/// The conductivity with the [analysis] options, or why they do not fit the state.
struct Outcome {
  ConductivityOptions options;
  std::optional<ConductivityResult> result;
  std::string error;
};

Outcome conductivityOf(const System& sys, const io::AnalysisSettings& analysis,
                       std::optional<double> footprint) {
  Outcome c{.options = io::conductivityOptions(analysis), .result = {}, .error = {}};
  if (c.options.electrodes == ElectrodeLayout::SubstrateToTop && footprint)
    c.options.crossSection = footprint;
  try {
    c.result = computeConductivity(sys, c.options);
  } catch (const InvalidArgument& e) {
    c.error = e.what();
  }
  return c;
}

std::string jsonOf(const Outcome& c) {
  return c.result ? conductivityJson(*c.result, c.options) : conductivityErrorJson(c.error);
}

} // namespace

std::string conductivityObject(const System& sys, const io::AnalysisSettings& analysis,
                               std::optional<double> footprint) {
  return jsonOf(conductivityOf(sys, analysis, footprint));
}

AnalyzeResult analyzeRun(const AnalyzeRequest& request) {
  const fs::path out = request.out;
  std::error_code ec;
  if (!fs::is_directory(out, ec))
    throw InvalidArgument("analyze: " + out.string() +
                          (fs::exists(out, ec) ? " is not a folder" : ": no such folder") +
                          "; accepted: the output folder of `electrodem run`");
  const io::Scenario sc =
      io::loadScenario((out / "scenario.resolved.toml").string(), request.overrides);
  // The species, walls and lists of the run; the particles come from the frame.
  const io::BuiltScenario b = io::buildModel(sc);

  fs::path framePath;
  const std::string& f = request.frame;
  const bool index = !f.empty() && f.find_first_not_of("0123456789") == std::string::npos;
  if (f == "final" || f.empty())
    framePath = out / "final.csv";
  else if (index)
    framePath = out / "frames" / frameFileName(std::stoull(f));
  else
    framePath = fs::exists(f, ec) || fs::path(f).is_absolute() ? fs::path(f) : out / f;
  Frame frame;
  if (framePath.extension() == ".vtp") {
    frame = readVtp(framePath, b.species);
  } else {
    const std::string text = io::readInputFile(framePath, "analyze: frame", io::kMaxCsvBytes);
    io::parseParticleCsv(asParticleCsv(io::withoutBom(text), b.species), framePath.string(),
                         b.species, sc.particleTemperature, frame.particles);
    if (framePath == out / "final.csv") frame.time = runTime(out);
  }
  const System sys(std::move(frame.particles), b.species, b.model, b.neighbors);

  // The nozzle axis through the initial centre of mass, as the run's deposit metrics.
  DepositOptions d;
  d.substrateWall = sc.analysis.substrateWall;
  d.cellSize = sc.analysis.cellSize;
  const fs::path first = out / "frames" / frameFileName(0);
  const ParticleStore initial =
      fs::is_regular_file(first, ec) ? readVtp(first, b.species).particles : sys.particles();
  Vec3 com;
  double mass = 0.0;
  for (std::size_t i = 0; i < initial.size(); ++i) {
    com += initial.mass(i) * initial.position(i);
    mass += initial.mass(i);
  }
  if (mass > 0.0) d.axisPoint = com / mass;
  const DepositMetrics deposit = computeDeposit(sys, d);
  std::vector<std::string> names;
  for (std::size_t k = 0; k < b.species.size(); ++k) names.push_back(b.species[k].name);

  const Outcome cond = conductivityOf(sys, sc.analysis, deposit.footprintArea);
  // The printed-line metrics as the run's (docs/printing.md), the nozzle's range up to the
  // frame's time (unknown: the run's duration).
  std::optional<LineMetrics> lineMetrics;
  std::string line;
  const auto& walls = b.model.walls;
  if (!walls.empty()) {
    const Wall& w = walls[std::min(sc.analysis.substrateWall, walls.size() - 1)];
    const double t = frame.time.value_or(sc.duration);
    if (const auto track = io::lineTrack(sc, w.plane.normal, t)) {
      lineMetrics = computeLine(deposit, sys.particles(), *track, sc.analysis.lineOptions);
      line = ",\n  \"line\": " + lineJson(*lineMetrics);
    }
  }
  const std::string frameName = fs::relative(framePath, out, ec).empty() || ec
                                    ? framePath.string()
                                    : fs::relative(framePath, out, ec).string();
  std::string json =
      "{\n  \"frame\": {\n    \"file\": " + quotedString(frameName) +
      ",\n    \"time_s\": " + (frame.time ? formatNumber(*frame.time) : std::string("null")) +
      ",\n    \"particles\": " + std::to_string(sys.particles().size()) +
      "\n  },\n  \"deposit\": " + depositJson(deposit, names) +
      ",\n  \"conductivity\": " + jsonOf(cond) + line + "\n}\n";
  AnalyzeResult r;
  r.file = out / "analysis.json";
  writeFileAtomically(r.file, json);

  std::ostringstream sum;
  sum << r.file.string() << ": " << frameName << " (" << sys.particles().size()
      << " particles): " << deposit.depositedTotal() << " deposited, footprint "
      << formatNumber(deposit.footprintArea) << " m^2, max thickness "
      << formatNumber(deposit.maxThickness) << " m";
  if (const auto& c = cond.result)
    sum << "; sigma* = " << formatNumber(c->sigmaStar) << " S/m ("
        << (c->connected ? "connected" : "no path between the electrodes") << ", percolating "
        << formatNumber(c->percolatingFraction) << (c->converged ? "" : ", CG not converged")
        << ")";
  else
    sum << "; conductivity: " << cond.error;
  if (lineMetrics)
    sum << "; line width " << formatNumber(lineMetrics->width) << " m, peak "
        << formatNumber(lineMetrics->peak) << " m, overspray "
        << formatNumber(lineMetrics->oversprayFraction) << ", LER "
        << formatNumber(lineMetrics->ler) << " m";
  r.summary = sum.str();
  return r;
}

} // namespace electrodem::driver
