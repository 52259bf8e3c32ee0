// Cost of each force law on its own: ns per pair for the contact laws (geometry
// plus every contact term, as one force evaluation does it) and for the near-field law.
#include "electrodem/force/contact_kernel.hpp"
#include "electrodem/force/models/field_map.hpp"
#include "electrodem/force/models/lorentz.hpp"
#include "electrodem/force/models/near_field.hpp"

#include <memory>

#include <benchmark/benchmark.h>

#include <random>
#include <type_traits>
#include <vector>

using namespace electrodem;

namespace {

struct PairSample {
  Vec3 ri, rj, vi, vj, wi, wj;
};

/// 1024 touching pairs of R = 0.05 spheres with random overlaps (eps up to 0.2), velocities and
/// spins: the branches (stick/slip, bonded or not) vary from pair to pair as in a real run.
std::vector<PairSample> samples() {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0), gap(0.08, 0.1);
  std::vector<PairSample> out(1024);
  for (PairSample& p : out) {
    Vec3 n{u(rng), u(rng), u(rng)};
    n = n / norm(n);
    p.ri = {u(rng), u(rng), u(rng)};
    p.rj = p.ri + gap(rng) * n;
    p.vi = {u(rng), u(rng), u(rng)};
    p.vj = {u(rng), u(rng), u(rng)};
    p.wi = {10 * u(rng), 10 * u(rng), 10 * u(rng)};
    p.wj = {10 * u(rng), 10 * u(rng), 10 * u(rng)};
  }
  return out;
}

/// The kernel as a force evaluation runs it: compiled for the laws (ContactLaws, with bonds),
/// the pair geometry with what they read.
template <class Normal, class Friction, DissipationMode Mode>
void BM_ContactLaw(benchmark::State& state, Normal normal, Friction friction,
                   std::integral_constant<DissipationMode, Mode>) {
  const auto laws =
      contactLawsOf(normal, friction, FixedDissipation<Mode>{}, NoRolling{}, FixedBonds<true>{});
  using Laws = std::decay_t<decltype(laws)>;
  const auto pairs = samples();
  SpeciesTable sp;
  sp.add(Species{});
  const PairParams& pp = sp.pair(0, 0);
  ContactHistory bonded;
  bonded.bonded = true;
  std::size_t k = 0;
  for (auto _ : state) {
    const PairSample& p = pairs[k++ & 1023];
    const ContactGeometry g = Laws::pairGeometry(p.ri, 0.05, p.rj, 0.05);
    const ContactInput in{.vi = p.vi,
                          .wi = p.wi,
                          .vj = p.vj,
                          .wj = p.wj,
                          .kp = 1e7,
                          .rStar = 0.025,
                          .dt = 1e-4,
                          .at = EvalPoint::Trial,
                          .mEff = 1.0,
                          .ri = 0.05,
                          .rj = 0.05};
    const ContactOutput c = contactForce(laws, g, pp, (k & 1) ? &bonded : nullptr, in);
    benchmark::DoNotOptimize(c);
  }
  state.SetItemsProcessed(state.iterations());
}
constexpr std::integral_constant<DissipationMode, DissipationMode::ContactPoint> kContactPoint;
BENCHMARK_CAPTURE(BM_ContactLaw, zohdi_stick_slip, ZohdiPowerLaw{}, RegularizedStickSlip{},
                  kContactPoint);
BENCHMARK_CAPTURE(BM_ContactLaw, hertz_cundall_strack, HertzLaw{}, CundallStrack{}, kContactPoint);
BENCHMARK_CAPTURE(BM_ContactLaw, hooke_frictionless, HookeLaw{}, NoFriction{}, kContactPoint);
// The settled bed's laws (BM_DenseBedStep, the LAMMPS workload).
BENCHMARK_CAPTURE(BM_ContactLaw, hertz_tsuji_mindlin, HertzLaw{}, MindlinFriction{},
                  std::integral_constant<DissipationMode, DissipationMode::Tsuji>{});

void BM_NearFieldLaw(benchmark::State& state) {
  const auto pairs = samples();
  NearFieldLaw nf;
  nf.enabled = true;
  nf.cutoff = 0.5;
  nf.taper = 0.1;
  std::size_t k = 0;
  for (auto _ : state) {
    const PairSample& p = pairs[k++ & 1023];
    const Vec3 dr = 4.0 * (p.rj - p.ri); // d in 0.3 ... 0.4: inside the cut-off
    const double d = norm(dr);
    const Vec3 f = (nf.magnitude(d, 1.0, 2.0) * nf.switching(d) / d) * dr;
    benchmark::DoNotOptimize(f);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_NearFieldLaw);

} // namespace

// The external field's law per particle: 0 = the uniform E and B in
// one region (the paper's case, the path of before separate regions), 1 = E and B in separate
// regions, 2 = a 16^3 field map of E added to the uniform part (trilinear interpolation).
void BM_LorentzLaw(benchmark::State& state) {
  const auto pts = samples();
  LorentzLaw law;
  law.electric = {-100.0, 0.0, 0.0};
  law.magnetic = {0.0, 0.0, 0.5};
  const FieldRegion below = FieldRegion::belowX(2.0);
  if (state.range(0) == 1)
    law.setRegions(below, FieldRegion::box({-2.0, -2.0, -2.0}, {2.0, 2.0, 2.0}));
  else
    law.setRegion(below);
  if (state.range(0) == 2) {
    auto map = std::make_shared<FieldMap>();
    map->origin = {-1.5, -1.5, -1.5};
    map->spacing = {0.2, 0.2, 0.2};
    map->dims = {16, 16, 16};
    map->values.resize(16 * 16 * 16);
    for (std::size_t i = 0; i < map->values.size(); ++i)
      map->values[i] = {static_cast<double>(i % 7), static_cast<double>(i % 5), 1.0};
    law.electricMap = map;
  }
  std::size_t k = 0;
  for (auto _ : state) {
    const PairSample& p = pts[k++ & 1023];
    const Vec3 f = law.force(1e-3, p.ri, p.vi);
    benchmark::DoNotOptimize(f);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_LorentzLaw)->Arg(0)->Arg(1)->Arg(2);
