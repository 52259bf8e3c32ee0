// The contact kernel compiled for the chosen laws (ContactLaws: normal law, friction law,
// dissipation mode, rolling law, bonds) against the reference kernel of runtime-chosen laws
// with the complete geometry and input (support/contact_reference.hpp): the same bits on
// every law combination the variants and kDissipationModes offer, for pair and wall contacts,
// at the Start and Trial points, with and without history and bonds. Then the whole force
// evaluation of a small packing with a wall: ForceField::forcesOnAll equals forceOn per
// particle, and forceOn equals the reference summed in forceOn's order.
#include "electrodem/force/contact_kernel.hpp"
#include "electrodem/integrate/velocity_verlet.hpp"
#include "electrodem/system/system.hpp"
#include "support/contact_reference.hpp"
#include "support/evaluation_paths.hpp"
#include "support/random.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <string>
#include <utility>
#include <variant>
#include <vector>

using namespace electrodem;
using electrodem::test_support::contactForceReference;

namespace {

/// Every alternative of a law variant, default-constructed (the scenario defaults).
template <class Variant>
std::vector<Variant> everyAlternative() {
  return []<std::size_t... I>(std::index_sequence<I...>) {
    return std::vector<Variant>{Variant{std::in_place_index<I>}...};
  }
  (std::make_index_sequence<std::variant_size_v<Variant>>{});
}

/// One combination of laws, as a model holds it.
struct Combination {
  NormalLaw normal;
  FrictionLaw friction;
  DissipationMode mode;
  RollingLaw rolling;
  bool bonds;
  std::string name() const {
    return "normal " + std::to_string(normal.index()) + " friction " +
           std::to_string(friction.index()) + " dissipation " +
           std::to_string(static_cast<int>(mode)) + " rolling " + std::to_string(rolling.index()) +
           " bonds " + std::to_string(bonds);
  }
};

/// Every combination the variants and modes offer: a law added to a variant is covered.
std::vector<Combination> everyCombination() {
  std::vector<Combination> out;
  for (const NormalLaw& normal : everyAlternative<NormalLaw>())
    for (const FrictionLaw& friction : everyAlternative<FrictionLaw>())
      for (const DissipationMode mode : kDissipationModes)
        for (const RollingLaw& rolling : everyAlternative<RollingLaw>())
          for (const bool bonds : {false, true})
            out.push_back({normal, friction, mode, rolling, bonds});
  return out;
}

bool sameBits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}
bool sameBits(const Vec3& a, const Vec3& b) {
  return sameBits(a.x, b.x) && sameBits(a.y, b.y) && sameBits(a.z, b.z);
}

void expectSameBits(const ContactOutput& a, const ContactOutput& b, const std::string& what) {
  EXPECT_TRUE(sameBits(a.force, b.force)) << what << ": force";
  EXPECT_TRUE(sameBits(a.momentI, b.momentI)) << what << ": moment on i";
  EXPECT_TRUE(sameBits(a.momentJ, b.momentJ)) << what << ": moment on j";
  EXPECT_TRUE(sameBits(a.spring, b.spring)) << what << ": spring";
  EXPECT_TRUE(sameBits(a.normalRepulsion, b.normalRepulsion)) << what << ": |F^n|";
}

/// Pair parameters with every law's coefficients set (rolling friction included).
PairParams pairParams() {
  return PairParams{.pp = 2.0,
                    .damping = 1e5,
                    .kf = 1e7,
                    .muS = 0.4,
                    .muD = 0.3,
                    .knb = 1e6,
                    .pb = 2.0,
                    .ktb = 1e3,
                    .kt = 1e5,
                    .youngsStar = 1e7,
                    .shearStar = 4e6,
                    .restitution = 0.5,
                    .muR = 0.2,
                    .tsujiAlpha = tsujiAlpha(0.5)};
}

/// The input a force field passes for these laws: rStar and mEff only where a law reads them
/// (NaN elsewhere, so that a law reading one it does not declare shows in the result).
template <class Laws>
ContactInput inputFor(ContactInput in) {
  if constexpr (!Laws::kReadsEffectiveRadius) in.rStar = std::nan("");
  if constexpr (!Laws::kReadsEffectiveMass) in.mEff = std::nan("");
  return in;
}

/// A contact to evaluate: positions and radii (a wall when wall), kinematics, history.
struct Sample {
  Vec3 ri, rj;
  double Ri = 0.0, Rj = 0.0;
  ContactInput in;
};

/// Random overlapping pairs, from shallow to one sphere's centre past the contact plane (the
/// A.1 clamps), moving and spinning at random.
std::vector<Sample> pairSamples() {
  test_support::Rng rng{7};
  std::vector<Sample> out;
  for (int k = 0; k < 24; ++k) {
    Sample c;
    c.Ri = rng.uniform(0.02, 0.1);
    c.Rj = rng.uniform(0.02, 0.1);
    Vec3 dir = rng.inBox(1.0);
    dir /= norm(dir);
    // Up to 1.3 R_small deep: past the smaller centre for the deepest ones.
    const double d = c.Ri + c.Rj - rng.uniform(0.0, 1.3) * std::min(c.Ri, c.Rj);
    c.ri = rng.inBox(1.0);
    c.rj = c.ri + d * dir;
    c.in = {.vi = rng.inBox(1.0),
            .wi = rng.inBox(20.0),
            .vj = rng.inBox(1.0),
            .wj = rng.inBox(20.0),
            .kp = 1e7,
            .rStar = c.Ri * c.Rj / (c.Ri + c.Rj),
            .dt = 1e-4,
            .mEff = rng.uniform(0.1, 2.0),
            .ri = c.Ri,
            .rj = c.Rj,
            .wall = false};
    out.push_back(c);
  }
  return out;
}

/// Spheres on the plane z = 0 (normal +z), from shallow to the centre behind the plane.
std::vector<Sample> wallSamples() {
  test_support::Rng rng{11};
  std::vector<Sample> out;
  for (int k = 0; k < 12; ++k) {
    Sample c;
    c.Ri = rng.uniform(0.02, 0.1);
    c.ri = {rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), c.Ri * rng.uniform(-0.3, 1.0)};
    c.in = {.vi = rng.inBox(1.0),
            .wi = rng.inBox(20.0),
            .vj = {},
            .wj = {},
            .kp = 1e7,
            .rStar = c.Ri,
            .dt = 1e-4,
            .mEff = rng.uniform(0.1, 2.0),
            .ri = c.Ri,
            .rj = 0.0,
            .wall = true};
    out.push_back(c);
  }
  return out;
}

/// The histories a contact may have: none, a spring, a spring and a bond (this one only when
/// the kernel is compiled with bonds: without, no entry is bonded, PairHistory::mayHoldBonds).
std::vector<const ContactHistory*> histories(bool bonds) {
  static const ContactHistory spring{.bonded = false, .spring = {2e-4, -1e-4, 3e-4}};
  static const ContactHistory bonded{.bonded = true, .spring = {-1e-4, 2e-4, 1e-4}};
  static const ContactHistory fresh{};
  if (bonds) return {nullptr, &fresh, &spring, &bonded};
  return {nullptr, &fresh, &spring};
}

} // namespace

// The compiled kernel on its own: pairs through the laws' own pair geometry, walls through
// planeGeometry, against the reference with the complete geometry and input.
TEST(CompiledKernel, EqualsTheReferenceBitForBitOnEveryLawCombination) {
  const PairParams p = pairParams();
  const BondLaw bond;
  const std::vector<Sample> pairs = pairSamples(), walls = wallSamples();
  const Plane plane{.point = {0, 0, 0}, .normal = {0, 0, 1}};
  std::size_t combinations = 0, compared = 0;
  for (const Combination& c : everyCombination()) {
    const DissipationLaw dissipation{c.mode};
    const ContactLawSet set{.normal = c.normal,
                            .friction = c.friction,
                            .dissipation = dissipation,
                            .rolling = c.rolling,
                            .bond = bond};
    visitContactLaws(set, c.bonds, [&](const auto& laws) {
      using Laws = std::decay_t<decltype(laws)>;
      ++combinations;
      for (const EvalPoint at : {EvalPoint::Start, EvalPoint::Trial})
        for (const ContactHistory* h : histories(c.bonds)) {
          for (std::size_t k = 0; k < pairs.size(); ++k) {
            Sample s = pairs[k];
            s.in.at = at;
            const ContactGeometry full = pairGeometry(s.ri, s.Ri, s.rj, s.Rj);
            const ContactGeometry g = Laws::pairGeometry(s.ri, s.Ri, s.rj, s.Rj);
            ASSERT_TRUE(full.touching && g.touching);
            const ContactOutput want = std::visit(
                [&](const auto& normal, const auto& friction) {
                  return contactForceReference(normal, friction, dissipation, bond, full, p, h,
                                               s.in, c.rolling);
                },
                c.normal, c.friction);
            expectSameBits(contactForce(laws, g, p, h, inputFor<Laws>(s.in)), want,
                           c.name() + " pair " + std::to_string(k));
            ++compared;
          }
          for (std::size_t k = 0; k < walls.size(); ++k) {
            Sample s = walls[k];
            s.in.at = at;
            const ContactGeometry g = planeGeometry(s.ri, s.Ri, plane);
            ASSERT_TRUE(g.touching);
            const ContactOutput want = std::visit(
                [&](const auto& normal, const auto& friction) {
                  return contactForceReference(normal, friction, dissipation, bond, g, p, h, s.in,
                                               c.rolling);
                },
                c.normal, c.friction);
            expectSameBits(contactForce(laws, g, p, h, s.in), want,
                           c.name() + " wall " + std::to_string(k));
            ++compared;
          }
        }
    });
    if (HasFailure()) return; // one combination's messages are enough
  }
  EXPECT_EQ(combinations, std::variant_size_v<NormalLaw> * std::variant_size_v<FrictionLaw> *
                              std::size(kDissipationModes) * std::variant_size_v<RollingLaw> * 2);
  EXPECT_GT(compared, 0u);
}

// The laws chosen at runtime (contactForce of the law values, as tests and benchmarks call
// it) reach the compiled kernel with bonds on: the reference's bits, bonded or not.
TEST(CompiledKernel, RuntimeChoiceEqualsTheReference) {
  const PairParams p = pairParams();
  const BondLaw bond;
  const Sample s = pairSamples()[3];
  const ContactGeometry g = pairGeometry(s.ri, s.Ri, s.rj, s.Rj);
  for (const Combination& c : everyCombination()) {
    if (!c.bonds) continue;
    const DissipationLaw dissipation{c.mode};
    for (const ContactHistory* h : histories(true))
      std::visit(
          [&](const auto& normal, const auto& friction) {
            expectSameBits(
                contactForce(normal, friction, dissipation, bond, g, p, h, s.in, c.rolling),
                contactForceReference(normal, friction, dissipation, bond, g, p, h, s.in,
                                      c.rolling),
                c.name());
          },
          c.normal, c.friction);
  }
}

// The geometry without the area or the lever arms: the other fields are the same bits, the
// parts left out stay 0.
TEST(CompiledKernel, PairGeometryLeavesOutOnlyWhatItIsToldTo) {
  for (const Sample& s : pairSamples()) {
    const ContactGeometry full = pairGeometry(s.ri, s.Ri, s.rj, s.Rj);
    const ContactGeometry parts[] = {pairGeometryOf<false, false>(s.ri, s.Ri, s.rj, s.Rj),
                                     pairGeometryOf<true, false>(s.ri, s.Ri, s.rj, s.Rj),
                                     pairGeometryOf<false, true>(s.ri, s.Ri, s.rj, s.Rj)};
    for (int k = 0; k < 3; ++k) {
      const ContactGeometry& g = parts[k];
      const bool area = k == 1, levers = k == 2;
      EXPECT_TRUE(sameBits(g.n, full.n));
      EXPECT_TRUE(sameBits(g.d, full.d));
      EXPECT_TRUE(sameBits(g.delta, full.delta));
      EXPECT_TRUE(sameBits(g.eps, full.eps));
      EXPECT_EQ(g.touching, full.touching);
      EXPECT_TRUE(sameBits(g.area, area ? full.area : 0.0)) << k;
      EXPECT_TRUE(sameBits(g.li, levers ? full.li : 0.0)) << k;
      EXPECT_TRUE(sameBits(g.lj, levers ? full.lj : 0.0)) << k;
    }
  }
}

namespace {

/// 60 particles of two species in a box small enough that most overlap, on a wall, with the
/// laws of c (bonds: bonding on, eps_crit low enough that the deeper overlaps bond).
System packing(const Combination& c) {
  SpeciesTable sp;
  Species a;
  a.kp0 = 1e5;
  a.youngs = 1e6;
  a.muR = 0.2;
  Species b = a;
  b.density = 5000.0;
  b.kp0 = 2e5;
  b.restitution = 0.7;
  sp.add(a);
  sp.add(b);
  ForceModel m;
  m.normal = c.normal;
  m.friction = c.friction;
  m.dissipation.mode = c.mode;
  m.rolling = c.rolling;
  m.bond.enabled = c.bonds;
  m.bond.epsCrit = 0.02;
  m.drag.model = DragModel::None;
  m.gravity.g = {-9.81, 0, 0};
  m.walls.push_back(Wall{.plane = Plane{.point = {-0.15, 0, 0}, .normal = {1, 0, 0}},
                         .species = 1,
                         .temperature = 300.0});
  return System(test_support::denseCloud(sp, 60, 0.16, 5), sp, m, NeighborSettings{.skin = 0.01});
}

/// One contact of a particle i, by the reference kernel.
struct ReferenceContact {
  bool wall = false;
  bool iIsLower = true; ///< a pair evaluated from i (i < j); else from j, to negate
  std::uint64_t key = 0;
  double eps = 0.0;
  ContactOutput c;
};

/// Calls f(ReferenceContact) for each contact of i, in forceOn's order (the contacts in list
/// order, each pair in canonical order, then the walls), with the history h.
template <class F>
void forEachReferenceContact(const System& sys, const PairHistory& h, std::size_t i, double dt,
                             EvalPoint at, F&& f) {
  const ParticleStore& s = sys.particles();
  const ForceField& ff = sys.forceField();
  const ForceModel& m = ff.model();
  auto contact = [&](const ContactGeometry& g, const PairParams& p, const ContactHistory* hist,
                     const ContactInput& in) {
    return std::visit(
        [&](const auto& normal, const auto& friction) {
          return contactForceReference(normal, friction, m.dissipation, m.bond, g, p, hist, in,
                                       m.rolling);
        },
        m.normal, m.friction);
  };
  for (const std::uint32_t j : sys.interactions().contacts().neighbors(i)) {
    const std::size_t a = std::min<std::size_t>(i, j), b = std::max<std::size_t>(i, j);
    const ContactGeometry g = pairGeometry(s.position(a), s.radius(a), s.position(b), s.radius(b));
    if (!g.touching) continue;
    const double ra = s.radius(a), rb = s.radius(b);
    const ContactInput in{.vi = s.velocity(a),
                          .wi = s.angularVelocity(a),
                          .vj = s.velocity(b),
                          .wj = s.angularVelocity(b),
                          .kp = 0.5 * (ff.particleStiffness(a) + ff.particleStiffness(b)),
                          .rStar = ra * rb / (ra + rb),
                          .dt = dt,
                          .at = at,
                          .mEff = s.mass(a) * s.mass(b) / (s.mass(a) + s.mass(b)),
                          .ri = ra,
                          .rj = rb};
    f(ReferenceContact{.wall = false,
                       .iIsLower = a == i,
                       .key = PairHistory::pairKey(a, b),
                       .eps = g.eps,
                       .c = contact(g, ff.species().pair(s.species(a), s.species(b)),
                                    h.empty() ? nullptr : h.findPair(a, b), in)});
  }
  for (std::size_t w = 0; w < m.walls.size(); ++w)
    forEachWallContact(s.position(i), s.radius(i), m.walls[w], [&](const WallContact& wc) {
      const ContactInput in{.vi = s.velocity(i),
                            .wi = s.angularVelocity(i),
                            .vj = {},
                            .wj = {},
                            .kp = 0.5 * (ff.particleStiffness(i) + ff.wallStiffness(w)),
                            .rStar = s.radius(i),
                            .dt = dt,
                            .at = at,
                            .mEff = s.mass(i),
                            .ri = s.radius(i),
                            .wall = true};
      f(ReferenceContact{.wall = true,
                         .iIsLower = true,
                         .key = PairHistory::wallKey(i, w, wc.feature),
                         .eps = wc.g.eps,
                         .c = contact(wc.g, ff.species().pair(s.species(i), m.walls[w].species),
                                      h.empty() ? nullptr : h.findWall(i, w, wc.feature), in)});
    });
}

/// The force and moment on i as forceOn adds them, every contact by the reference.
ParticleForce referenceForceOn(const System& sys, std::size_t i, double dt, EvalPoint at) {
  ParticleForce out;
  out.force = sys.forceField().model().gravity.force(sys.particles().mass(i)); // the body force
  forEachReferenceContact(sys, sys.history(), i, dt, at, [&](const ReferenceContact& r) {
    if (r.iIsLower) {
      out.force += r.c.force;
      out.moment += r.c.momentI;
    } else {
      out.force -= r.c.force;
      out.moment += r.c.momentJ;
    }
  });
  return out;
}

/// After commitHistory(dt) from the history `before`: every contact's entry holds the spring
/// the reference computes at the Trial point from its entry before (springs laws only) and
/// the bond made or kept (§12.4).
void expectCommitEqualsTheReference(const System& sys, const PairHistory& before, double dt) {
  const ForceModel& m = sys.forceField().model();
  const bool springs = std::visit(
      [](const auto& friction) { return std::decay_t<decltype(friction)>::kNeedsHistory; },
      m.friction);
  for (std::size_t i = 0; i < sys.particles().size(); ++i)
    forEachReferenceContact(sys, before, i, dt, EvalPoint::Trial, [&](const ReferenceContact& r) {
      if (!r.iIsLower) return; // each pair once
      const ContactHistory* old = before.find(r.wall, r.key);
      const bool bondNow = m.bond.activates(r.eps) || (old && old->bonded);
      const ContactHistory* now = sys.history().find(r.wall, r.key);
      if (!springs && !bondNow) return;
      ASSERT_NE(now, nullptr) << "contact " << r.key;
      EXPECT_EQ(now->bonded, bondNow) << "contact " << r.key;
      if (springs) {
        EXPECT_TRUE(sameBits(now->spring, r.c.spring)) << "spring " << r.key;
      }
    });
}

} // namespace

// The whole evaluation for every combination, after a few steps (springs and, with bonding
// on, bonds in the history): all at once (the half list) equals forceOn per particle, and
// forceOn equals the reference kernel summed in its order, at the Start and Trial points;
// the commit of the history stores the reference's springs.
TEST(CompiledKernel, ForceEvaluationEqualsTheReferenceOnEveryLawCombination) {
  const double dt = 1e-5;
  std::size_t bonded = 0;
  for (const Combination& c : everyCombination()) {
    SCOPED_TRACE(c.name());
    System sys = packing(c);
    VelocityVerlet vv(dt);
    for (int k = 0; k < 2; ++k) vv.step(sys, 1.0);
    sys.updateLists();
    ASSERT_EQ(sys.history().bondCount() > 0, c.bonds); // both kernels are exercised
    ASSERT_EQ(sys.history().mayHoldBonds(), c.bonds);
    bonded += sys.history().bondCount();
    const test_support::Forces all = test_support::allAtOnce(sys, dt);
    const std::size_t n = sys.particles().size();
    for (const EvalPoint at : {EvalPoint::Start, EvalPoint::Trial})
      for (std::size_t i = 0; i < n; ++i) {
        const ParticleForce got = sys.forceOn(i, dt, at);
        const ParticleForce want = referenceForceOn(sys, i, dt, at);
        ASSERT_TRUE(sameBits(got.force, want.force)) << "force on " << i;
        ASSERT_TRUE(sameBits(got.moment, want.moment)) << "moment on " << i;
        if (at == EvalPoint::Trial) {
          ASSERT_TRUE(sameBits(all.f[i], got.force)) << "all at once: force on " << i;
          ASSERT_TRUE(sameBits(all.m[i], got.moment)) << "all at once: moment on " << i;
        }
      }
    const PairHistory before = sys.history();
    sys.commitHistory(dt);
    expectCommitEqualsTheReference(sys, before, dt);
    if (HasFailure()) return;
  }
  EXPECT_GT(bonded, 0u);
}

// A history with no bonded entry runs the kernel without bonds; one that may hold a bond (a
// bond stored, an entry handed out to change) runs it with them, until it is cleared or
// rechecked.
TEST(CompiledKernel, HistoryTellsWhetherItMayHoldBonds) {
  PairHistory h;
  EXPECT_FALSE(h.mayHoldBonds());
  h.store(false, PairHistory::pairKey(0, 1), ContactHistory{.spring = {1, 0, 0}});
  EXPECT_FALSE(h.mayHoldBonds());
  h.store(true, PairHistory::wallKey(0, 0), ContactHistory{.bonded = true, .spring = {}});
  EXPECT_TRUE(h.mayHoldBonds());
  h.recheckBonds();
  EXPECT_TRUE(h.mayHoldBonds());
  h.store(true, PairHistory::wallKey(0, 0), ContactHistory{});
  h.recheckBonds();
  EXPECT_FALSE(h.mayHoldBonds());
  h.pair(1, 2).spring = {0, 1, 0};
  EXPECT_TRUE(h.mayHoldBonds());
  h.clear();
  EXPECT_FALSE(h.mayHoldBonds());
}
