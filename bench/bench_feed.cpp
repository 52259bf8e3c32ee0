// The cost of a feed's insertion (docs/printing.md): a Verlet step of N particles
// with K particles inserted before it, against the step without a feed; and the contact
// list's insertion of K appended particles (no rebuild) against a full build.
#include "electrodem/integrate/velocity_verlet.hpp"
#include "electrodem/sim/feed.hpp"
#include "electrodem/sim/run.hpp"
#include "electrodem/system/system.hpp"

#include <benchmark/benchmark.h>

#include <cmath>

using namespace electrodem;

namespace {

constexpr double kRadius = 0.05, kSpacing = 0.12;

/// N resting particles on a square-based lattice without contacts (spacing 0.12 > 2 R),
/// the near field on with a cut-off of 0.3, no gravity.
System restingLattice(std::size_t n) {
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore ps;
  const auto side = static_cast<std::size_t>(std::ceil(std::cbrt(static_cast<double>(n))));
  for (std::size_t k = 0; k < n; ++k)
    ps.add({{kSpacing * static_cast<double>(k % side),
             kSpacing * static_cast<double>((k / side) % side),
             kSpacing * static_cast<double>(k / (side * side))},
            {},
            {},
            kRadius,
            0},
           sp);
  ForceModel m;
  m.gravity.g = {};
  m.nearField.enabled = true;
  m.nearField.cutoff = 0.3;
  return System(std::move(ps), sp, m);
}

/// A fixed nozzle above the lattice's centre emitting K particles per step of dt downwards.
Feed overTheLattice(const System& sys, std::size_t k, double dt) {
  Vec3 top{};
  for (const Vec3& r : sys.particles().positions()) top.z = std::max(top.z, r.z);
  const double side = std::cbrt(static_cast<double>(sys.particles().size())) * kSpacing;
  FeedParams p;
  p.path.origin = {0.5 * side, 0.5 * side, top.z + 1.0};
  p.exitRadius = 0.5 * side;
  p.speed = 1.0;
  p.stop = 1e9;
  p.members = {
      {.species = 0, .radius = kRadius, .countRate = static_cast<double>(k) / dt, .sign = 1}};
  SpeciesTable sp;
  sp.add(Species{});
  return Feed(p, sp);
}

// Arguments: N, K (0: no feed).
void BM_FeedStep(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const auto k = static_cast<std::size_t>(state.range(1));
  const double dt = 1e-5;
  System sys = restingLattice(n);
  VelocityVerlet integ(dt);
  Feed feed = overTheLattice(sys, k, dt);
  integ.step(sys, sys.time() + 1.0); // lists built, forces cached
  const std::size_t builds = sys.interactions().contacts().stats().builds;
  for (auto _ : state) {
    if (k > 0) {
      const FeedBatch b = feed.draw(sys.time(), sys.time() + dt, sys.particles(), {});
      addParticles(sys, integ, b.particles);
    }
    integ.step(sys, sys.time() + 1.0);
  }
  state.counters["builds/step"] =
      benchmark::Counter(static_cast<double>(sys.interactions().contacts().stats().builds - builds),
                         benchmark::Counter::kAvgIterations);
  state.counters["inserted"] = static_cast<double>(feed.state().inserted);
}
BENCHMARK(BM_FeedStep)
    ->ArgsProduct({{8000, 32000}, {0, 10}})
    ->Iterations(60)
    ->Unit(benchmark::kMillisecond);

// Arguments: N, K, 0 = insert the K appended particles (update), 1 = build from scratch.
void BM_ListInsert(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const auto k = static_cast<std::size_t>(state.range(1));
  System sys = restingLattice(n);
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore grown = sys.particles();
  for (std::size_t j = 0; j < k; ++j) // a row above the lattice, touching its top layer's range
    grown.add({{kSpacing * static_cast<double>(j), 0.0, grown.position(n - 1).z + kSpacing},
               {},
               {},
               kRadius,
               0},
              sp);
  NeighborList base(CutoffRule{.radiusFactor = 1.0, .fixed = 0.0}, NeighborSettings{.skin = 0.025});
  base.build(sys.particles());
  for (auto _ : state) {
    state.PauseTiming();
    NeighborList list = base;
    state.ResumeTiming();
    if (state.range(2) == 0)
      list.update(grown);
    else
      list.build(grown);
    benchmark::DoNotOptimize(list.stats().pairs);
  }
}
BENCHMARK(BM_ListInsert)
    ->ArgsProduct({{8000, 32000}, {10}, {0, 1}})
    ->Iterations(30)
    ->Unit(benchmark::kMillisecond);

} // namespace
