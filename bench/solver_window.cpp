// Times integrator variants over one window of a scenario: the scenario is run to
// t0 once with its own integrator, the state captured, and each variant restarted from that
// state and run to t1. The window can so lie where the contacts dominate (a deposition's
// late phase) without paying for the free flight before it in every variant.
//
//   electrodem_solver_window SCENARIO T0 T1 [VARIANT ...]
//
// A VARIANT is a ';'-separated list of --set overrides ("integrator.acceleration=anderson;
// integrator.predictor=explicit"); "" is the scenario as written. Every override is checked
// like the command line's. WARMUP in the environment: overrides for the run to t0 only. Prints one
// CSV row per variant: wall time, steps, sweeps, restarts, Anderson fall-backs, final dt, kinetic
// energy, clusters (>= 20) and the largest overlap.
#include "electrodem/integrate/implicit_staggered.hpp"
#include "electrodem/io/scenario.hpp"
#include "electrodem/sim/observables.hpp"
#include "electrodem/sim/run.hpp"
#include "electrodem/sim/snapshot.hpp"
#include "electrodem/system/system.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

using namespace electrodem;

namespace {

std::vector<std::string> splitOverrides(const std::string& variant) {
  std::vector<std::string> out;
  std::size_t at = 0;
  while (at <= variant.size()) {
    const std::size_t end = std::min(variant.find(';', at), variant.size());
    if (end > at) out.push_back(variant.substr(at, end - at));
    at = end + 1;
  }
  return out;
}

System makeSystem(const io::BuiltScenario& b) {
  return System(b.particles, b.species, b.model, b.neighbors);
}

} // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: %s SCENARIO T0 T1 [VARIANT ...]\n", argv[0]);
    return 2;
  }
  try {
    const std::string path = argv[1];
    const double t0 = std::stod(argv[2]), t1 = std::stod(argv[3]);
    std::vector<std::string> variants(argv + 4, argv + argc);
    if (variants.empty()) variants.push_back("");

    // WARMUP (environment): overrides for the run to t0, e.g. a faster solver.
    const char* warmup = std::getenv("WARMUP");
    const io::BuiltScenario base =
        io::build(io::loadScenario(path, splitOverrides(warmup ? warmup : "")));
    System sys = makeSystem(base);
    std::unique_ptr<Integrator> integ = base.makeIntegrator();
    const auto startPrep = std::chrono::steady_clock::now();
    if (t0 > 0.0) advanceTo(sys, *integ, t0);
    const double prepSeconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - startPrep).count();
    const Snapshot snap = capture(sys, *integ);
    std::fprintf(stderr, "reached t0 = %g s in %.2f s\n", t0, prepSeconds);

    std::printf("variant,wall_s,steps,sweeps,restarts,fallbacks,final_dt,ke,clusters_ge20,"
                "largest_eps,contact_builds,near_field_builds\n");
    for (const std::string& variant : variants) {
      const auto overrides = splitOverrides(variant);
      const io::BuiltScenario b = io::build(io::loadScenario(path, overrides));
      System s = makeSystem(b);
      std::unique_ptr<Integrator> in = b.makeIntegrator();
      restore(snap, s, *in);
      long steps = 0, sweeps = 0, restarts = 0;
      const std::size_t builds0 = s.interactions().contacts().stats().builds,
                        nearBuilds0 = s.interactions().nearField().stats().builds;
      const auto start = std::chrono::steady_clock::now();
      advanceTo(s, *in, t1, [&](const System&, const StepRecord& rec) {
        ++steps;
        sweeps += rec.sweeps;
        restarts += rec.restarts;
      });
      const double wall =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const auto* implicit = dynamic_cast<const ImplicitStaggered*>(in.get());
      const Observables o = observe(s);
      std::printf(
          "\"%s\",%.3f,%ld,%ld,%ld,%ld,%.4g,%.6g,%zu,%.4g,%zu,%zu\n", variant.c_str(), wall, steps,
          sweeps, restarts, implicit ? implicit->andersonFallbacks() : 0L, in->currentDt(),
          translationalKineticEnergy(s.particles()) + rotationalKineticEnergy(s.particles()),
          o.clustersAtLeast20, o.largestEps, s.interactions().contacts().stats().builds - builds0,
          s.interactions().nearField().stats().builds - nearBuilds0);
      std::fflush(stdout);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
