// Micro-benchmarks of the core's hot paths (kept apart from the tests; see BENCHMARKS.md).
// The configuration resembles the paper's Example 4: 95% binder (R = 0.05) and 5%
// functionalizing (R = 0.2) particles on a jittered lattice, slightly compressed so that
// contacts exist, with the near field on.
#include "electrodem/integrate/implicit_staggered.hpp"
#include "electrodem/integrate/velocity_verlet.hpp"
#include "electrodem/system/system.hpp"

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <random>

#include <unistd.h>

using namespace electrodem;

namespace {

System makeSystem(std::size_t n, double nearFieldCutoff, NeighborMethod method,
                  PairEvaluation contactPairs = PairEvaluation::Half,
                  PairEvaluation nearFieldPairs = PairEvaluation::Half) {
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
  m.nearField.taper = 0.0; // sharp, as these benchmarks always measured
  m.contactPairs = contactPairs;
  m.nearFieldPairs = nearFieldPairs;
  return System(std::move(ps), sp, m, NeighborSettings{.method = method, .skin = 0.0});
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

// One all-particle evaluation (System::computeForces; the lists are current), pairs once or
// twice. Second argument: 0 contacts full, 1 contacts half (no near field); 2 near
// field full, 3 near field half (cut-off 0.3 m, about 120 neighbours; contacts half).
void BM_ComputeForces(benchmark::State& state) {
  const auto mode = state.range(1);
  const auto pairs = [](bool half) { return half ? PairEvaluation::Half : PairEvaluation::Full; };
  System sys = makeSystem(static_cast<std::size_t>(state.range(0)), mode < 2 ? 0.0 : 0.3,
                          NeighborMethod::CellList, pairs(mode != 0), pairs(mode == 3));
  std::vector<Vec3> f, m;
  sys.computeForces(2.5e-4, EvalPoint::Trial, f, m); // lists, mirrors and buffers built
  for (auto _ : state) {
    sys.computeForces(2.5e-4, EvalPoint::Trial, f, m);
    benchmark::DoNotOptimize(f.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_ComputeForces)->ArgsProduct({{20000}, {0, 1, 2, 3}})->Unit(benchmark::kMillisecond);

void BM_ListBuild(benchmark::State& state) {
  const auto method = state.range(1) == 0 ? NeighborMethod::CellList : NeighborMethod::BruteForce;
  System sys = makeSystem(static_cast<std::size_t>(state.range(0)), 0.0, method);
  NeighborList list(CutoffRule{.radiusFactor = 1.0, .fixed = 0.0},
                    NeighborSettings{.method = method, .skin = 0.025});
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
    ->Args({32000, 0})
    ->Args({256000, 0})
    ->Unit(benchmark::kMillisecond);

void BM_ImplicitStep(benchmark::State& state) {
  System sys = makeSystem(static_cast<std::size_t>(state.range(0)), 0.3, NeighborMethod::CellList);
  ImplicitParams p;
  p.ordering = state.range(1) == 0 ? SweepOrdering::GaussSeidel : SweepOrdering::Jacobi;
  p.control.dtInitial = 1e-5;
  p.control.dtMax = 1e-5; // fixed step: the benchmark measures sweeps, not the controller
  ImplicitStaggered integ(p);
  int sweeps = 0;
  for (auto _ : state) sweeps += integ.step(sys, sys.time() + 1.0).sweeps;
  state.counters["sweeps/step"] = benchmark::Counter(sweeps, benchmark::Counter::kAvgIterations);
  // Per sweep and particle: each step is K sweeps plus one start-of-step force evaluation.
  state.counters["ns/particle/sweep"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * state.range(0) * 1e-9 *
          (static_cast<double>(sweeps) / static_cast<double>(state.iterations()) + 1.0),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
// Second argument: 0 Gauss-Seidel (sequential), 1 Jacobi (threads).
BENCHMARK(BM_ImplicitStep)->ArgsProduct({{2000, 32000}, {0, 1}})->Unit(benchmark::kMillisecond);

/// Resident memory of this process [bytes] (Linux /proc/self/statm).
double residentBytes() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (!f) return 0.0;
  long pages = 0, resident = 0;
  const int got = std::fscanf(f, "%ld %ld", &pages, &resident);
  std::fclose(f);
  return got == 2 ? static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE))
                  : 0.0;
}

// Scaling: explicit steps with the cut-off near field, N = 2k ... 1M; memory per
// particle as resident memory growth over the interaction lists' share.
void BM_VerletStep(benchmark::State& state) {
  const double before = residentBytes();
  System sys = makeSystem(static_cast<std::size_t>(state.range(0)), 0.3, NeighborMethod::CellList);
  VelocityVerlet integ(1e-5);
  integ.step(sys, sys.time() + 1.0); // lists built, forces cached
  for (auto _ : state) integ.step(sys, sys.time() + 1.0);
  const double n = static_cast<double>(state.range(0));
  const double listBytes = 4.0 * static_cast<double>(sys.interactions().contacts().stats().pairs +
                                                     sys.interactions().nearField().stats().pairs);
  state.counters["particle_steps/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * n, benchmark::Counter::kIsRate);
  state.counters["bytes/particle"] = (residentBytes() - before - listBytes) / n;
  state.counters["list_bytes/particle"] = listBytes / n;
}
BENCHMARK(BM_VerletStep)
    ->RangeMultiplier(4)
    ->Range(2000, 512000)
    ->Arg(1000000)
    ->Unit(benchmark::kMillisecond);

// The settled dense bed (as bench/lammps/lmp_tools.py bed): N = 4 k^3 binder spheres
// on an FCC lattice, neighbours overlapping by 1e-5 of a diameter, on a wall under gravity in
// a y-z periodic box, Hertz with Tsuji damping and Mindlin friction (the LAMMPS workload's
// laws), velocity Verlet at 1e-5 s: every particle in contact. The per-particle cost should
// stay flat from 2k to 1M (the scaling target in BENCHMARKS.md).
System denseBed(int k) {
  SpeciesTable sp;
  Species binder;
  binder.youngs = 5e10;
  binder.poisson = 0.3;
  binder.restitution = 0.5;
  binder.muS = binder.muD = 0.4;
  sp.add(binder);
  const double r = 0.05, a = 2.0 * std::sqrt(2.0) * r * (1.0 - 1e-5), width = k * a;
  const double basis[4][3] = {{0, 0, 0}, {0, 0.5, 0.5}, {0.5, 0, 0.5}, {0.5, 0.5, 0}};
  ParticleStore ps;
  ps.reserve(4 * static_cast<std::size_t>(k) * k * k);
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j)
      for (int l = 0; l < k; ++l)
        for (const auto& b : basis) {
          ParticleSpec p;
          p.radius = r;
          p.position = {-2.0 + r * (1.0 - 1e-5) + (i + b[0]) * a,
                        -0.5 * width + (j + b[1] + 0.25) * a, -0.5 * width + (l + b[2] + 0.25) * a};
          ps.add(p, sp);
        }
  ForceModel m;
  m.normal = HertzLaw{};
  m.dissipation = DissipationLaw{DissipationMode::Tsuji};
  m.friction = MindlinFriction{};
  m.bond.enabled = false;
  m.thermal.enabled = false;
  m.drag.model = DragModel::None;
  m.gravity.g = {-9.81, 0, 0};
  m.walls.push_back(Wall{.plane = Plane{.point = {-2.0, 0, 0}, .normal = {1, 0, 0}},
                         .species = 0,
                         .temperature = 300.0});
  NeighborSettings st;
  st.skin = 0.05;
  st.periodic.axes = {false, true, true};
  st.periodic.lo = {-3.0, -0.5 * width, -0.5 * width};
  st.periodic.hi = {1000.0, 0.5 * width, 0.5 * width};
  return System(std::move(ps), sp, m, st);
}

void BM_DenseBedStep(benchmark::State& state) {
  System sys = denseBed(static_cast<int>(state.range(0)));
  VelocityVerlet integ(1e-5);
  for (int w = 0; w < 5; ++w) integ.step(sys, sys.time() + 1.0); // lists, forces, history
  for (auto _ : state) integ.step(sys, sys.time() + 1.0);
  const double n = static_cast<double>(sys.particles().size());
  state.counters["N"] = n;
  state.counters["ns/particle_step"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * n * 1e-9,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["contacts/particle"] = static_cast<double>(sys.history().pairCount()) * 2.0 / n;
}
// k = 8, 20, 40, 63: N = 2048, 32000, 256000, 1000188.
BENCHMARK(BM_DenseBedStep)->Arg(8)->Arg(20)->Arg(40)->Arg(63)->Unit(benchmark::kMillisecond);

} // namespace

BENCHMARK_MAIN();
