// Micro-benchmarks of the core's hot paths (kept apart from the tests; see BENCHMARKS.md).
// The configuration resembles the paper's Example 4: 95% binder (R = 0.05) and 5%
// functionalizing (R = 0.2) particles on a jittered lattice, slightly compressed so that
// contacts exist, with the near field on.
#include "electrodem/integrate/implicit_staggered.hpp"
#include "electrodem/integrate/velocity_verlet.hpp"
#include "electrodem/sim/system.hpp"

#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

using namespace electrodem;

namespace {

System makeSystem(std::size_t n, double nearFieldCutoff, NeighborMethod method) {
  SpeciesTable sp;
  Species binder;
  binder.name = "binder";
  Species functional;
  functional.name = "functionalizing";
  functional.density = 5000.0;
  sp.add(binder);
  sp.add(functional);
  ParticleStore ps;
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> jitter(-0.005, 0.005);
  // Lattice spacing 0.095 < 2 R = 0.1: neighbouring binder particles overlap slightly.
  const double h = 0.095;
  const auto side = static_cast<std::size_t>(std::ceil(std::cbrt(static_cast<double>(n))));
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t ix = k % side, iy = (k / side) % side, iz = k / (side * side);
    const bool large = k % 20 == 0;
    ParticleSpec p;
    p.position = {ix * h + jitter(rng), iy * h + jitter(rng), iz * h + jitter(rng)};
    p.velocity = {-1.0, 0.0, 0.0};
    p.radius = large ? 0.06 : 0.05; // a size mix that keeps the lattice valid
    p.species = large ? 1 : 0;
    ps.add(p, sp);
  }
  assignCharges(ps, ChargeRule::PerUnitArea, 100.0);
  ForceModel m;
  m.gravity.g = {-9.81, 0, 0};
  m.lorentz.electric = {-100, 0, 0};
  m.nearField.enabled = nearFieldCutoff > 0.0;
  m.nearField.cutoff = nearFieldCutoff;
  return System(std::move(ps), sp, m, NeighborSettings{method, 0.0});
}

void BM_ForceSweep(benchmark::State& state) {
  System sys = makeSystem(static_cast<std::size_t>(state.range(0)), 0.3, NeighborMethod::CellList);
  sys.updateLists();
  for (auto _ : state) {
    Vec3 total;
    for (std::size_t i = 0; i < sys.particles().size(); ++i)
      total += sys.forceOn(i, 2.5e-4, EvalPoint::Trial).force;
    benchmark::DoNotOptimize(total);
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_ForceSweep)->Arg(2000)->Arg(8000)->Unit(benchmark::kMillisecond);

void BM_ListBuild(benchmark::State& state) {
  const auto method = state.range(1) == 0 ? NeighborMethod::CellList : NeighborMethod::BruteForce;
  System sys = makeSystem(static_cast<std::size_t>(state.range(0)), 0.0, method);
  NeighborList list(CutoffRule{1.0, 0.0}, NeighborSettings{method, 0.025});
  for (auto _ : state) {
    list.build(sys.particles());
    benchmark::DoNotOptimize(list.stats().pairs);
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_ListBuild)
    ->Args({2000, 0})
    ->Args({2000, 1})
    ->Args({8000, 0})
    ->Args({8000, 1})
    ->Unit(benchmark::kMillisecond);

void BM_ImplicitStep(benchmark::State& state) {
  System sys = makeSystem(static_cast<std::size_t>(state.range(0)), 0.3, NeighborMethod::CellList);
  ImplicitParams p;
  p.control.dtInitial = 1e-5;
  p.control.dtMax = 1e-5; // fixed step: the benchmark measures sweeps, not the controller
  ImplicitStaggered integ(p);
  int sweeps = 0;
  for (auto _ : state) sweeps += integ.step(sys, sys.time() + 1.0).sweeps;
  state.counters["sweeps/step"] = benchmark::Counter(sweeps, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_ImplicitStep)->Arg(2000)->Unit(benchmark::kMillisecond);

void BM_VerletStep(benchmark::State& state) {
  System sys = makeSystem(static_cast<std::size_t>(state.range(0)), 0.3, NeighborMethod::CellList);
  VelocityVerlet integ(1e-5);
  for (auto _ : state) integ.step(sys, sys.time() + 1.0);
}
BENCHMARK(BM_VerletStep)->Arg(2000)->Unit(benchmark::kMillisecond);

} // namespace

BENCHMARK_MAIN();
