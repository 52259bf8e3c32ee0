// Near-field sum over all pairs: direct O(N^2) against the Barnes-Hut tree, with
// the tree's relative RMS force error against the direct sum as a counter.
#include "electrodem/system/system.hpp"

#include "column.hpp"

#include <benchmark/benchmark.h>

#include <cmath>
#include <limits>
#include <map>

using namespace electrodem;

namespace {

/// n particles (5% large) scattered in a column at the density of the paper's examples (2000
/// in radius 1, length 8), the column scaled with n; near-field forces only.
System columnSystem(std::size_t n, NearFieldSum sum, double theta) {
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore ps = bench::columnParticles(n, sp, [](double) { return 0.0; });
  ForceModel m;
  m.contacts = false;
  m.drag.model = DragModel::None;
  m.nearField.enabled = true;
  m.nearField.cutoff = std::numeric_limits<double>::infinity(); // the tree sums all pairs
  m.nearField.taper = 0.0;
  m.gravity.g = {};
  m.nearField.sum = sum;
  m.nearField.theta = theta;
  return System(std::move(ps), sp, m);
}

const std::vector<Vec3>& directForces(std::size_t n) {
  static std::map<std::size_t, std::vector<Vec3>> cache;
  auto it = cache.find(n);
  if (it == cache.end()) {
    System sys = columnSystem(n, NearFieldSum::Direct, 0.0);
    std::vector<Vec3> f, m;
    sys.computeForces(1e-4, EvalPoint::Trial, f, m);
    it = cache.emplace(n, std::move(f)).first;
  }
  return it->second;
}

void BM_NearFieldDirect(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  System sys = columnSystem(n, NearFieldSum::Direct, 0.0);
  std::vector<Vec3> f, m;
  for (auto _ : state) {
    sys.computeForces(1e-4, EvalPoint::Trial, f, m);
    benchmark::DoNotOptimize(f.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_NearFieldDirect)->Arg(2000)->Arg(8000)->Arg(32000)->Unit(benchmark::kMillisecond);

void BM_NearFieldTree(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const double theta = static_cast<double>(state.range(1)) / 100.0;
  System sys = columnSystem(n, NearFieldSum::Tree, theta);
  std::vector<Vec3> f, m;
  for (auto _ : state) {
    sys.computeForces(1e-4, EvalPoint::Trial, f, m); // includes the tree build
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
BENCHMARK(BM_NearFieldTree)
    ->ArgsProduct({{2000, 8000, 32000}, {25, 50, 60, 70}})
    ->Unit(benchmark::kMillisecond);

} // namespace
