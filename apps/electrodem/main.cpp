// electrodem: the command-line front end. Thin: it parses the command line, reports progress
// and maps failures to exit codes; the scenario layer reads and validates, the output layer
// writes, the core simulates.
#include "electrodem/core/error.hpp"
#include "electrodem/io/output.hpp"
#include "electrodem/io/scenario.hpp"
#include "electrodem/render/frame_render.hpp"
#include "electrodem/sim/observables.hpp"
#include "electrodem/sim/run.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

namespace fs = std::filesystem;
using namespace electrodem;

namespace {

constexpr int kOk = 0, kBadInput = 2, kNumerical = 3;

// The signal that asked us to stop (0: none); the run finishes its step, writes its outputs
// and exits 128 + signal (130 for SIGINT, 143 for SIGTERM), the shell convention.
std::atomic<int> gInterrupted{0};
extern "C" void onSignal(int sig) {
  gInterrupted = sig;
}
struct Interrupted {};

struct RunOptions {
  std::string scenario, out, log;
  std::vector<std::string> overrides;
  bool quiet = false;
  std::size_t seriesEvery = 1; ///< --series-every: observe and write every N-th step
};

/// The live progress line on stderr (only when stderr is a terminal).
class Progress {
public:
  Progress(bool enabled, double duration) : enabled_(enabled), duration_(duration) {}
  void update(const StepRecord& rec, double wall) {
    if (!enabled_ || wall - last_ < 0.25) return;
    last_ = wall;
    const double frac = duration_ > 0 ? rec.t / duration_ : 1.0;
    const double eta = frac > 0 ? wall * (1.0 - frac) / frac : 0.0;
    std::fprintf(stderr, "\r  t = %.5g s (%5.1f%%)  dt %.3g  K %d  wall %.1f s  ETA %.0f s   ",
                 rec.t, 100.0 * frac, rec.dt, rec.sweeps, wall, eta);
  }
  void done() {
    if (enabled_) std::fputc('\n', stderr);
  }

private:
  bool enabled_;
  double duration_, last_ = -1.0;
};

/// --log FILE: a plain-text record of the run (a line per frame, warnings, the summary or
/// failure), flushed line by line so a killed run keeps everything up to its last line.
class LogFile {
public:
  explicit LogFile(const std::string& path) {
    if (path.empty()) return;
    f_ = std::fopen(path.c_str(), "w");
    if (!f_)
      throw InvalidArgument("--log " + path + ": cannot open for writing: " + std::strerror(errno));
  }
  ~LogFile() {
    if (f_) std::fclose(f_);
  }
  LogFile(const LogFile&) = delete;
  LogFile& operator=(const LogFile&) = delete;
  void line(const std::string& text, double wall) {
    if (!f_) return;
    std::fprintf(f_, "[%9.2f s] %s\n", wall, text.c_str());
    std::fflush(f_);
  }

private:
  std::FILE* f_ = nullptr;
};

int check(const RunOptions& o) {
  const io::Scenario sc = io::loadScenario(o.scenario, o.overrides);
  const io::BuiltScenario b = io::build(sc);
  std::cout << o.scenario << ": valid (" << b.particles.size() << " particles, " << b.species.size()
            << " species, duration " << b.duration << " s)\n";
  return kOk;
}

int run(const RunOptions& o) {
  const auto start = std::chrono::system_clock::now();
  const auto t0 = std::chrono::steady_clock::now();
  auto wall = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  // Bad input (exit 2) is found here, before anything is written.
  const io::Scenario sc = io::loadScenario(o.scenario, o.overrides);
  io::BuiltScenario b = io::build(sc);
  const fs::path out = o.out.empty() ? fs::path("out") / b.name : fs::path(o.out);
  LogFile log(o.log); // an unwritable log is bad input: found before anything is written
  fs::create_directories(out);
  log.line("electrodem " + std::string(ELECTRODEM_VERSION) + " run " + o.scenario + " -> " +
               out.string() + " (" + std::to_string(b.particles.size()) + " particles)",
           wall());
  writeFileAtomically(out / "scenario.resolved.toml", io::resolvedToml(sc));

  RunInfo info;
  info.version = ELECTRODEM_VERSION;
  info.gitCommit = ELECTRODEM_GIT_COMMIT;
  info.scenario = o.scenario;
  info.start = start;
  System sys(std::move(b.particles), b.species, b.model, b.neighbors);
  std::unique_ptr<Integrator> integ = b.makeIntegrator();
  TimeSeriesWriter series(out / "timeseries.csv");
  FrameSeriesWriter frames(out);
  // Pictures: one fixed camera for the whole run, fitted to the initial state.
  const render::Camera camera = render::fitCamera(sys.particles(), sys.forceField().model().walls);
  std::vector<fs::path> pictures;
  std::vector<double> pictureTimes;
  auto writeFrame = [&] {
    const fs::path vtp = frames.write(sys, analyze(sys));
    fs::path png = vtp;
    png.replace_extension(".png");
    render::writeFramePng(sys.particles(), sys.forceField().model().walls, camera, sys.time(),
                          b.name, png);
    pictures.push_back(png);
    pictureTimes.push_back(sys.time());
  };
  Progress progress(!o.quiet && isatty(STDERR_FILENO), b.duration);
  bool warnedEps = false;
  std::size_t steps = 0, restarts = 0;
  double lastDt = 0.0;
  auto finish = [&](int code, const std::string& status, const std::string& message) {
    progress.done();
    series.flush();
    info.wallSeconds = wall();
    info.simulatedTime = sys.time();
    info.steps = steps;
    info.restarts = restarts;
    info.exitCode = code;
    info.exitStatus = status;
    info.message = message;
    writeFileAtomically(out / "final.csv", finalCsv(sys.particles()));
    if (!pictures.empty())
      render::writeMontage(pictures, pictureTimes, out / "montage.png", 4, 0.5);
    writeFileAtomically(out / "run.json", runJson(info));
    return code;
  };
  const StepObserver observer = [&](const System& s, const StepRecord& rec) {
    ++steps;
    restarts += static_cast<std::size_t>(rec.restarts);
    lastDt = rec.dt;
    progress.update(rec, wall());
    if (gInterrupted) throw Interrupted{};
    if (steps % o.seriesEvery != 0) return; // the observables cost a contact pass
    const Observables obs = observe(s);
    series.append(steps, rec, obs);
    if (obs.largestEps > 0.5 && !warnedEps) {
      warnedEps = true;
      char msg[200];
      std::snprintf(msg, sizeof msg,
                    "warning: largest overlap eps = %.6g exceeds 0.5 at t = %.6g s: particles "
                    "interpenetrate, the contact law is being overwhelmed",
                    obs.largestEps, rec.t);
      std::fprintf(stderr, "\n%s\n", msg);
      log.line(msg, wall());
    }
  };
  try {
    writeFrame();
    for (std::size_t k = 1; sys.time() < b.duration; ++k) {
      const double target = std::min(static_cast<double>(k) * b.outputInterval, b.duration);
      advanceTo(sys, *integ, target, observer);
      writeFrame();
      series.flush();
      char msg[160];
      std::snprintf(msg, sizeof msg, "frame %zu: t = %.6g s, %zu steps, %zu restarts, dt %.3g s",
                    frames.frames() - 1, sys.time(), steps, restarts, lastDt);
      log.line(msg, wall());
    }
  } catch (const SolverError& e) {
    std::cerr << "\nelectrodem: numerical failure: " << e.what() << "\n";
    log.line(std::string("numerical failure: ") + e.what(), wall());
    return finish(kNumerical, "numerical failure", e.what());
  } catch (const Interrupted&) {
    std::cerr << "\nelectrodem: interrupted at t = " << sys.time() << " s; outputs kept\n";
    log.line("interrupted at t = " + std::to_string(sys.time()) + " s; outputs kept", wall());
    const int sig = gInterrupted;
    return finish(128 + sig, "interrupted", sig == SIGTERM ? "SIGTERM" : "SIGINT");
  }
  const int code = finish(kOk, "success", "");
  std::ostringstream summary;
  summary << b.name << ": t = " << sys.time() << " s, " << steps << " steps, " << restarts
          << " restarts, final dt " << integ->currentDt() << " s, " << frames.frames()
          << " frames, wall " << info.wallSeconds << " s -> " << out.string();
  std::cout << summary.str() << "\n";
  log.line(summary.str(), wall());
  return code;
}

} // namespace

int main(int argc, char** argv) {
  CLI::App app{"electrodem: discrete element simulation of electrically driven deposition of "
               "ionized polydisperse powders (Zohdi, J. Comput. Phys. 340, 2017)"};
  app.set_version_flag("--version", std::string("electrodem ") + ELECTRODEM_VERSION);
  app.require_subcommand(1);
  RunOptions o;
  CLI::App* runCmd = app.add_subcommand("run", "run a scenario");
  runCmd->add_option("scenario", o.scenario, "scenario file (TOML)")->required();
  runCmd->add_option("--out", o.out, "output folder (default out/<scenario name>)");
  runCmd->add_option("--set", o.overrides,
                     "override a key, checked like the file: --set integrator.tol=1e-6");
  runCmd->add_flag("-q,--quiet", o.quiet, "no progress line");
  runCmd
      ->add_option("--series-every", o.seriesEvery,
                   "write a timeseries.csv row (and check the overlap) every N-th step only; "
                   "observables cost a contact pass per step (default 1: every step)")
      ->check(CLI::Validator(
          [](std::string& v) {
            const bool digits = !v.empty() && v.size() < 19 &&
                                v.find_first_not_of("0123456789") == std::string::npos;
            return digits && std::stoull(v) >= 1 ? std::string()
                                                 : "got " + v + "; accepted: an integer >= 1";
          },
          "INT>=1"));
  runCmd->add_option("--log", o.log,
                     "also write a plain-text log (a line per frame, warnings, summary) to FILE");
  CLI::App* checkCmd = app.add_subcommand("check", "validate a scenario without running it");
  checkCmd->add_option("scenario", o.scenario, "scenario file (TOML)")->required();
  checkCmd->add_option("--set", o.overrides, "override a key (repeatable)");
  app.footer(
      "Examples:\n"
      "  electrodem run scenarios/example4_field_ionization.toml\n"
      "  electrodem run scenarios/quickstart.toml --set scenario.duration=0.05\n"
      "  electrodem check scenarios/example3_ionization.toml\n"
      "Exit codes: 0 success, 2 bad input, 3 numerical failure, 130 (SIGINT) or 143 (SIGTERM)\n"
      "interrupted (outputs so far are kept).\n"
      "Scenario keys: docs/scenario.md.");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kOk : kBadInput;
  }
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  try {
    return checkCmd->parsed() ? check(o) : run(o);
  } catch (const InvalidArgument& e) { // ScenarioError and bad parameters: nothing ran
    std::cerr << "electrodem: " << e.what() << "\n";
    return kBadInput;
  } catch (const std::exception& e) {
    std::cerr << "electrodem: " << e.what() << "\n";
    return kNumerical;
  }
}
