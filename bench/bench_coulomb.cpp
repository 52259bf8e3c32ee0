// Coulomb forces over all charges: the direct sum against the Barnes-Hut tree (with the
// grounded substrate's images), with the tree's relative RMS force error against the direct
// sum as a counter, and the cut-off near-field evaluation at 0.5 m on the same particles (the
// cost the tree is measured against).
#include "electrodem/system/system.hpp"

#include "column.hpp"

#include <benchmark/benchmark.h>

#include <cmath>
#include <map>

using namespace electrodem;

namespace {

enum class Law { Coulomb, NearFieldCutoff };

/// The benchmarks' column (column.hpp) over a grounded plane just below it; charges of one
/// sign in proportion to the surface (1 nC at radius 0.05 m).
System columnSystem(std::size_t n, Law law, CoulombSum sum = CoulombSum::Direct,
                    double theta = 0.0) {
  SpeciesTable sp;
  sp.add(Species{});
  const double scale = bench::columnScale(n);
  ParticleStore ps = bench::columnParticles(
      n, sp, [](double radius) { return 1e-9 * (radius / 0.05) * (radius / 0.05); });
  ForceModel m;
  m.contacts = false;
  m.drag.model = DragModel::None;
  m.gravity.g = {};
  if (law == Law::Coulomb) {
    m.coulomb.enabled = true;
    m.coulomb.sum = sum;
    m.coulomb.theta = theta;
    m.coulomb.groundedPlane =
        GroundedPlane{.point = {-4.0 * scale - 0.25, 0.0, 0.0}, .normal = {1.0, 0.0, 0.0}};
  } else {
    m.nearField.enabled = true;
    m.nearField.cutoff = 0.5; // the examples' calibrated cut-off (docs/calibration.md)
  }
  return System(std::move(ps), sp, m);
}

const std::vector<Vec3>& directForces(std::size_t n) {
  static std::map<std::size_t, std::vector<Vec3>> cache;
  auto it = cache.find(n);
  if (it == cache.end()) {
    System sys = columnSystem(n, Law::Coulomb);
    std::vector<Vec3> f, m;
    sys.computeForces(1e-4, EvalPoint::Trial, f, m);
    it = cache.emplace(n, std::move(f)).first;
  }
  return it->second;
}

void BM_CoulombDirect(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  System sys = columnSystem(n, Law::Coulomb);
  std::vector<Vec3> f, m;
  for (auto _ : state) {
    sys.computeForces(1e-4, EvalPoint::Trial, f, m);
    benchmark::DoNotOptimize(f.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_CoulombDirect)->Arg(8000)->Arg(32000)->Unit(benchmark::kMillisecond);

void BM_CoulombTree(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const double theta = static_cast<double>(state.range(1)) / 100.0;
  System sys = columnSystem(n, Law::Coulomb, CoulombSum::Tree, theta);
  std::vector<Vec3> f, m;
  for (auto _ : state) {
    sys.updateLists(); // the tree is rebuilt with the lists: once per evaluation, as in a run
    sys.computeForces(1e-4, EvalPoint::Trial, f, m);
    benchmark::DoNotOptimize(f.data());
  }
  const auto& exact = directForces(n);
  double num = 0.0, den = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    num += norm2(f[i] - exact[i]);
    den += norm2(exact[i]);
  }
  state.counters["rms_error"] = std::sqrt(num / den);
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_CoulombTree)
    ->ArgsProduct({{8000, 32000}, {20, 30, 35, 45, 60}})
    ->Unit(benchmark::kMillisecond);

void BM_NearFieldCutoffEvaluation(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  System sys = columnSystem(n, Law::NearFieldCutoff);
  std::vector<Vec3> f, m;
  for (auto _ : state) {
    sys.computeForces(1e-4, EvalPoint::Trial, f, m); // the list is kept (nothing moves)
    benchmark::DoNotOptimize(f.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_NearFieldCutoffEvaluation)->Arg(8000)->Arg(32000)->Unit(benchmark::kMillisecond);

} // namespace
