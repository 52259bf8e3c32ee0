// Parameter sweeps (docs/sweep.md). The points run as child processes
// of the same program (`electrodem run`), so a point is exactly a run: its folder, its lock, its
// checkpoints and its run.json, and a crash of one run never takes the sweep down.
#include "electrodem/driver/sweep.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/driver/cost.hpp"
#include "electrodem/driver/run_session.hpp"
#include "electrodem/io/checkpoint.hpp"
#include "electrodem/io/output.hpp"
#include "electrodem/io/output_folder.hpp"
#include "electrodem/io/scenario.hpp"
#include "electrodem/io/schema.hpp"
#include "electrodem/io/tracking_output.hpp"
#include "electrodem/render/plots.hpp"
#include "electrodem/sim/line_metrics.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <sys/wait.h>
#ifdef __linux__
#include <sys/prctl.h>
#endif
#include <thread>
#include <unistd.h>

extern char** environ; // NOLINT: POSIX, for the children's environment

namespace electrodem::driver {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

namespace {

/// The manifest's name and format (docs/sweep.md).
constexpr const char* kManifest = "sweep.json";
constexpr int kManifestVersion = 1;
/// run.json and sweep.json are small; anything larger is not ours.
constexpr std::uintmax_t kMaxJsonBytes = 64U << 20U;
/// How long a sweep waits for a point's folder that another process holds: the run of a sweep
/// killed a moment ago is ending (the kernel lets go of its lock when it has).
constexpr std::chrono::milliseconds kPointLockWait{10000};

/// A file's text, or nothing when it is not a readable regular file of at most kMaxJsonBytes.
std::optional<std::string> readSmallFile(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec) || fs::file_size(path, ec) > kMaxJsonBytes || ec)
    return std::nullopt;
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream buf;
  buf << in.rdbuf();
  return buf.str();
}

/// The last non-empty line of a file (at most its last 4 KiB are read), "" when none.
std::string lastLine(const fs::path& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return {};
  const std::streamoff size = in.tellg();
  const std::streamoff from = std::max<std::streamoff>(0, size - 4096);
  in.seekg(from);
  std::string tail(static_cast<std::size_t>(size - from), '\0');
  in.read(tail.data(), static_cast<std::streamsize>(tail.size()));
  while (!tail.empty() && (tail.back() == '\n' || tail.back() == '\r' || tail.back() == ' '))
    tail.pop_back();
  const std::size_t nl = tail.find_last_of('\n');
  return nl == std::string::npos ? (from == 0 ? tail : std::string()) : tail.substr(nl + 1);
}

/// The simulated time of a running point: the t column (the second) of the last complete row of
/// its timeseries.csv, which the run rewrites every 2 s of wall time (TimeSeriesWriter): cheap,
/// and nothing the run has to add. 0 when there is none yet.
double seriesTime(const fs::path& dir) {
  const std::string line = lastLine(dir / "timeseries.csv");
  const std::size_t comma = line.find(',');
  if (comma == std::string::npos || line.starts_with("step")) return 0.0;
  const double t = std::strtod(line.c_str() + comma + 1, nullptr);
  return std::isfinite(t) ? t : 0.0;
}

bool hasCheckpoint(const fs::path& dir) {
  std::error_code ec;
  fs::directory_iterator it(dir / "checkpoints", ec);
  for (; !ec && it != fs::directory_iterator(); it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.starts_with("checkpoint_") && name.ends_with(".edc")) return true;
  }
  return false;
}

/// A value as a number when the whole text is one (TOML's 1e9, 0.5, -3), else nothing.
std::optional<double> numericValue(const std::string& v) {
  if (v.empty()) return std::nullopt;
  char* end = nullptr;
  const double x = std::strtod(v.c_str(), &end);
  if (end != v.c_str() + v.size() || !std::isfinite(x)) return std::nullopt;
  return x;
}

/// "[a, b, c]" as numbers, else nothing.
std::optional<std::vector<double>> numericArray(const std::string& v) {
  if (v.size() < 2 || v.front() != '[' || v.back() != ']') return std::nullopt;
  std::vector<double> out;
  std::string item;
  std::istringstream in(v.substr(1, v.size() - 2));
  while (std::getline(in, item, ',')) {
    const auto b = item.find_first_not_of(" \t"), e = item.find_last_not_of(" \t");
    const std::optional<double> x =
        b == std::string::npos ? std::nullopt : numericValue(item.substr(b, e - b + 1));
    if (!x) return std::nullopt;
    out.push_back(*x);
  }
  if (out.empty()) return std::nullopt;
  return out;
}

bool distinct(std::vector<double> x) {
  std::sort(x.begin(), x.end());
  return std::adjacent_find(x.begin(), x.end()) == x.end();
}

} // namespace

Abscissae axisAbscissae(const SweepAxis& axis) {
  Abscissae a;
  const std::size_t n = axis.values.size();
  for (const std::string& v : axis.values)
    if (const std::optional<double> x = numericValue(v)) a.x.push_back(*x);
  if (a.x.size() == n && distinct(a.x)) return {a.x, axis.key, true};
  std::vector<std::vector<double>> arrays;
  for (const std::string& v : axis.values)
    if (std::optional<std::vector<double>> x = numericArray(v)) arrays.push_back(*x);
  if (n > 0 && arrays.size() == n &&
      std::all_of(arrays.begin(), arrays.end(),
                  [&](const std::vector<double>& x) { return x.size() == arrays[0].size(); })) {
    std::vector<std::size_t> differing;
    for (std::size_t k = 0; k < arrays[0].size(); ++k)
      if (std::any_of(arrays.begin(), arrays.end(),
                      [&](const std::vector<double>& x) { return x[k] != arrays[0][k]; }))
        differing.push_back(k);
    std::vector<double> x;
    std::string label;
    if (differing.size() == 1) {
      for (const auto& v : arrays) x.push_back(v[differing[0]]);
      label = axis.key + "[" + std::to_string(differing[0]) + "]";
    } else {
      for (const auto& v : arrays) {
        double s = 0.0;
        for (const double c : v) s += c * c;
        x.push_back(std::sqrt(s));
      }
      label = "|" + axis.key + "|";
    }
    if (distinct(x)) return {x, label, true};
  }
  a.x.resize(n);
  for (std::size_t k = 0; k < n; ++k) a.x[k] = static_cast<double>(k);
  return {a.x, axis.key + " (value index)", false};
}

std::string plotUnit(std::string_view unit) {
  if (unit == "-") return {};
  std::string out;
  for (std::size_t i = 0; i < unit.size(); ++i) {
    const std::string_view rest = unit.substr(i);
    if (rest.starts_with("\u00b2")) {
      out += "^2";
      ++i;
    } else if (rest.starts_with("\u00b3")) {
      out += "^3";
      ++i;
    } else {
      out += unit[i];
    }
  }
  return out;
}

std::string axisLabel(const SweepAxis& axis) {
  const Abscissae a = axisAbscissae(axis);
  const std::string unit = plotUnit(io::keyUnit(axis.key));
  return a.numeric && !unit.empty() ? a.label + " [" + unit + "]" : a.label;
}

std::string metricLabel(const std::string& metric) {
  // run.json spells a unit as the key's suffix (docs/analysis.md), longest first.
  constexpr std::pair<std::string_view, std::string_view> kSuffixes[] = {
      {"_S_per_m", "S/m"}, {"_m_per_s", "m/s"}, {"_m2", "m^2"}, {"_m3", "m^3"}, {"_kg", "kg"},
      {"_m", "m"},         {"_s", "s"},         {"_S", "S"},    {"_A", "A"},    {"_J", "J"}};
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(metric);
  while (std::getline(in, part, '.')) parts.push_back(part);
  if (parts.empty()) return metric;
  std::string last = parts.back(), unit;
  for (const auto& [suffix, u] : kSuffixes)
    if (last.size() > suffix.size() && last.ends_with(suffix)) {
      last.resize(last.size() - suffix.size());
      unit = u;
      break;
    }
  std::replace(last.begin(), last.end(), '_', ' ');
  std::string group;
  for (std::size_t k = parts[0] == "deposit" ? 1 : 0; k + 1 < parts.size(); ++k)
    group += (group.empty() ? "" : " ") + parts[k];
  return (group.empty() ? "" : group + ": ") + last + (unit.empty() ? "" : " [" + unit + "]");
}

namespace {

std::string csvCell(std::string_view s) {
  std::string one(s);
  std::replace_if(
      one.begin(), one.end(), [](char c) { return c == '\n' || c == '\r'; }, ' ');
  if (one.find_first_of(",\"") == std::string::npos) return one;
  std::string q = "\"";
  for (const char c : one) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

void flattenInto(const json& j, const std::string& prefix, std::vector<Metric>& out) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it)
      flattenInto(it.value(), prefix.empty() ? it.key() : prefix + "." + it.key(), out);
  } else if (j.is_array()) {
    for (std::size_t k = 0; k < j.size(); ++k)
      flattenInto(j[k], prefix + "." + std::to_string(k), out);
  } else if (j.is_boolean()) {
    out.emplace_back(prefix, j.get<bool>() ? 1.0 : 0.0);
  } else if (j.is_number()) {
    out.emplace_back(prefix, j.get<double>());
  } else if (j.is_null()) {
    out.emplace_back(prefix, std::nullopt);
  } // strings are not metrics
}

std::string describePoint(const std::vector<SweepAxis>& axes, const SweepPoint& p) {
  std::string s;
  for (std::size_t a = 0; a < axes.size(); ++a)
    s += (a ? ", " : "") + axes[a].key + "=" + p.values[a];
  return s;
}

} // namespace

SweepAxis parseVary(std::string_view text) {
  const std::size_t eq = text.find('=');
  auto bad = [&](const std::string& why) {
    return InvalidArgument("--vary " + std::string(text) + ": " + why +
                           "; accepted: KEY=v1,v2,... with a scenario key as --set takes it "
                           "(e.g. --vary contact.E=1e8,1e9)");
  };
  if (eq == std::string_view::npos || eq == 0) throw bad("no KEY= before the values");
  SweepAxis axis;
  axis.key = std::string(text.substr(0, eq));
  if (axis.key.find_first_of(" \t,") != std::string::npos)
    throw bad("the key holds a blank or ','");
  // Split at commas outside [], {} and quotes: a value may be a TOML array or string.
  std::string cur;
  int depth = 0;
  char quote = 0;
  const std::string_view values = text.substr(eq + 1);
  for (std::size_t k = 0; k <= values.size(); ++k) {
    const char c = k < values.size() ? values[k] : ',';
    if (k < values.size() && quote) {
      if (c == quote) quote = 0;
    } else if (k < values.size() && (c == '"' || c == '\'')) {
      quote = c;
    } else if (c == '[' || c == '{') {
      ++depth;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    } else if (c == ',' && depth == 0) {
      if (cur.empty()) throw bad("an empty value");
      if (std::find(axis.values.begin(), axis.values.end(), cur) != axis.values.end())
        throw bad("the value " + cur + " is given twice");
      axis.values.push_back(cur);
      cur.clear();
      continue;
    }
    cur += c;
  }
  if (quote || depth != 0) throw bad("an unclosed quote or bracket");
  return axis;
}

std::vector<SweepPoint> expandSweep(const std::vector<SweepAxis>& axes, bool zip) {
  if (axes.empty())
    throw InvalidArgument("sweep: no --vary given; accepted: at least one --vary KEY=v1,v2,...");
  for (std::size_t a = 0; a < axes.size(); ++a)
    for (std::size_t b = 0; b < a; ++b)
      if (axes[a].key == axes[b].key)
        throw InvalidArgument("--vary " + axes[a].key +
                              " is given twice; accepted: each key once (its values in one list)");
  std::vector<SweepPoint> points;
  if (zip) {
    for (const SweepAxis& ax : axes)
      if (ax.values.size() != axes[0].values.size())
        throw InvalidArgument("--zip: --vary " + axes[0].key + " has " +
                              std::to_string(axes[0].values.size()) + " values and --vary " +
                              ax.key + " has " + std::to_string(ax.values.size()) +
                              "; accepted: lists of the same length (the k-th values go together)");
    for (std::size_t k = 0; k < axes[0].values.size(); ++k) {
      SweepPoint p;
      p.index = k;
      for (const SweepAxis& ax : axes) p.values.push_back(ax.values[k]);
      points.push_back(std::move(p));
    }
    return points;
  }
  std::vector<std::size_t> at(axes.size(), 0);
  for (std::size_t index = 0;; ++index) {
    SweepPoint p;
    p.index = index;
    for (std::size_t a = 0; a < axes.size(); ++a) p.values.push_back(axes[a].values[at[a]]);
    points.push_back(std::move(p));
    std::size_t a = axes.size();
    while (a > 0 && ++at[a - 1] == axes[a - 1].values.size()) at[--a] = 0; // the last fastest
    if (a == 0) return points;
  }
}

std::vector<std::string> pointOverrides(const std::vector<SweepAxis>& axes, const SweepPoint& p) {
  std::vector<std::string> out;
  for (std::size_t a = 0; a < axes.size(); ++a) out.push_back(axes[a].key + "=" + p.values[a]);
  return out;
}

std::string sanitizeName(std::string_view text, std::size_t maxLength) {
  std::string s;
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    const bool keep =
        std::isalnum(u) || c == '.' || c == '_' || c == '+' || c == '-' || c == '=' || c == '~';
    s += keep && u < 128 ? c : '_';
  }
  if (s.empty()) s = "_";
  if (s[0] == '.' || s[0] == '~') s[0] = '_'; // no ".", "..", hidden name nor ~user
  maxLength = std::max<std::size_t>(maxLength, 16);
  if (s.size() > maxLength) {
    char tag[16];
    std::snprintf(tag, sizeof tag, "~%08llx",
                  static_cast<unsigned long long>(fnv1a64(text) & 0xffffffffULL));
    s = s.substr(0, maxLength - std::strlen(tag)) + tag;
  }
  return s;
}

void assignFolders(const std::vector<SweepAxis>& axes, std::vector<SweepPoint>& points) {
  std::set<std::string> taken; // lower case: a case-insensitive file system folds them
  auto lower = [](std::string s) {
    for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
  };
  for (SweepPoint& p : points) {
    std::string name;
    for (std::size_t a = 0; a < axes.size(); ++a)
      name += (a ? "_" : "") + axes[a].key + "=" + p.values[a];
    const std::string base = sanitizeName(name);
    std::string candidate = base;
    for (int n = 2; taken.count(lower(candidate)) != 0; ++n)
      candidate = sanitizeName(base + "~" + std::to_string(n), base.size() + 8);
    taken.insert(lower(candidate));
    p.folder = candidate;
  }
}

std::vector<Metric> flattenRunJson(std::string_view text) {
  json j = json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object())
    throw InvalidArgument("run.json: not a JSON object; accepted: run.json as a run writes it");
  j.erase("exit_code");
  j.erase("lost_ids");
  std::vector<Metric> out;
  flattenInto(j, "", out);
  // run.json's deposit object has had deposited_fraction since it distinguished deposited from
  // attached; a point's run.json written before has the count ratio computed here.
  if (j.contains("deposit") && j["deposit"].is_object() &&
      !j["deposit"].contains("deposited_fraction")) {
    const json& d = j["deposit"];
    auto num = [&](const char* k) {
      return d.contains(k) && d[k].is_number() ? d[k].get<double>() : 0.0;
    };
    const double all = num("deposited") + num("in_flight") + num("lost");
    out.emplace_back("deposit.deposited_fraction",
                     all > 0 ? std::optional<double>(num("deposited") / all) : std::nullopt);
  }
  return out;
}

PointStatus readPointStatus(const fs::path& dir) {
  PointStatus s;
  const bool checkpoint = hasCheckpoint(dir);
  const std::optional<std::string> text = readSmallFile(dir / "run.json");
  json j = text ? json::parse(*text, nullptr, false) : json();
  if (!text || j.is_discarded() || !j.is_object()) {
    s.state = checkpoint ? PointState::Resumable : PointState::NotRun;
    s.status = checkpoint ? "unfinished" : "not run";
    s.message = lastLine(dir / "run.log");
    return s;
  }
  s.status = j.value("exit_status", std::string("unknown"));
  s.message = j.value("message", std::string());
  if (j.contains("exit_code") && j["exit_code"].is_number_integer())
    s.exitCode = j["exit_code"].get<int>();
  if (j.contains("wall_time_s") && j["wall_time_s"].is_number())
    s.wallSeconds = j["wall_time_s"].get<double>();
  s.metrics = flattenRunJson(*text);
  if (s.status == "success")
    s.state = PointState::Finished;
  else if (s.status == "interrupted")
    s.state = checkpoint ? PointState::Resumable : PointState::NotRun;
  else
    s.state = PointState::Failed;
  return s;
}

std::vector<std::string> metricColumns(const std::vector<SweepRow>& rows,
                                       const std::vector<std::string>& expected) {
  std::vector<std::string> cols = expected;
  std::set<std::string> seen(cols.begin(), cols.end());
  for (const SweepRow& r : rows)
    for (const Metric& m : r.status.metrics)
      if (m.first != "wall_time_s" && seen.insert(m.first).second) cols.push_back(m.first);
  cols.erase(std::remove(cols.begin(), cols.end(), "wall_time_s"), cols.end()); // its own column
  return cols;
}

std::string sweepCsv(const std::vector<SweepAxis>& axes, const std::vector<SweepRow>& rows,
                     const std::vector<std::string>& metricCols) {
  std::string out;
  // Appended piece by piece: GCC 12's -Wrestrict misfires on "," + std::string.
  auto cell = [&out](std::string_view v, bool first = false) {
    if (!first) out += ',';
    out += v;
  };
  cell("point,folder", true);
  for (const SweepAxis& ax : axes) cell(csvCell(ax.key));
  cell("status,exit_code,wall_time_s");
  for (const std::string& m : metricCols) cell(csvCell(m));
  cell("message\n");
  for (const SweepRow& r : rows) {
    cell(std::to_string(r.point.index), true);
    cell(csvCell(r.point.folder));
    for (const std::string& v : r.point.values) cell(csvCell(v));
    cell(csvCell(r.status.status));
    cell(r.status.exitCode ? std::to_string(*r.status.exitCode) : std::string());
    cell(r.status.wallSeconds ? formatNumber(*r.status.wallSeconds) : std::string());
    for (const std::string& m : metricCols) {
      const auto it = std::find_if(r.status.metrics.begin(), r.status.metrics.end(),
                                   [&](const Metric& x) { return x.first == m; });
      cell(it != r.status.metrics.end() && it->second ? formatNumber(*it->second) : std::string());
    }
    cell(csvCell(r.status.message));
    out += '\n';
  }
  return out;
}

std::vector<std::string> defaultSweepMetrics() {
  return {"deposit.deposited_fraction", "deposit.transfer_efficiency", "deposit.footprint_area_m2",
          "deposit.mean_thickness_m"};
}

namespace {

double mean(const std::vector<double>& v) {
  double sum = 0.0;
  for (const double x : v) sum += x;
  return sum / static_cast<double>(v.size());
}

} // namespace

SweepEstimate estimateSweep(const SweepProgressState& st) {
  // A running point never counts as done: its final outputs may take long after its
  // simulated end.
  constexpr double kRunningAtMost = 0.99;
  SweepEstimate e;
  double done = static_cast<double>(st.finished);
  for (const SweepProgressState::Running& r : st.running)
    if (r.time && r.duration > 0) done += std::clamp(*r.time / r.duration, 0.0, kRunningAtMost);
  e.fraction = st.points > 0 ? std::min(done / static_cast<double>(st.points), 1.0) : 1.0;
  // The rate of a point not measured yet: the finished points' (whole runs, final outputs
  // included), else the running points' own.
  std::optional<double> rate;
  if (!st.finishedRates.empty()) {
    rate = mean(st.finishedRates);
  } else {
    std::vector<double> own;
    for (const SweepProgressState::Running& r : st.running)
      if (r.rate) own.push_back(*r.rate);
    if (!own.empty()) rate = mean(own);
  }
  const double tail = st.finishedTails.empty() ? 0.0 : mean(st.finishedTails);
  // Each slot's wall time left; the queued points go to the slot that frees first.
  std::vector<double> slots(std::max<std::size_t>(st.jobs, st.running.size()), 0.0);
  for (std::size_t k = 0; k < st.running.size(); ++k) {
    const SweepProgressState::Running& r = st.running[k];
    const double t = r.time.value_or(0.0);
    if (r.time && t >= r.duration) { // writing its final outputs: as long as the others did
      if (st.finished == 0) return e;
      slots[k] = std::max(0.0, tail - r.tail);
    } else if (r.rate)
      slots[k] = *r.rate * (r.duration - t) + tail;
    else if (rate)
      slots[k] = r.time ? *rate * (r.duration - t) : std::max(0.0, *rate * r.duration - r.elapsed);
    else
      return e;
  }
  for (const double duration : st.queued) {
    if (!rate) return e;
    *std::min_element(slots.begin(), slots.end()) += *rate * duration;
  }
  e.etaSeconds = *std::max_element(slots.begin(), slots.end());
  return e;
}

std::string formatEta(const std::optional<double>& seconds) {
  return seconds ? "ETA " + formatWallSeconds(*seconds) : "ETA unknown";
}

namespace {

/// A sweep as its manifest holds it.
struct Sweep {
  fs::path dir;
  std::string scenario;
  std::string scenarioHash; ///< of the resolved base scenario (the file with the common --set)
  std::vector<std::string> common; ///< --set for every point
  bool zip = false;
  std::vector<SweepAxis> axes;
  std::vector<SweepPoint> points;
  /// Per point: the FNV-1a of its resolved scenario ("" when unknown: a manifest of before)
  std::vector<std::string> pointHashes;
  std::vector<double> durations;            ///< per point [s] (not in the manifest)
  std::vector<std::string> expectedMetrics; ///< run.json's numbers for this scenario
  std::vector<std::string> plotMetrics;
};

json manifestJson(const Sweep& s, const std::vector<SweepRow>* rows) {
  json m;
  m["format"] = "electrodem sweep";
  m["version"] = kManifestVersion;
  m["scenario"] = s.scenario;
  m["scenario_fnv1a64"] = s.scenarioHash;
  m["set"] = s.common;
  m["mode"] = s.zip ? "zip" : "grid";
  json vary = json::array();
  for (const SweepAxis& ax : s.axes) vary.push_back({{"key", ax.key}, {"values", ax.values}});
  m["vary"] = vary;
  m["metric_columns"] = s.expectedMetrics;
  m["plot_metrics"] = s.plotMetrics;
  json points = json::array();
  for (const SweepPoint& p : s.points) {
    json values;
    for (std::size_t a = 0; a < s.axes.size(); ++a) values[s.axes[a].key] = p.values[a];
    json entry{{"index", p.index}, {"folder", "points/" + p.folder}, {"values", values}};
    if (p.index < s.pointHashes.size() && !s.pointHashes[p.index].empty())
      entry["scenario_fnv1a64"] = s.pointHashes[p.index];
    if (rows) {
      const PointStatus& st = (*rows)[p.index].status;
      entry["status"] = st.status;
      entry["exit_code"] = st.exitCode ? json(*st.exitCode) : json(nullptr);
      entry["message"] = st.message;
    }
    points.push_back(entry);
  }
  m["points"] = points;
  return m;
}

/// The sweep DIR's manifest read back (--collect, and the check that a re-run is the same sweep).
Sweep readManifest(const fs::path& dir) {
  const fs::path file = dir / kManifest;
  const std::optional<std::string> text = readSmallFile(file);
  if (!text)
    throw InvalidArgument("sweep " + dir.string() + ": no readable " + file.string() +
                          "; accepted: a folder written by electrodem sweep (--out or --emit)");
  const json m = json::parse(*text, nullptr, false);
  auto bad = [&](const std::string& why) {
    return InvalidArgument(file.string() + ": " + why +
                           "; accepted: the manifest as electrodem sweep wrote it");
  };
  if (m.is_discarded() || !m.is_object() || m.value("format", "") != "electrodem sweep")
    throw bad("not a sweep manifest");
  if (m.value("version", 0) != kManifestVersion)
    throw bad("version " + std::to_string(m.value("version", 0)) + " (this program reads " +
              std::to_string(kManifestVersion) + ")");
  Sweep s;
  s.dir = dir;
  try {
    s.scenario = m.at("scenario").get<std::string>();
    s.scenarioHash = m.at("scenario_fnv1a64").get<std::string>();
    s.common = m.at("set").get<std::vector<std::string>>();
    s.zip = m.at("mode").get<std::string>() == "zip";
    for (const json& ax : m.at("vary"))
      s.axes.push_back(
          {ax.at("key").get<std::string>(), ax.at("values").get<std::vector<std::string>>()});
    s.expectedMetrics = m.at("metric_columns").get<std::vector<std::string>>();
    s.plotMetrics = m.at("plot_metrics").get<std::vector<std::string>>();
    for (const json& pj : m.at("points")) {
      SweepPoint p;
      p.index = s.points.size();
      for (const SweepAxis& ax : s.axes)
        p.values.push_back(pj.at("values").at(ax.key).get<std::string>());
      const std::string folder = pj.at("folder").get<std::string>();
      // The folder is ours (points/NAME, sanitised): anything else is not followed.
      if (!folder.starts_with("points/") || sanitizeName(folder.substr(7)) != folder.substr(7))
        throw bad("point " + std::to_string(p.index) + " has the folder " + folder);
      p.folder = folder.substr(7);
      s.pointHashes.push_back(pj.value("scenario_fnv1a64", std::string()));
      s.points.push_back(std::move(p));
    }
  } catch (const json::exception& e) {
    throw bad(e.what());
  }
  // The lists as the command line's: an edited list that a sweep refuses (an empty or repeated
  // value, a key twice, zip lists of other lengths) is refused here too, and every point must
  // be the one the lists give.
  std::vector<SweepPoint> expected;
  try {
    for (const SweepAxis& ax : s.axes) {
      std::string text = ax.key + "=";
      for (std::size_t k = 0; k < ax.values.size(); ++k) text += (k ? "," : "") + ax.values[k];
      if (parseVary(text).values != ax.values)
        throw InvalidArgument("--vary " + text + ": its values do not split back into the list");
    }
    expected = expandSweep(s.axes, s.zip);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(file.string() + ": " + e.what());
  }
  if (expected.size() != s.points.size())
    throw bad("it lists " + std::to_string(s.points.size()) + " points, its --vary lists give " +
              std::to_string(expected.size()));
  for (const SweepPoint& p : s.points)
    for (std::size_t a = 0; a < s.axes.size(); ++a)
      if (p.values[a] != expected[p.index].values[a])
        throw bad("point " + std::to_string(p.index) + " has " + s.axes[a].key + " = " +
                  p.values[a] + ", its --vary lists give " + expected[p.index].values[a] +
                  " for point " + std::to_string(p.index));
  return s;
}

std::string hexHash(std::string_view text) {
  char hash[24];
  std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(fnv1a64(text)));
  return hash;
}

/// Each --vary key once however it is spelt, and none also a --set key (its values would
/// replace the --set value at every point): the keys compared as scenario text resolves them
/// (io::findScenarioKey). `where` begins the message.
void checkDistinctKeys(const std::vector<SweepAxis>& axes, const std::vector<std::string>& common,
                       const std::string& text, const std::string& file, const std::string& where) {
  std::vector<std::string> keys;
  for (const SweepAxis& ax : axes) {
    const std::string c = io::findScenarioKey(text, file, ax.key).path;
    for (std::size_t b = 0; b < keys.size(); ++b)
      if (keys[b] == c)
        throw InvalidArgument(where + "--vary " + axes[b].key + " and --vary " + ax.key +
                              " name one key, " + c +
                              "; accepted: each key once (its values in one list)");
    keys.push_back(c);
  }
  for (const std::string& o : common) {
    const std::string c = io::findScenarioKey(text, file, o.substr(0, o.find('='))).path;
    for (std::size_t b = 0; b < keys.size(); ++b)
      if (keys[b] == c)
        throw InvalidArgument(where + "--set " + o + " and --vary " + axes[b].key +
                              " name one key, " + c +
                              ": the --vary values would replace the --set value at every "
                              "point; accepted: a key in --set or in --vary, not both");
  }
}

/// Every point's scenario against the manifest: as its run used it (scenario.resolved.toml)
/// and as its Slurm task will run it (scenario.toml of --emit), where there. Each --set and the
/// point's --vary values applied to it must change nothing, and its text must be the one the
/// sweep made (its FNV-1a in the manifest), so that a row of sweep.csv never shows values
/// other than its run's. Throws InvalidArgument naming the point, the file, the key and both
/// values.
void checkPointScenarios(const Sweep& s) {
  const std::string manifest = (s.dir / kManifest).string();
  bool keysChecked = false;
  for (const SweepPoint& p : s.points) {
    std::vector<std::string> overrides = s.common;
    for (const std::string& o : pointOverrides(s.axes, p)) overrides.push_back(o);
    for (const char* name : {"scenario.resolved.toml", "scenario.toml"}) {
      const fs::path path = s.dir / "points" / p.folder / name;
      const std::optional<std::string> text = readSmallFile(path);
      if (!text) continue;
      const std::string file = path.string();
      const std::string what = std::string(name) == "scenario.toml"
                                   ? " (the scenario its Slurm task runs)"
                                   : " (the scenario its run used)";
      const std::string where = "sweep point " + std::to_string(p.index) + " (" +
                                describePoint(s.axes, p) + "): " + file + what;
      auto resolved = [&](std::span<const std::string> with) {
        try {
          return io::resolvedToml(io::parseScenario(*text, file, with));
        } catch (const InvalidArgument& e) {
          throw InvalidArgument(where + ": " + e.what());
        }
      };
      if (!keysChecked) {
        checkDistinctKeys(s.axes, s.common, *text, file, manifest + ": ");
        keysChecked = true;
      }
      const std::string as = resolved({});
      if (as != resolved(overrides))
        for (const std::string& o : overrides) {
          if (as == resolved(std::span<const std::string>(&o, 1))) continue;
          const std::string key = o.substr(0, o.find('='));
          const std::optional<std::string> has = io::findScenarioKey(*text, file, key).value;
          throw InvalidArgument(where + " has " + key + " = " + has.value_or("(no value)") +
                                ", but " + manifest + " says " + key + " = " +
                                o.substr(o.find('=') + 1) +
                                "; accepted: points run with their sweep.json's values (delete "
                                "the point's folder to run it again with them)");
        }
      const std::string& made = s.pointHashes[p.index];
      if (!made.empty() && hexHash(*text) != made)
        throw InvalidArgument(where +
                              " is not the scenario the sweep made for this point (FNV-1a " +
                              hexHash(*text) + ", " + manifest + " says " + made +
                              "): a key the sweep neither varies nor sets differs; accepted: "
                              "points run with the sweep's scenario (delete the point's folder "
                              "to run it again with it)");
    }
  }
}

/// The column names of run.json for a scenario: runJson of an empty run with the scenario's
/// species (and lost with removal), flattened; so that sweep.csv has every column even when no
/// point has finished, and --metric is checked before anything runs.
std::vector<std::string> expectedMetrics(const io::Scenario& sc) {
  RunInfo info;
  info.removal = sc.domain && sc.domain->removes();
  if (sc.domain && sc.domain->removesFar()) info.lostFar = 0;
  DepositMetrics d;
  const std::size_t n = sc.species.size();
  for (auto* counts : {&d.depositedCount, &d.attachedCount, &d.inFlightCount}) counts->assign(n, 0);
  for (auto* masses : {&d.depositedMass, &d.attachedMass, &d.inFlightMass}) masses->assign(n, 0.0);
  if (info.removal) d.lost = 0;
  std::vector<std::string> names;
  for (const Species& sp : sc.species) names.push_back(sp.name);
  info.deposit = depositJson(d, names);
  // Every run.json object belongs here, so that its numbers are columns before any point ran
  // and --metric accepts them: the impact statistics (none yet), sigma* when asked for.
  info.impacts = impactsJson({}, names);
  if (sc.analysis.conductivity)
    info.conductivity =
        conductivityJson(ConductivityResult{}, io::conductivityOptions(sc.analysis));
  // The printed-line metrics when the run will have a track (as run_session decides it: the
  // substrate wall's plane normal, the track at t = 0).
  if (!sc.walls.empty()) {
    const io::WallSpec& w = sc.walls[std::min(sc.analysis.substrateWall, sc.walls.size() - 1)];
    if (io::lineTrack(sc, w.normal, 0.0)) info.line = lineJson(LineMetrics{});
  }
  std::vector<std::string> cols;
  for (const Metric& m : flattenRunJson(runJson(info)))
    if (m.first != "wall_time_s") cols.push_back(m.first);
  return cols;
}

/// Everything up front: the axes, the points, every point's scenario read with its overrides
/// (a typo fails here, before any run), the metrics.
Sweep prepare(const SweepRequest& r, fs::path dir) {
  Sweep s;
  s.scenario = r.scenario;
  s.common = r.overrides;
  s.zip = r.zip;
  for (const std::string& v : r.vary) s.axes.push_back(parseVary(v));
  s.points = expandSweep(s.axes, r.zip);
  assignFolders(s.axes, s.points);
  const io::Scenario base = io::loadScenario(r.scenario, r.overrides);
  const std::string baseText = io::resolvedToml(base);
  s.scenarioHash = hexHash(baseText);
  checkDistinctKeys(s.axes, r.overrides, baseText, r.scenario, "");
  for (const SweepPoint& p : s.points) {
    std::vector<std::string> overrides = r.overrides;
    for (const std::string& o : pointOverrides(s.axes, p)) overrides.push_back(o);
    try {
      const io::Scenario sc = io::loadScenario(r.scenario, overrides);
      s.durations.push_back(sc.duration);
      s.pointHashes.push_back(hexHash(io::resolvedToml(sc)));
    } catch (const InvalidArgument& e) {
      throw InvalidArgument("sweep point " + std::to_string(p.index) + " (" +
                            describePoint(s.axes, p) + "): " + e.what());
    }
  }
  s.expectedMetrics = expectedMetrics(base);
  s.plotMetrics = r.metrics.empty() ? defaultSweepMetrics() : r.metrics;
  for (const std::string& m : s.plotMetrics)
    if (std::find(s.expectedMetrics.begin(), s.expectedMetrics.end(), m) ==
            s.expectedMetrics.end() &&
        m != "wall_time_s") {
      std::string list;
      for (const std::string& c : s.expectedMetrics) list += (list.empty() ? "" : ", ") + c;
      throw InvalidArgument("--metric " + m +
                            ": run.json of this scenario has no such number; "
                            "accepted: wall_time_s, " +
                            list);
    }
  s.dir = dir.empty() ? fs::path("out") / (sanitizeName(base.name) + "_sweep") : dir;
  return s;
}

/// A sweep folder that holds a manifest must hold this very sweep (the same resolved scenario,
/// --set, mode and --vary lists): resuming another sweep's points would mix two studies.
void checkSameSweep(const Sweep& s) {
  std::error_code ec;
  if (!fs::exists(s.dir / kManifest, ec)) return;
  const Sweep old = readManifest(s.dir);
  auto describe = [](const Sweep& w) {
    std::string d = "scenario " + w.scenario + " (resolved FNV-1a " + w.scenarioHash + ")";
    for (const std::string& o : w.common) d += " --set " + o;
    if (w.zip) d += " --zip";
    for (const SweepAxis& ax : w.axes) {
      d += " --vary " + ax.key + "=";
      for (std::size_t k = 0; k < ax.values.size(); ++k) d += (k ? "," : "") + ax.values[k];
    }
    return d;
  };
  const bool same = old.scenarioHash == s.scenarioHash && old.common == s.common &&
                    old.zip == s.zip && old.axes.size() == s.axes.size() &&
                    std::equal(old.axes.begin(), old.axes.end(), s.axes.begin(),
                               [](const SweepAxis& a, const SweepAxis& b) {
                                 return a.key == b.key && a.values == b.values;
                               });
  if (!same)
    throw InvalidArgument("sweep folder " + s.dir.string() + " holds another sweep: " +
                          describe(old) + "; this one is " + describe(s) +
                          "; accepted: the same sweep (to resume it), or another --out");
}

/// sweep.csv, the manifest with the statuses, and the plots, from the rows.
void writeResults(const Sweep& s, const std::vector<SweepRow>& rows, bool quiet) {
  const std::vector<std::string> cols = metricColumns(rows, s.expectedMetrics);
  writeFileAtomically(s.dir / "sweep.csv", sweepCsv(s.axes, rows, cols));
  writeFileAtomically(s.dir / kManifest, manifestJson(s, &rows).dump(2) + "\n");
  auto value = [&](const SweepRow& r, const std::string& m) {
    if (m == "wall_time_s") return r.status.wallSeconds.value_or(std::nan(""));
    for (const Metric& x : r.status.metrics)
      if (x.first == m) return x.second.value_or(std::nan(""));
    return std::nan("");
  };
  const fs::path plots = s.dir / "plots";
  fs::create_directories(plots);
  auto attempt = [&](const fs::path& file, auto&& draw) {
    try {
      draw(file);
    } catch (const std::exception& e) {
      if (!quiet)
        std::cerr << "electrodem: sweep: no plot " << file.string() << ": " << e.what() << "\n";
    }
  };
  for (std::size_t a = 0; a < s.axes.size(); ++a) {
    // No structured binding: clang 14 (the fuzz build) cannot capture one in a lambda.
    const Abscissae ab = axisAbscissae(s.axes[a]);
    const std::vector<double>& x = ab.x;
    const std::string xLabel = axisLabel(s.axes[a]);
    // Sorted by abscissa; one curve per combination of the other axes' values (the grid), or
    // a single curve (one axis, or zipped lists).
    std::vector<std::size_t> order(x.size());
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
    std::sort(order.begin(), order.end(),
              [&](std::size_t i, std::size_t j) { return x[i] < x[j]; });
    std::vector<double> xs;
    for (const std::size_t k : order) xs.push_back(x[k]);
    for (const std::string& m : s.plotMetrics) {
      std::map<std::string, std::vector<double>> curves; // label -> y per sorted value
      std::vector<std::string> labels;
      for (const SweepRow& r : rows) {
        std::string label;
        if (!s.zip)
          for (std::size_t b = 0; b < s.axes.size(); ++b)
            if (b != a)
              label += (label.empty() ? "" : ", ") + s.axes[b].key + " = " + r.point.values[b];
        if (!curves.count(label)) {
          curves[label].assign(xs.size(), std::nan(""));
          labels.push_back(label);
        }
        const std::size_t k = static_cast<std::size_t>(
            std::find(s.axes[a].values.begin(), s.axes[a].values.end(), r.point.values[a]) -
            s.axes[a].values.begin());
        const std::size_t pos =
            static_cast<std::size_t>(std::find(order.begin(), order.end(), k) - order.begin());
        if (pos < xs.size()) curves[label][pos] = value(r, m);
      }
      const std::string yLabel = metricLabel(m);
      std::vector<render::Curve> cs;
      for (const std::string& l : labels)
        cs.push_back({.y = curves[l], .label = l.empty() ? yLabel : l});
      attempt(plots / (sanitizeName(m + "_vs_" + s.axes[a].key) + ".png"), [&](const fs::path& f) {
        render::writeLinePlot(xs, cs,
                              render::LinePlot{.title = yLabel + " against " + s.axes[a].key,
                                               .xLabel = xLabel,
                                               .yLabel = yLabel,
                                               .logY = false,
                                               .markers = true},
                              f);
      });
    }
  }
  if (s.zip || s.axes.size() != 2) return;
  // Two axes of a grid: a heat map per metric, cells in increasing abscissa order.
  const Abscissae a0 = axisAbscissae(s.axes[0]), a1 = axisAbscissae(s.axes[1]);
  const std::vector<double>&x0 = a0.x, &x1 = a1.x;
  auto sortedIndex = [](const std::vector<double>& x) {
    std::vector<std::size_t> order(x.size()), pos(x.size());
    for (std::size_t k = 0; k < x.size(); ++k) order[k] = k;
    std::sort(order.begin(), order.end(),
              [&](std::size_t i, std::size_t j) { return x[i] < x[j]; });
    for (std::size_t k = 0; k < x.size(); ++k) pos[order[k]] = k;
    return pos;
  };
  const std::vector<std::size_t> p0 = sortedIndex(x0), p1 = sortedIndex(x1);
  for (const std::string& m : s.plotMetrics) {
    render::HeatMap map{.title = metricLabel(m),
                        .xLabel = axisLabel(s.axes[0]),
                        .yLabel = axisLabel(s.axes[1]),
                        .valueLabel = metricLabel(m),
                        .x = {},
                        .y = {},
                        .value = std::vector<double>(x0.size() * x1.size(), std::nan("")),
                        .equalAspect = false,
                        .note = {}};
    map.x = x0;
    map.y = x1;
    std::sort(map.x.begin(), map.x.end());
    std::sort(map.y.begin(), map.y.end());
    for (const SweepRow& r : rows) {
      const std::size_t i = r.point.index / x1.size(), j = r.point.index % x1.size();
      map.value[p0[i] + x0.size() * p1[j]] = value(r, m);
    }
    attempt(plots / (sanitizeName(m + "_map") + ".png"),
            [&](const fs::path& f) { render::writeHeatMap(map, f); });
  }
}

/// The rows of every point from its folder.
std::vector<SweepRow> rowsFromFolders(const Sweep& s) {
  std::vector<SweepRow> rows;
  for (const SweepPoint& p : s.points)
    rows.push_back({p, readPointStatus(s.dir / "points" / p.folder)});
  return rows;
}

/// "3 finished, 1 failed, 2 not run" (the states present, in this order).
std::string stateCounts(const std::vector<SweepRow>& rows) {
  constexpr std::pair<PointState, const char*> kStates[] = {{PointState::Finished, "finished"},
                                                            {PointState::Failed, "failed"},
                                                            {PointState::Resumable, "resumable"},
                                                            {PointState::NotRun, "not run"}};
  std::string out;
  for (const auto& entry : kStates) { // no structured binding: clang 14 cannot capture one
    const auto n = std::count_if(rows.begin(), rows.end(), [&](const SweepRow& row) {
      return row.status.state == entry.first;
    });
    if (n > 0) out += (out.empty() ? "" : ", ") + std::to_string(n) + " " + entry.second;
  }
  return out.empty() ? "no points" : out;
}

int exitFor(const std::vector<SweepRow>& rows) {
  for (const SweepRow& r : rows)
    if (r.status.state != PointState::Finished) return kExitSomePointsFailed;
  return kExitOk;
}

std::string shellQuote(const std::string& s) {
  std::string q = "'";
  for (const char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

/// The options every point's run gets from the sweep.
std::vector<std::string> runOptions(const SweepRequest& r) {
  std::vector<std::string> o{"--quiet"};
  if (!r.checkpointEvery.empty()) o.insert(o.end(), {"--checkpoint-every", r.checkpointEvery});
  return o;
}

/// The #SBATCH lines of --sbatch values: each value's options (split at blanks), one line
/// each, so "--time=2:00:00 --mem=4G" gives two. An option is one shell word starting with
/// '-': a newline or quote would end the line or change the script.
std::string sbatchLines(const std::vector<std::string>& given) {
  std::string lines;
  for (const std::string& value : given) {
    std::istringstream words(value);
    std::string w;
    bool any = false;
    while (words >> w) {
      any = true;
      const bool plain = w.find_first_of("\"'`$\\;&|<>(){}") == std::string::npos;
      if (w[0] != '-' || !plain)
        throw InvalidArgument("--sbatch " + shellQuote(value) + ": " + shellQuote(w) +
                              " is not an sbatch option; accepted: options such as "
                              "--time=02:00:00 --mem=4G --partition=short --cpus-per-task=4, "
                              "without quotes or shell characters");
      lines += "#SBATCH " + w + "\n";
    }
    if (!any)
      throw InvalidArgument("--sbatch '': empty; accepted: sbatch options such as --time=02:00:00");
  }
  return lines;
}

int emit(const SweepRequest& r, const Sweep& s) {
  const std::string siteLines = sbatchLines(r.sbatch); // bad input before anything is written
  for (const SweepPoint& p : s.points) {
    std::vector<std::string> overrides = r.overrides;
    for (const std::string& o : pointOverrides(s.axes, p)) overrides.push_back(o);
    const fs::path dir = s.dir / "points" / p.folder;
    fs::create_directories(dir);
    writeFileAtomically(dir / "scenario.toml",
                        io::resolvedToml(io::loadScenario(r.scenario, overrides)));
  }
  const fs::path abs = fs::absolute(s.dir).lexically_normal();
  // Paths go into the script single-quoted; in its comments on one line.
  auto comment = [](std::string t) {
    std::replace_if(
        t.begin(), t.end(), [](char c) { return c == '\n' || c == '\r'; }, ' ');
    return t;
  };
  std::string opts;
  for (const std::string& o : runOptions(r)) opts += " " + shellQuote(o);
  const std::string series =
      r.seriesEvery ? " --series-every " + std::to_string(r.seriesEvery) : std::string();
  const std::size_t n = s.points.size();
  std::string script = "#!/usr/bin/env bash\n";
  script += "# electrodem sweep: " + std::to_string(n) + " points of " + comment(s.scenario) +
            " (docs/sweep.md).\n";
  script += "# Submit: sbatch " + comment(abs.string()) + "/sweep.slurm\n";
  script += "# Resubmit the same way after a time limit or a failed node: a point that ran to its\n"
            "# end (success or failure) returns at once, an interrupted one resumes from its\n"
            "# checkpoint, the others start. Then: electrodem sweep --collect DIR.\n"
            "# A task by hand: SLURM_ARRAY_TASK_ID=3 bash sweep.slurm (task i = point i).\n";
  script += "#SBATCH --job-name=electrodem-sweep\n";
  script += "#SBATCH --array=0-" + std::to_string(n - 1) + "\n";
  script += "#SBATCH --ntasks=" + std::to_string(r.ranks) +
            "\n"
            "# SIGTERM 2 minutes before the time limit: the run checkpoints and stops (exit 143).\n"
            "#SBATCH --signal=B:TERM@120\n";
  script += siteLines;
  script += "set -euo pipefail\n";
  // The sweep folder: given, or the one this script is in (bash sweep.slurm), or the one
  // sbatch ran in (sbatch runs a copy of the script elsewhere), or where it was emitted; so a
  // sweep folder moved to a cluster runs where it is.
  script += "sweep=\"${ELECTRODEM_SWEEP_DIR:-}\"\n"
            "here=\"$(cd \"$(dirname \"${BASH_SOURCE[0]}\")\" && pwd)\"\n"
            "[ -n \"$sweep\" ] || { [ -f \"$here/sweep.json\" ] && sweep=\"$here\"; } || true\n"
            "[ -n \"$sweep\" ] || { [ -f \"${SLURM_SUBMIT_DIR:-/nonexistent}/sweep.json\" ] &&\n"
            "  sweep=\"$SLURM_SUBMIT_DIR\"; } || true\n";
  script += "[ -n \"$sweep\" ] || sweep=" + shellQuote(abs.string()) + "\n";
  // The program: given, or the emitting one, or the electrodem on PATH when that one is not
  // on this machine.
  script += "electrodem=\"${ELECTRODEM:-}\"\n";
  script +=
      "[ -n \"$electrodem\" ] || electrodem=" + shellQuote(fs::absolute(r.program).string()) + "\n";
  script += "if [ ! -x \"$electrodem\" ] && command -v electrodem >/dev/null; then\n"
            "  electrodem=\"$(command -v electrodem)\"\n"
            "fi\n"
            "# The threads Slurm gave the task (--cpus-per-task), not every core of the node.\n"
            "if [ -n \"${SLURM_CPUS_PER_TASK:-}\" ]; then export "
            "OMP_NUM_THREADS=\"$SLURM_CPUS_PER_TASK\"; fi\n";
  // --ranks N: each point one run over N ranks of the allocation (docs/parallel.md).
  std::string launch;
  if (r.ranks > 1) {
    script += "# Each point runs on " + std::to_string(r.ranks) +
              " MPI ranks: mpirun in the allocation, or the launcher in ELECTRODEM_MPIRUN\n"
              "# (e.g. ELECTRODEM_MPIRUN=\"srun --mpi=pmix\").\n";
    script += "read -r -a launcher <<<\"${ELECTRODEM_MPIRUN:-mpirun -np " +
              std::to_string(r.ranks) + "}\"\n";
    script +=
        "# Open MPI kills the ranks ~2 s after it forwards the SIGTERM: time for the step and\n"
        "# the checkpoint (docs/parallel.md, \"Interrupting\").\n"
        "export OMPI_MCA_odls_base_sigkill_timeout=\"${OMPI_MCA_odls_base_sigkill_timeout:-60}"
        "\"\n";
    launch = "\"${launcher[@]}\" ";
  }
  script += "folders=(\n";
  for (const SweepPoint& p : s.points) script += "  " + shellQuote(p.folder) + "\n";
  script += ")\n";
  script += "i=\"${SLURM_ARRAY_TASK_ID:?run with sbatch, or set SLURM_ARRAY_TASK_ID}\"\n"
            "point=\"$sweep/points/${folders[$i]}\"\n"
            "if [ -f \"$point/run.json\" ] &&\n"
            "  ! grep -q '\"exit_status\": \"interrupted\"' \"$point/run.json\"; then\n"
            "  echo \"point $i: ran already ($point/run.json); delete that file to run it again\"\n"
            "  exit 0\n"
            "fi\n"
            "exec >>\"$point/run.log\" 2>&1\n"
            "if compgen -G \"$point/checkpoints/checkpoint_*.edc\" >/dev/null; then\n";
  script += "  exec " + launch + "\"$electrodem\" run --resume \"$point\"" + opts + "\n";
  script += "fi\n";
  script += "exec " + launch + "\"$electrodem\" run \"$point/scenario.toml\" --out \"$point\" " +
            "--overwrite" + opts + series + "\n";
  writeFileAtomically(s.dir / "sweep.slurm", script);
  writeFileAtomically(s.dir / kManifest, manifestJson(s, nullptr).dump(2) + "\n");
  if (!r.quiet)
    std::cerr << "electrodem: sweep: " << n << " points written to " << s.dir.string()
              << "; submit with: sbatch " << (s.dir / "sweep.slurm").string()
              << "; then: electrodem sweep --collect " << s.dir.string() << "\n";
  return kExitOk;
}

/// The progress of the whole sweep (estimateSweep): a bar with the ETA redrawn on a terminal,
/// else a line every `every` seconds (as run's --progress-every); a line per finished point.
class SweepProgress {
public:
  SweepProgress(bool quiet, bool terminal, double every)
      : bar_(!quiet && terminal), lines_(!quiet), every_(quiet || terminal ? 0.0 : every),
        start_(std::chrono::steady_clock::now()) {}
  void line(const std::string& text) {
    if (!lines_) return;
    if (bar_) std::fputs("\r\033[K", stderr);
    std::fprintf(stderr, "%s\n", text.c_str());
    drawn_ = -1.0;
  }
  void update(const SweepProgressState& st, std::size_t failed) {
    const double wall = elapsed();
    const bool draw = bar_ && wall - drawn_ >= 0.5;
    const bool print = every_ > 0 && wall - printed_ >= every_;
    if (!draw && !print) return;
    const SweepEstimate e = estimateSweep(st);
    const std::string eta = formatEta(e.etaSeconds);
    if (draw) {
      drawn_ = wall;
      constexpr int kWidth = 30;
      const int filled = static_cast<int>(e.fraction * kWidth);
      std::fprintf(
          stderr,
          "\r  [%s%s] %5.1f%%  %zu/%zu points, %zu running, %zu failed  wall %.0f s  %s\033[K",
          std::string(static_cast<std::size_t>(filled), '#').c_str(),
          std::string(static_cast<std::size_t>(kWidth - filled), '.').c_str(), 100.0 * e.fraction,
          st.finished, st.points, st.running.size(), failed, wall, eta.c_str());
    }
    if (print) {
      printed_ = wall;
      std::string at;
      for (const SweepProgressState::Running& r : st.running) {
        char one[16] = "?";
        if (r.time && r.duration > 0)
          std::snprintf(one, sizeof one, "%.0f%%", 100.0 * std::min(*r.time / r.duration, 1.0));
        at += (at.empty() ? " (at " : ", ") + std::string(one);
      }
      std::fprintf(stderr,
                   "electrodem: sweep: progress %.1f%%: %zu of %zu points finished (%zu failed), "
                   "%zu running%s, wall %.3g s, %s\n",
                   100.0 * e.fraction, st.finished, st.points, failed, st.running.size(),
                   (at.empty() ? at : at + ")").c_str(), wall, eta.c_str());
    }
  }
  void done() {
    if (bar_) std::fputs("\r\033[K", stderr);
  }
  double elapsed() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

private:
  bool bar_, lines_;
  double every_;
  std::chrono::steady_clock::time_point start_;
  double drawn_ = -1.0, printed_ = -1e300; // the first line at once
};

struct Child {
  std::size_t point = 0;
  pid_t pid = -1;
  bool resumed = false;
  std::chrono::steady_clock::time_point started;
  /// Its start, on the clock of file times: a timeseries.csv older than this is an earlier
  /// run's (a retried or killed one), not this run's progress.
  fs::file_time_type startedFile;
  std::optional<double> time;       ///< its simulated time, from this run's series
  std::optional<double> anchorWall; ///< the wall and simulated time its rate is measured
  double anchorTime = 0.0;          ///< from: 0 and 0 afresh, its first series resumed
  std::optional<double> rate;       ///< wall s per simulated s since the anchor
  std::optional<double> reachedEnd; ///< wall s when its series reached the duration
};

/// A descriptor of at least 3 (close-on-exec): a sweep started with stdin, stdout or stderr
/// closed gets 0, 1 or 2 from open, which dup2 onto itself would leave close-on-exec.
int aboveStdio(int fd) {
  if (fd < 0 || fd > 2) return fd;
  const int moved = ::fcntl(fd, F_DUPFD_CLOEXEC, 3);
  const int err = errno;
  ::close(fd);
  errno = err;
  return moved;
}

/// Starts `program args...` with stdout and stderr appended to log and stdin from /dev/null.
/// The child ends with the sweep: on Linux it gets SIGKILL when the sweep dies without having
/// stopped it (kill -9, a crash), so that no orphaned run holds the point's folder; the rerun
/// resumes the point from its last checkpoint. A sweep that stops (a signal, an error) sends
/// SIGTERM instead and waits: the run writes a checkpoint then. fork and exec, not
/// posix_spawn: the death signal must be set in the child before exec.
pid_t spawn(const fs::path& program, const std::vector<std::string>& args, const fs::path& log,
            const std::vector<std::string>& env) {
  std::vector<std::string> argvS{program.string()};
  argvS.insert(argvS.end(), args.begin(), args.end());
  std::vector<char*> argv, envp;
  for (std::string& a : argvS) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::vector<std::string> envS = env;
  for (std::string& e : envS) envp.push_back(e.data());
  envp.push_back(nullptr);
  const int in = aboveStdio(::open("/dev/null", O_RDONLY | O_CLOEXEC));
  const int out = aboveStdio(::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644));
  int report[2] = {-1, -1}; // the child writes exec's errno here; closed by a successful exec
  if (in < 0 || out < 0 || ::pipe2(report, O_CLOEXEC) != 0) {
    const int err = errno;
    for (const int fd : {in, out, report[0], report[1]})
      if (fd >= 0) ::close(fd);
    throw OutputError("sweep: cannot start a point: " + log.string() + ": " + std::strerror(err));
  }
  const pid_t parent = ::getpid();
  // Signals blocked across fork: the child must not run the sweep's handler (which only sets a
  // flag) for a signal meant to end it; it restores the defaults before unblocking.
  sigset_t all, old;
  sigfillset(&all);
  ::pthread_sigmask(SIG_SETMASK, &all, &old);
  const pid_t pid = ::fork();
  if (pid == 0) { // the child: async-signal-safe calls only, up to exec
    struct sigaction dfl {};
    dfl.sa_handler = SIG_DFL;
    ::sigaction(SIGINT, &dfl, nullptr);
    ::sigaction(SIGTERM, &dfl, nullptr);
    int err = 0;
#ifdef __linux__
    // getppid afterwards: the sweep may have died before the death signal was set.
    if (::prctl(PR_SET_PDEATHSIG, SIGKILL) != 0) err = errno;
    if (err == 0 && ::getppid() != parent) ::_exit(128 + SIGKILL);
#endif
    if (err == 0 && (::dup2(in, 0) < 0 || ::dup2(out, 1) < 0 || ::dup2(out, 2) < 0)) err = errno;
    ::pthread_sigmask(SIG_SETMASK, &old, nullptr);
    if (err == 0) {
      ::execve(argv[0], argv.data(), envp.data());
      err = errno;
    }
    [[maybe_unused]] const ssize_t w = ::write(report[1], &err, sizeof err);
    ::_exit(127);
  }
  const int forkErr = errno;
  ::pthread_sigmask(SIG_SETMASK, &old, nullptr);
  for (const int fd : {in, out, report[1]}) ::close(fd);
  int err = pid < 0 ? forkErr : 0;
  if (pid > 0) {
    ssize_t n;
    while ((n = ::read(report[0], &err, sizeof err)) < 0 && errno == EINTR) {
    }
    if (n != static_cast<ssize_t>(sizeof err))
      err = 0; // exec closed the pipe: started
    else
      ::waitpid(pid, nullptr, 0); // it exits 127 at once
  }
  ::close(report[0]);
  if (err != 0)
    throw OutputError("sweep: cannot start " + program.string() + ": " + std::strerror(err));
  return pid;
}

/// The children's environment: ours, with OMP_NUM_THREADS = cores / jobs (at least 1) unless it
/// is set, so that --jobs runs do not oversubscribe the cores.
std::vector<std::string> childEnvironment(std::size_t jobs) {
  std::vector<std::string> env;
  bool omp = false;
  for (char** e = environ; e && *e; ++e) {
    env.emplace_back(*e);
    omp = omp || env.back().starts_with("OMP_NUM_THREADS=");
  }
  if (!omp) {
    const unsigned cores = std::max(1U, std::thread::hardware_concurrency());
    env.push_back("OMP_NUM_THREADS=" + std::to_string(std::max<std::size_t>(1, cores / jobs)));
  }
  return env;
}

/// The points a local run of the sweep starts (docs/sweep.md "Resuming"): all but the finished
/// ones and, without --retry-failed, the failed ones.
struct PointsToRun {
  std::vector<std::size_t> todo;
  std::size_t skipped = 0;
};
PointsToRun pointsToRun(const SweepRequest& r, const std::vector<SweepRow>& rows) {
  PointsToRun p;
  for (const SweepRow& row : rows) {
    const PointState st = row.status.state;
    if (st == PointState::Finished || (st == PointState::Failed && !r.retryFailed)) {
      ++p.skipped;
      continue;
    }
    p.todo.push_back(row.point.index);
  }
  return p;
}

/// The status of a point whose run ended with waitpid's `got` and `st`: its run.json's, or
/// what the exit code says when it ended before writing one (bad input, a signal, a crash).
PointStatus endedStatus(const fs::path& dir, pid_t got, int st,
                        std::chrono::steady_clock::time_point started) {
  const int code = got < 0           ? -1
                   : WIFEXITED(st)   ? WEXITSTATUS(st)
                   : WIFSIGNALED(st) ? 128 + WTERMSIG(st)
                                     : -1;
  PointStatus status = readPointStatus(dir);
  const bool ranToEnd =
      status.exitCode.has_value() && *status.exitCode == code && status.state != PointState::NotRun;
  if (!ranToEnd) {
    status.exitCode = code;
    status.status = code == kExitBadInput                           ? "bad input"
                    : code == kExitOutputError                      ? "output error"
                    : code == kExitOutOfMemory                      ? "out of memory"
                    : code == 128 + SIGINT || code == 128 + SIGTERM ? "interrupted"
                                                                    : "failed";
    if (WIFSIGNALED(st)) status.message = "killed by signal " + std::to_string(WTERMSIG(st));
    if (status.state != PointState::Resumable) status.state = PointState::Failed;
  }
  if (!status.wallSeconds)
    status.wallSeconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return status;
}

/// A sweep's points run here as child processes, at most --jobs at once (docs/sweep.md
/// "Running, in parallel"): the rows, the points left, the running children and the counts.
class LocalSweep {
public:
  LocalSweep(const SweepRequest& r, const Sweep& s, const SweepHooks& hooks,
             std::vector<SweepRow> rows, PointsToRun points)
      : r_(r), s_(s), hooks_(hooks), rows_(std::move(rows)), todo_(std::move(points.todo)),
        progress_(r.quiet, isatty(STDERR_FILENO) != 0, r.progressEvery),
        env_(childEnvironment(r.jobs)) {
    if (points.skipped > 0)
      progress_.line("electrodem: sweep " + s.dir.string() + ": " + std::to_string(points.skipped) +
                     " of " + std::to_string(rows_.size()) +
                     " points ran already (skipped; --retry-failed runs failed ones again)");
  }

  /// Runs the points until all are done or a stop request's runs have stopped; returns the
  /// signal that stopped the sweep (0: none).
  int run() {
    // An error that ends the sweep while points run (say, a point that cannot be started):
    // they write a checkpoint and stop, and the sweep waits for them, as for a signal.
    struct StopOnUnwind {
      std::vector<Child>& children;
      ~StopOnUnwind() {
        for (const Child& c : children) ::kill(c.pid, SIGTERM);
        for (const Child& c : children) ::waitpid(c.pid, nullptr, 0);
      }
    } stopOnUnwind{running_};
    while ((!stopSignal_ && next_ < todo_.size()) || !running_.empty()) {
      if (!stopSignal_ && hooks_.stopRequested && hooks_.stopRequested()) forwardStop();
      while (!stopSignal_ && next_ < todo_.size() && running_.size() < r_.jobs)
        if (!startNext()) break;
      reapEnded();
      for (Child& c : running_) observe(c);
      if (!stopSignal_) progress_.update(progressState(), failed_); // stopping: no ETA
      if (!running_.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    progress_.done();
    return stopSignal_;
  }

  const std::vector<SweepRow>& rows() const { return rows_; }

private:
  fs::path pointDir(std::size_t i) const { return s_.dir / "points" / s_.points[i].folder; }

  static double since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  }

  /// A running point's simulated time from its timeseries.csv, when this run wrote it, and its
  /// rate since the anchor.
  void observe(Child& c) const {
    const fs::path series = pointDir(c.point) / "timeseries.csv";
    std::error_code ec;
    const fs::file_time_type written = fs::last_write_time(series, ec);
    if (ec || written < c.startedFile) return;
    const double wall = since(c.started), t = seriesTime(pointDir(c.point));
    c.time = t;
    if (!c.anchorWall) {
      c.anchorWall = wall;
      c.anchorTime = t;
    }
    if (t > c.anchorTime && wall > *c.anchorWall)
      c.rate = (wall - *c.anchorWall) / (t - c.anchorTime);
    if (!c.reachedEnd && t >= s_.durations[c.point]) c.reachedEnd = wall;
  }

  SweepProgressState progressState() const {
    SweepProgressState st;
    st.jobs = r_.jobs;
    st.points = todo_.size();
    st.finished = finished_;
    st.finishedRates = finishedRates_;
    st.finishedTails = finishedTails_;
    for (const Child& c : running_) {
      const double wall = since(c.started);
      st.running.push_back({.duration = s_.durations[c.point],
                            .time = c.time,
                            .elapsed = wall,
                            .rate = c.rate,
                            .tail = c.reachedEnd ? wall - *c.reachedEnd : 0.0});
    }
    for (std::size_t k = next_; k < todo_.size(); ++k) st.queued.push_back(s_.durations[todo_[k]]);
    return st;
  }

  /// The runs checkpoint and stop (exit 128 + signal); the sweep waits for them.
  void forwardStop() {
    stopSignal_ = hooks_.stopSignal ? hooks_.stopSignal() : SIGINT;
    for (const Child& c : running_) ::kill(c.pid, stopSignal_);
    progress_.line("electrodem: sweep: stopping: " + std::to_string(running_.size()) +
                   " running point(s) write a checkpoint; run the same command to resume");
  }

  /// A point done (its run ended, or it could not start): its row and its line, by its index
  /// (sweep.csv's and the Slurm task's) with the count done so far.
  void report(std::size_t i, PointStatus status, const std::string& how) {
    const SweepPoint& p = s_.points[i];
    ++finished_;
    const bool ok = status.state == PointState::Finished;
    if (ok && status.wallSeconds && s_.durations[i] > 0)
      finishedRates_.push_back(*status.wallSeconds / s_.durations[i]);
    std::string line = "electrodem: sweep: [" + std::to_string(finished_) + "/" +
                       std::to_string(todo_.size()) + "] point " + std::to_string(p.index) + " (" +
                       describePoint(s_.axes, p) + ")" + how + ": " + status.status;
    if (!ok && status.exitCode) line += " (exit " + std::to_string(*status.exitCode) + ")";
    if (status.wallSeconds)
      line += " in " + formatNumber(std::round(*status.wallSeconds * 10) / 10) + " s";
    if (!ok && !status.message.empty()) line += ": " + status.message.substr(0, 300);
    progress_.line(line);
    rows_[i].status = std::move(status);
  }

  /// Starts the next point to run, or reports it when its folder is in use or its run ended
  /// while the sweep waited for the folder. False when a stop came while waiting (the point
  /// is left to run).
  bool startNext() {
    const std::size_t i = todo_[next_++];
    const fs::path dir = pointDir(i);
    fs::create_directories(dir);
    // The point's folder is ours once its lock is: the run of a sweep killed a moment ago
    // may still hold it (it got SIGKILL when that sweep died, and is ending). Its state is
    // read again under the lock, and the run started after the lock is let go.
    std::optional<OutputFolderLock> lock;
    try {
      lock.emplace(dir, "sweep point", kPointLockWait, hooks_.stopRequested);
    } catch (const InvalidArgument& e) {
      if (hooks_.stopRequested && hooks_.stopRequested()) {
        --next_; // not tried: the stop came while waiting
        return false;
      }
      PointStatus busy;
      busy.status = "in use";
      busy.message = e.what();
      ++failed_;
      report(i, std::move(busy), "");
      return true;
    }
    PointStatus now = readPointStatus(dir);
    if (now.state == PointState::Finished || (now.state == PointState::Failed && !r_.retryFailed)) {
      failed_ += now.state == PointState::Failed ? 1 : 0;
      report(i, std::move(now), " (its run ended while the sweep waited for its folder)");
      return true;
    }
    rows_[i].status = std::move(now);
    Child c;
    c.point = i;
    const std::vector<std::string> args = runArguments(c, dir);
    c.started = std::chrono::steady_clock::now();
    c.startedFile = fs::file_time_type::clock::now();
    if (!c.resumed) c.anchorWall = 0.0; // afresh: from its start at t = 0
    lock.reset();
    c.pid = spawn(r_.program, args, dir / "run.log", env_);
    running_.push_back(c);
    return true;
  }

  /// The point's `electrodem run` arguments: a resume from its checkpoint, or a run afresh.
  std::vector<std::string> runArguments(Child& c, const fs::path& dir) const {
    std::vector<std::string> args{"run"};
    if (rows_[c.point].status.state == PointState::Resumable) {
      args.insert(args.end(), {"--resume", dir.string()});
      c.resumed = true;
    } else {
      // Afresh: an older run's outputs (a failure retried, a run killed before its first
      // checkpoint) go, its checkpoints and run.json included, so that a later resume does
      // not take them for this run's.
      args.insert(args.end(), {r_.scenario, "--out", dir.string(), "--overwrite"});
      for (const std::string& o : r_.overrides) args.insert(args.end(), {"--set", o});
      for (const std::string& o : pointOverrides(s_.axes, s_.points[c.point]))
        args.insert(args.end(), {"--set", o});
      if (r_.seriesEvery)
        args.insert(args.end(), {"--series-every", std::to_string(r_.seriesEvery)});
    }
    for (const std::string& o : runOptions(r_)) args.push_back(o);
    return args;
  }

  /// Reports the points whose runs have ended.
  void reapEnded() {
    for (auto it = running_.begin(); it != running_.end();) {
      int st = 0;
      const pid_t got = ::waitpid(it->pid, &st, WNOHANG);
      if (got == 0 || (got < 0 && errno == EINTR)) {
        ++it;
        continue;
      }
      PointStatus status = endedStatus(pointDir(it->point), got, st, it->started);
      const bool ok = status.state == PointState::Finished;
      failed_ += ok || status.status == "interrupted" ? 0 : 1;
      if (ok && it->reachedEnd) finishedTails_.push_back(since(it->started) - *it->reachedEnd);
      report(it->point, std::move(status), it->resumed ? " resumed" : "");
      it = running_.erase(it);
    }
  }

  const SweepRequest& r_;
  const Sweep& s_;
  const SweepHooks& hooks_;
  std::vector<SweepRow> rows_;
  std::vector<std::size_t> todo_;
  SweepProgress progress_;
  std::vector<std::string> env_;
  std::vector<Child> running_;
  std::size_t next_ = 0, finished_ = 0, failed_ = 0;
  std::vector<double> finishedRates_, finishedTails_;
  int stopSignal_ = 0;
};

int runLocal(const SweepRequest& r, const Sweep& s, const SweepHooks& hooks) {
  std::vector<SweepRow> rows = rowsFromFolders(s);
  PointsToRun points = pointsToRun(r, rows);
  LocalSweep sweep(r, s, hooks, std::move(rows), std::move(points));
  const int stopSignal = sweep.run();
  writeResults(s, sweep.rows(), r.quiet);
  if (!r.quiet)
    std::cerr << "electrodem: sweep: " << (s.dir / "sweep.csv").string() << " and "
              << (s.dir / "plots").string() << " written\n";
  if (stopSignal) return 128 + stopSignal;
  return exitFor(sweep.rows());
}

} // namespace

int runSweep(const SweepRequest& r, const SweepHooks& hooks) {
  if (r.jobs < 1) throw InvalidArgument("--jobs 0; accepted: an integer >= 1");
  if (r.collect) {
    if (r.out.empty()) throw InvalidArgument("sweep --collect DIR: give the sweep folder");
    if (!r.scenario.empty() || !r.vary.empty() || !r.overrides.empty())
      throw InvalidArgument("sweep --collect DIR reads the sweep from DIR/sweep.json: give no "
                            "scenario, --vary or --set with it");
    const fs::path dir = r.out;
    Sweep s = readManifest(dir); // first: a folder that is no sweep is named as such
    const OutputFolderLock lock(dir, "--collect");
    checkPointScenarios(s);
    if (!r.metrics.empty()) s.plotMetrics = r.metrics;
    const std::vector<SweepRow> rows = rowsFromFolders(s);
    writeResults(s, rows, r.quiet);
    if (!r.quiet)
      std::cerr << "electrodem: sweep: collected " << rows.size() << " points into "
                << (dir / "sweep.csv").string() << ": " << stateCounts(rows) << "\n";
    return exitFor(rows);
  }
  if (r.scenario.empty()) throw InvalidArgument("sweep: give a scenario file (or --collect DIR)");
  const Sweep s = prepare(r, r.out);
  const std::string option = r.emit ? "--emit" : "--out";
  std::error_code ec;
  fs::create_directories(s.dir, ec);
  if (ec || !fs::is_directory(s.dir))
    throw InvalidArgument(option + " " + s.dir.string() + ": cannot make the sweep folder" +
                          (ec ? ": " + ec.message() : std::string(": it is not a folder")) +
                          "; accepted: a folder that can be created and written");
  const OutputFolderLock lock(s.dir, option); // one sweep writes a folder at a time
  checkSameSweep(s);
  checkPointScenarios(s);
  if (r.emit) return emit(r, s);
  writeFileAtomically(s.dir / kManifest, manifestJson(s, nullptr).dump(2) + "\n");
  return runLocal(r, s, hooks);
}

} // namespace electrodem::driver
