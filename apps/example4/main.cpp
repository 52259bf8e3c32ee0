// electrodem_example4: the paper's Sec. 4 examples built in code (MODEL.md §10), Example 4 by
// default. Writes CSV frames at t = k t_end / 7, steps.csv (every accepted step) and a
// summary. Usage: electrodem_example4 --help.
#include "electrodem/core/error.hpp"
#include "electrodem/integrate/implicit_staggered.hpp"
#include "electrodem/packing/rsa_packing.hpp"
#include "electrodem/sim/run.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <numeric>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

namespace fs = std::filesystem;
using namespace electrodem;

namespace {

// ------------------------------------------------------------------ command line

enum class Example { One, Two, Three, Four, Mono };

struct Options {
  Example example = Example::Four;
  std::string exampleName = "4";
  std::string out = "out/example4";
  double tEnd = 1.0;
  int frames = 7; // intervals: frames at t = k t_end / 7 (the paper's 0, 1/7, ..., 1 s)
  std::uint64_t seed = 1;
  // MODEL.md §5: the paper never gives the radius of influence; 0.5 m is provisional.
  double nearFieldCutoff = 0.5;
  // Smooth switch-off over the outer 10% of the cut-off: the sharp cut-off's force jump stalls
  // the fixed-point sweeps (thousands of restarts); 0 = sharp. Provisional, like the cut-off.
  double nearFieldTaper = 0.1;
  double particlesScale = 1.0;
  bool box = false;
  std::size_t maxAttempts = 100000;
  double skin = 0.0;
  double progressSeconds = 15.0;
  std::string friction = "stick-slip"; // the paper's regularized law (MODEL.md §3)
  // A restart shrinks dt by at least 10%: (C.5) alone shrinks by ~0.99998 per restart here
  // and Example 4 then needs ~44,000 restarts (BENCHMARKS.md). 1 = the paper's rule alone.
  double maxRestartFactor = 0.9;
};

struct UsageError {
  std::string message;
};

const char* kHelp =
    R"(electrodem_example4: the examples of Zohdi, J. Comput. Phys. 340 (2017), Sec. 4.

Builds the model problem in code (MODEL.md §10): 1900 binder (R = 0.05 m, rho = 2000) and
100 functionalizing (R = 0.2 m, rho = 5000) particles packed by RSA in a cylinder of radius 1,
length 8 centred at (3.5, 0, 0), v0 = (-1, 0, 0), gravity (-9.81, 0, 0), substrate x = -2,
charge per unit surface area 100, mass-based near field (0.5, 1; 0.01, 2), E = (-100, 0, 0)
where x < 2, contact/bond/friction defaults, 300 K, Chow drag, implicit phi = 0.5 with
dt_0 = 2.5e-6, dt_max = 2.5e-4, TOL = 1e-5, K_d = 10.

Options (each takes a value, as "--opt value" or "--opt=value"):
  --example 1|2|3|4|mono  #1 no E, no near field; #2 E only; #3 near field only; #4 both
                          (default 4); mono: #4 with binder particles only, 2000 of them
                          (the paper does not give the monodisperse count; N is kept at 2000)
  --nearfield-cutoff R    near-field radius of influence, a centre distance in m, or "inf"
                          for all pairs (default 0.5). PROVISIONAL: the paper gives no value
                          (MODEL.md §5); its calibration against the paper's figures is a
                          later issue
  --nearfield-taper F     switch the near field off smoothly over the outer fraction F of
                          the cut-off, F in [0, 1] (default 0.1; 0 = sharp cut-off, whose
                          force jump stalls the fixed-point sweeps). PROVISIONAL as above
  --out DIR               output folder (default out/example4)
  --t-end T               simulated duration in s (default 1.0)
  --frames N              frame intervals: frames at t = k T / N, k = 0..N (default 7)
  --seed S                RSA packing seed, an unsigned integer (default 1)
  --particles-scale F     multiply both particle counts by F > 0 (default 1; for quick runs)
  --region cylinder|box   packing region: the cylinder or the 8 x 2 x 2 box (default cylinder)
  --rsa-attempts N        RSA attempts per sphere (default 100000)
  --skin S                Verlet skin in m, 0 = half the smallest radius (default 0)
  --friction LAW          stick-slip (the paper's, default), cundall-strack or none
  --max-restart-factor F  a restart shrinks dt by at least this factor, in (0, 1]
                          (default 0.9; 1 = the paper's (C.5) rule alone, which here
                          shrinks dt by ~0.99998 per restart and needs ~10x the time)
  --progress-seconds S    wall seconds between progress lines, 0 = none (default 15)
  --help                  this text

Outputs in DIR (each written atomically): frame_NNN.csv (id, species, x, y, z, vx, vy, vz,
radius, charge; species 0 binder, 1 functionalizing), frames.csv (frame, t, file), steps.csv
(every accepted step) and summary.txt. Exit codes: 0 done, 1 run failed (the frames written
so far are kept), 2 bad command line.
)";

std::string_view stripped(std::string_view s) {
  while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
  while (!s.empty() && s.back() == ' ') s.remove_suffix(1);
  return s;
}

[[noreturn]] void badValue(std::string_view opt, std::string_view value,
                           std::string_view accepted) {
  throw UsageError{"invalid value '" + std::string(value) + "' for " + std::string(opt) +
                   ": expected " + std::string(accepted)};
}

double parseDouble(std::string_view opt, std::string_view text, std::string_view accepted,
                   bool (*ok)(double)) {
  const std::string_view s = stripped(text);
  double v = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc{} || end != s.data() + s.size() || std::isnan(v) || !ok(v))
    badValue(opt, text, accepted);
  return v;
}

std::uint64_t parseUnsigned(std::string_view opt, std::string_view text, std::uint64_t lo,
                            std::uint64_t hi, std::string_view accepted) {
  const std::string_view s = stripped(text);
  std::uint64_t v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc{} || end != s.data() + s.size() || v < lo || v > hi)
    badValue(opt, text, accepted);
  return v;
}

Options parseArgs(int argc, char** argv, bool& help) {
  Options o;
  help = false;
  for (int k = 1; k < argc; ++k) {
    std::string arg = argv[k];
    if (arg == "--help" || arg == "-h") {
      help = true;
      return o;
    }
    if (arg.rfind("--", 0) != 0)
      throw UsageError{"unexpected argument '" + arg + "': options start with -- (see --help)"};
    std::string value;
    const auto eq = arg.find('=');
    if (eq != std::string::npos) {
      value = arg.substr(eq + 1);
      arg = arg.substr(0, eq);
    } else {
      if (k + 1 >= argc) throw UsageError{"option " + arg + " needs a value (see --help)"};
      value = argv[++k];
    }
    if (arg == "--example") {
      static const std::map<std::string, Example> names{{"1", Example::One},
                                                        {"2", Example::Two},
                                                        {"3", Example::Three},
                                                        {"4", Example::Four},
                                                        {"mono", Example::Mono}};
      const auto it = names.find(value);
      if (it == names.end()) badValue(arg, value, "one of 1, 2, 3, 4, mono");
      o.example = it->second;
      o.exampleName = value;
    } else if (arg == "--nearfield-cutoff") {
      o.nearFieldCutoff = parseDouble(arg, value, "a distance > 0 in m, or inf for all pairs",
                                      [](double v) { return v > 0.0; });
    } else if (arg == "--out") {
      if (value.empty()) badValue(arg, value, "a non-empty folder path");
      o.out = value;
    } else if (arg == "--t-end") {
      o.tEnd = parseDouble(arg, value, "a finite time > 0 in s",
                           [](double v) { return std::isfinite(v) && v > 0.0; });
    } else if (arg == "--frames") {
      o.frames =
          static_cast<int>(parseUnsigned(arg, value, 1, 100000, "an integer in [1, 100000]"));
    } else if (arg == "--seed") {
      o.seed = parseUnsigned(arg, value, 0, std::numeric_limits<std::uint64_t>::max(),
                             "an unsigned 64-bit integer");
    } else if (arg == "--particles-scale") {
      o.particlesScale = parseDouble(arg, value, "a finite factor in (0, 100]",
                                     [](double v) { return v > 0.0 && v <= 100.0; });
    } else if (arg == "--region") {
      if (value != "cylinder" && value != "box") badValue(arg, value, "cylinder or box");
      o.box = value == "box";
    } else if (arg == "--rsa-attempts") {
      o.maxAttempts = parseUnsigned(arg, value, 1, 1000000000, "an integer in [1, 1e9]");
    } else if (arg == "--skin") {
      o.skin = parseDouble(arg, value, "a finite length >= 0 in m (0 = automatic)",
                           [](double v) { return std::isfinite(v) && v >= 0.0; });
    } else if (arg == "--friction") {
      if (value != "stick-slip" && value != "cundall-strack" && value != "none")
        badValue(arg, value, "stick-slip, cundall-strack or none");
      o.friction = value;
    } else if (arg == "--nearfield-taper") {
      o.nearFieldTaper = parseDouble(arg, value, "a fraction of the cut-off in [0, 1]",
                                     [](double v) { return v >= 0.0 && v <= 1.0; });
    } else if (arg == "--max-restart-factor") {
      o.maxRestartFactor = parseDouble(arg, value, "a factor in (0, 1] (1 = the paper's rule)",
                                       [](double v) { return v > 0.0 && v <= 1.0; });
    } else if (arg == "--progress-seconds") {
      o.progressSeconds = parseDouble(arg, value, "a finite number of seconds >= 0",
                                      [](double v) { return std::isfinite(v) && v >= 0.0; });
    } else {
      throw UsageError{"unknown option '" + arg + "' (see --help)"};
    }
  }
  return o;
}

// ------------------------------------------------------------------ scenario (MODEL.md §10)

constexpr std::uint32_t kBinder = 0, kFunctionalizing = 1, kSubstrate = 2;

struct Scenario {
  bool electric = false, nearField = false;
  std::size_t binder = 0, functionalizing = 0;
};

Scenario scenarioFor(const Options& o) {
  Scenario s;
  s.electric =
      o.example == Example::Two || o.example == Example::Four || o.example == Example::Mono;
  s.nearField =
      o.example == Example::Three || o.example == Example::Four || o.example == Example::Mono;
  const double f = o.particlesScale;
  if (o.example == Example::Mono) {
    s.binder = static_cast<std::size_t>(std::lround(2000 * f));
  } else {
    s.binder = static_cast<std::size_t>(std::lround(1900 * f));
    s.functionalizing = static_cast<std::size_t>(std::lround(100 * f));
  }
  if (s.binder + s.functionalizing == 0)
    throw UsageError{"--particles-scale " + std::to_string(f) + " leaves no particle"};
  return s;
}

SpeciesTable makeSpecies() {
  // Species defaults are the paper's contact, friction and bond values (MODEL.md §10).
  SpeciesTable sp;
  Species binder;
  binder.name = "binder";
  binder.density = 2000.0;
  Species func;
  func.name = "functionalizing";
  func.density = 5000.0;
  Species substrate; // §12.14: the substrate's stiffness enters K_p,ij by the same average
  substrate.name = "substrate";
  sp.add(binder);
  sp.add(func);
  sp.add(substrate);
  return sp;
}

ForceModel makeModel(const Scenario& sc, const Options& o) {
  ForceModel m; // contact law, thermal softening, bonds and Chow drag at their defaults
  m.gravity.g = {-9.81, 0.0, 0.0};
  if (sc.electric) {
    m.lorentz.electric = {-100.0, 0.0, 0.0};
    m.lorentz.region = FieldRegion::belowX(2.0); // "E starts below the plane x = 2"
  }
  if (sc.nearField) {
    m.nearField.enabled = true;
    m.nearField.basis = NearFieldBasis::Mass; // "the alpha is per unit mass"
    m.nearField.abar1 = 0.5;
    m.nearField.beta1 = 1.0;
    m.nearField.abar2 = 0.01;
    m.nearField.beta2 = 2.0;
    m.nearField.cutoff = o.nearFieldCutoff;
    m.nearField.taper = o.nearFieldTaper;
  }
  if (o.friction == "cundall-strack") m.friction = CundallStrack{};
  if (o.friction == "none") m.friction = NoFriction{};
  m.walls.push_back(Wall{Plane{{-2.0, 0.0, 0.0}, {1.0, 0.0, 0.0}}, kSubstrate, 300.0});
  return m;
}

// ------------------------------------------------------------------ output

/// Writes the whole file next to its destination, then renames: readers never see a torn file.
void writeAtomic(const fs::path& path, const std::string& content) {
  // Built by appending: GCC 12 warns falsely (-Wrestrict) on "." + std::string.
  std::string tmpName(1, '.');
  tmpName += path.filename().string();
  tmpName += ".tmp";
  const fs::path tmp = path.parent_path() / tmpName;
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw std::runtime_error("cannot open " + tmp.string() + " for writing");
    f << content;
    f.flush();
    if (!f) throw std::runtime_error("write to " + tmp.string() + " failed");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec)
    throw std::runtime_error("cannot rename " + tmp.string() + " to " + path.string() + ": " +
                             ec.message());
}

std::string frameCsv(const System& sys) {
  const auto& s = sys.particles();
  std::ostringstream os;
  os << std::setprecision(17);
  os << "id,species,x,y,z,vx,vy,vz,radius,charge\n";
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Vec3& r = s.position(i);
    const Vec3& v = s.velocity(i);
    os << i << ',' << s.species(i) << ',' << r.x << ',' << r.y << ',' << r.z << ',' << v.x << ','
       << v.y << ',' << v.z << ',' << s.radius(i) << ',' << s.charge(i) << '\n';
  }
  return os.str();
}

/// landing[k]: step k ended on an output time, usually shortened to land there (§12.10), so
/// its dt is no measure of the controller; the dt plot leaves those out.
std::string stepsCsv(const std::vector<StepRecord>& recs, const std::vector<char>& landing) {
  std::ostringstream os;
  os << std::setprecision(17);
  os << "step,t,dt,sweeps,error,restarts,ke_translational,ke_rotational,next_dt,landing\n";
  for (std::size_t k = 0; k < recs.size(); ++k) {
    const StepRecord& r = recs[k];
    os << k + 1 << ',' << r.t << ',' << r.dt << ',' << r.sweeps << ',' << r.error << ','
       << r.restarts << ',' << r.kineticTranslational << ',' << r.kineticRotational << ','
       << r.nextDt << ',' << (landing[k] ? 1 : 0) << '\n';
  }
  return os.str();
}

// ------------------------------------------------------------------ analysis for the log

std::size_t substrateContacts(const System& sys) {
  const auto& s = sys.particles();
  const Plane& p = sys.forceField().model().walls.at(0).plane;
  std::size_t n = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (planeGeometry(s.position(i), s.radius(i), p).touching) ++n;
  return n;
}

struct Cluster {
  std::size_t size = 0;
  double xmin = 0.0, xmax = 0.0;
};

/// Aggregates ("droplets"): groups of particles linked by gaps below 10% of R_i + R_j.
/// O(N^2), run once per frame only.
std::vector<Cluster> clusters(const System& sys) {
  const auto& s = sys.particles();
  const std::size_t n = s.size();
  std::vector<std::size_t> parent(n);
  std::iota(parent.begin(), parent.end(), std::size_t{0});
  auto find = [&](std::size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const double reach = 1.1 * (s.radius(i) + s.radius(j));
      if (norm2(s.position(i) - s.position(j)) < reach * reach) parent[find(i)] = find(j);
    }
  std::map<std::size_t, Cluster> byRoot;
  for (std::size_t i = 0; i < n; ++i) {
    Cluster& c = byRoot[find(i)];
    const double x = s.position(i).x;
    c.xmin = c.size == 0 ? x : std::min(c.xmin, x);
    c.xmax = c.size == 0 ? x : std::max(c.xmax, x);
    c.size += 1;
  }
  std::vector<Cluster> out;
  for (const auto& [root, c] : byRoot) out.push_back(c);
  std::sort(out.begin(), out.end(),
            [](const Cluster& a, const Cluster& b) { return a.size > b.size; });
  return out;
}

std::string describeClusters(const std::vector<Cluster>& cs, std::size_t n) {
  // Aggregates of at least 2% of the particles count as droplets; the rest is loose powder.
  const std::size_t big = std::max<std::size_t>(10, n / 50);
  std::ostringstream os;
  os << std::fixed << std::setprecision(2);
  std::size_t count = 0, loose = 0;
  for (const Cluster& c : cs) {
    if (c.size >= big)
      ++count;
    else
      loose += c.size;
  }
  os << count << " aggregates of >= " << big << " particles";
  std::size_t shown = 0;
  for (const Cluster& c : cs) {
    if (c.size < big || shown == 4) break;
    os << (shown == 0 ? ": " : "; ") << c.size << " in x [" << c.xmin << ", " << c.xmax << "]";
    ++shown;
  }
  os << "; " << loose << " particles elsewhere";
  return os.str();
}

double seconds(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

// ------------------------------------------------------------------ the run

int run(const Options& o) {
  using clock = std::chrono::steady_clock;
  const auto tStart = clock::now();
  const Scenario sc = scenarioFor(o);
  const fs::path out(o.out);
  fs::create_directories(out);

  const std::string cutoffText = std::isfinite(o.nearFieldCutoff)
                                     ? detail::concat(o.nearFieldCutoff, " m")
                                     : std::string("inf (all pairs)");
  std::ostringstream config;
  config << "example " << o.exampleName << ": E field " << (sc.electric ? "on" : "off")
         << ", near field " << (sc.nearField ? "on" : "off") << "\n"
         << "particles: " << sc.binder << " binder + " << sc.functionalizing
         << " functionalizing, RSA in the " << (o.box ? "8 x 2 x 2 box" : "cylinder R 1, L 8")
         << ", seed " << o.seed << "\n";
  if (o.friction != "stick-slip") config << "friction: " << o.friction << "\n";
  config << "max restart factor: " << o.maxRestartFactor
         << (o.maxRestartFactor < 1.0 ? " (the paper's rule is 1)" : " (the paper's rule)") << "\n";
  if (sc.nearField)
    config << "near-field cut-off: " << cutoffText << ", taper " << o.nearFieldTaper
           << " (PROVISIONAL: not given by the paper, MODEL.md §5; calibration is a later issue)\n";
  config << "t_end " << o.tEnd << " s, " << o.frames + 1 << " frames, output " << out.string()
         << "\n";
  std::cout << config.str() << std::flush;
  writeAtomic(out / "summary.txt", config.str() + "status: running\n");

  // Packing (MODEL.md §10).
  std::vector<double> radii(sc.binder, 0.05);
  radii.insert(radii.end(), sc.functionalizing, 0.2);
  const PackingRegion region = o.box ? PackingRegion::box({3.5, 0.0, 0.0}, {8.0, 2.0, 2.0})
                                     : PackingRegion::cylinderX({3.5, 0.0, 0.0}, 1.0, 8.0);
  const RsaResult pack = rsaPack(radii, region, {o.seed, o.maxAttempts});
  const auto tPacked = clock::now();
  std::cout << "RSA: volume fraction " << pack.volumeFraction << ", " << pack.attempts
            << " attempts, " << seconds(tPacked - tStart) << " s\n";

  const SpeciesTable species = makeSpecies();
  ParticleStore ps;
  ps.reserve(radii.size());
  for (std::size_t k = 0; k < radii.size(); ++k) {
    ParticleSpec p;
    p.position = pack.centres[k];
    p.velocity = {-1.0, 0.0, 0.0};
    p.radius = radii[k];
    p.species = k < sc.binder ? kBinder : kFunctionalizing;
    p.temperature = 300.0;
    ps.add(p, species);
  }
  assignCharges(ps, ChargeRule::PerUnitArea, 100.0); // MODEL.md §5 default
  System sys(std::move(ps), species, makeModel(sc, o),
             NeighborSettings{NeighborMethod::CellList, o.skin});
  ImplicitParams ip; // phi = 0.5 and the paper's dt_0, dt_max, TOL, K_d (MODEL.md §9)
  ip.control.maxRestartFactor = o.maxRestartFactor;
  ImplicitStaggered integ(ip);
  const auto tSetup = clock::now();

  std::vector<StepRecord> recs;
  std::vector<char> landing;
  double target = 0.0;
  std::ostringstream frameIndex;
  frameIndex << std::setprecision(17) << "frame,t,file\n";
  double wallOutput = 0.0, wallStepping = 0.0;
  auto lastProgress = clock::now();
  const std::size_t n = sys.particles().size();

  auto writeFrame = [&](int k) {
    const auto t0 = clock::now();
    std::ostringstream name;
    name << "frame_" << std::setw(3) << std::setfill('0') << k << ".csv";
    writeAtomic(out / name.str(), frameCsv(sys));
    frameIndex << k << ',' << sys.time() << ',' << name.str() << '\n';
    writeAtomic(out / "frames.csv", frameIndex.str());
    writeAtomic(out / "steps.csv", stepsCsv(recs, landing));
    std::size_t restarts = 0;
    for (const auto& r : recs) restarts += static_cast<std::size_t>(r.restarts);
    std::cout << std::setprecision(6) << "frame " << k << " t = " << sys.time()
              << " s: " << recs.size() << " steps, " << restarts << " restarts, dt "
              << integ.currentDt() << ", " << substrateContacts(sys) << " on the substrate, "
              << sys.history().bondCount() << " bonds, near-field list pairs "
              << sys.interactions().nearField().stats().pairs / 2 << ", wall "
              << seconds(clock::now() - tStart) << " s\n  " << describeClusters(clusters(sys), n)
              << "\n"
              << std::flush;
    wallOutput += seconds(clock::now() - t0);
  };

  std::string failure;
  int frameDone = -1;
  auto tAdvance = clock::now();
  try {
    writeFrame(0);
    frameDone = 0;
    const StepObserver observer = [&](const System& s, const StepRecord& r) {
      recs.push_back(r);
      landing.push_back(r.t == target);
      if (o.progressSeconds > 0.0 && seconds(clock::now() - lastProgress) >= o.progressSeconds) {
        lastProgress = clock::now();
        std::cout << std::setprecision(6) << "  t = " << s.time() << " s, step " << recs.size()
                  << ", dt " << r.dt << ", sweeps " << r.sweeps << ", restarts " << r.restarts
                  << ", list pairs: contacts " << s.interactions().contacts().stats().pairs / 2
                  << ", near field " << s.interactions().nearField().stats().pairs / 2 << ", wall "
                  << seconds(lastProgress - tStart) << " s\n"
                  << std::flush;
      }
    };
    for (int k = 1; k <= o.frames; ++k) {
      // t_k = t_end k / N lands exactly on t_end at k = N (§12.10).
      const double tk = k == o.frames ? o.tEnd : o.tEnd * k / o.frames;
      tAdvance = clock::now();
      target = tk;
      advanceTo(sys, integ, tk, observer);
      wallStepping += seconds(clock::now() - tAdvance);
      writeFrame(k);
      frameDone = k;
    }
  } catch (const SolverError& e) {
    wallStepping += seconds(clock::now() - tAdvance);
    failure = detail::concat("solver failed at t = ", sys.time(), " s after ", recs.size(),
                             " steps: ", e.what());
  }

  // Summary (also written to summary.txt).
  std::size_t restarts = 0, sweeps = 0, atMax = 0;
  double dtMin = std::numeric_limits<double>::infinity(), tReachMax = -1.0;
  for (std::size_t k = 0; k < recs.size(); ++k) {
    const StepRecord& r = recs[k];
    restarts += static_cast<std::size_t>(r.restarts);
    sweeps += static_cast<std::size_t>(r.sweeps);
    if (!landing[k]) dtMin = std::min(dtMin, r.dt); // landing steps are shortened on purpose
    if (r.dt >= ip.control.dtMax * (1 - 1e-12)) {
      ++atMax;
      if (tReachMax < 0.0) tReachMax = r.t;
    }
  }
  const double wallTotal = seconds(clock::now() - tStart);
  std::ostringstream sum;
  sum << std::setprecision(6);
  sum << config.str();
  sum << "status: " << (failure.empty() ? "completed" : "FAILED: " + failure) << "\n"
      << "simulated to t = " << sys.time() << " s; frames written: " << frameDone + 1 << "\n"
      << "steps: " << recs.size() << ", restarts: " << restarts << ", sweeps: " << sweeps
      << " (mean " << (recs.empty() ? 0.0 : double(sweeps) / double(recs.size())) << ")\n"
      << "dt: min " << (std::isfinite(dtMin) ? dtMin : 0.0)
      << " (output-landing steps aside), reaches dt_max = " << ip.control.dtMax
      << " first at t = " << tReachMax << " s, steps at dt_max: " << atMax
      << ", final proposal: " << integ.currentDt() << "\n"
      << "bonds: " << sys.history().bondCount()
      << ", particles touching the substrate: " << substrateContacts(sys) << " of " << n << "\n"
      << "aggregates: " << describeClusters(clusters(sys), n) << "\n"
      << "neighbour-list builds: contacts " << sys.interactions().contacts().stats().builds
      << ", near field " << sys.interactions().nearField().stats().builds << "\n"
      << "final kinetic energy: translational " << translationalKineticEnergy(sys.particles())
      << " J, rotational " << rotationalKineticEnergy(sys.particles()) << " J\n"
      << "wall time: total " << wallTotal << " s = packing " << seconds(tPacked - tStart)
      << " + setup " << seconds(tSetup - tPacked) << " + stepping " << wallStepping << " + output "
      << wallOutput << "\n";
  try {
    writeAtomic(out / "steps.csv", stepsCsv(recs, landing));
    writeAtomic(out / "summary.txt", sum.str());
  } catch (const std::exception& e) {
    std::cerr << "electrodem_example4: " << e.what() << "\n";
    failure = failure.empty() ? e.what() : failure;
  }
  std::cout << "---- summary\n" << sum.str() << std::flush;
  if (!failure.empty()) {
    std::cerr << "electrodem_example4: " << failure << "\n"
              << "the " << frameDone + 1 << " frames written so far are kept in " << out.string()
              << "\n";
    return 1;
  }
  return 0;
}

} // namespace

int main(int argc, char** argv) {
  Options opts;
  try {
    bool help = false;
    opts = parseArgs(argc, argv, help);
    if (help) {
      std::cout << kHelp;
      return 0;
    }
    scenarioFor(opts); // reject a scale that leaves no particle before any work
  } catch (const UsageError& e) {
    std::cerr << "electrodem_example4: " << e.message << "\n";
    return 2;
  }
  try {
    return run(opts);
  } catch (const UsageError& e) {
    std::cerr << "electrodem_example4: " << e.message << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "electrodem_example4: " << e.what() << "\n";
    return 1;
  }
}
