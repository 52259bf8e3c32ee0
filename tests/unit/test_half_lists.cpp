// Half-list force evaluation: System::computeForces evaluates each pair once and
// gathers it for both partners. The contact part must be bitwise forceOn's, for every thread
// count; the half near field must not depend on the thread count, be antisymmetric bit for bit
// and agree with the full SIMD sum to rounding; Verlet runs with half and full contacts must be
// bitwise the same.
#include "electrodem/integrate/velocity_verlet.hpp"
#include "electrodem/neighbor/mirror_entries.hpp"
#include "electrodem/system/system.hpp"
#include "support/evaluation_paths.hpp"
#include "support/random.hpp"

#include <gtest/gtest.h>

#include <omp.h>

#include <cmath>
#include <limits>
#include <vector>

using namespace electrodem;
using electrodem::test_support::allAtOnce;
using electrodem::test_support::Forces;
using electrodem::test_support::perParticle;

namespace {

struct ThreadCount {
  explicit ThreadCount(int n) : saved(omp_get_max_threads()) { omp_set_num_threads(n); }
  ~ThreadCount() { omp_set_num_threads(saved); }
  int saved;
};

enum class Friction { StickSlip, Mindlin };

struct Config {
  Friction friction = Friction::Mindlin;
  PairEvaluation contacts = PairEvaluation::Half;
  PairEvaluation nearField = PairEvaluation::Full;
  double nearFieldCutoff = 0.25; ///< 0: no near field
  bool bodyForces = true;        ///< gravity, field, drag and a wall
  bool bonds = true;             ///< false: springs only (the commit reuses the pair results)
  NeighborMethod method = NeighborMethod::CellList;
  std::uint64_t seed = 1;
};

/// 300 polydisperse particles (R in [0.03, 0.08]) scattered in a box so small that most
/// overlap several others, moving and spinning at random, with bonds (eps_crit 0.05 bonds the
/// deeper initial overlaps), two species and the near field with signs of both kinds.
System makeSystem(const Config& su) {
  SpeciesTable sp;
  Species a;
  a.name = "a";
  a.kp0 = 1e5;
  Species b;
  b.name = "b";
  b.density = 5000.0;
  b.kp0 = 2e5;
  sp.add(a);
  sp.add(b);
  ParticleStore ps = test_support::denseCloud(sp, 300, 0.35, su.seed);
  assignCharges(ps, ChargeRule::PerUnitArea, 100.0);
  ForceModel m;
  if (su.friction == Friction::Mindlin) {
    m.normal = HertzLaw{};
    m.dissipation = DissipationLaw{DissipationMode::Tsuji};
    m.friction = MindlinFriction{};
  }
  m.bond.epsCrit = 0.05;
  m.bond.enabled = su.bonds;
  if (su.bodyForces) {
    m.gravity.g = {-9.81, 0, 0};
    m.lorentz.electric = {-100, 0, 0};
    m.walls.push_back(Wall{.plane = Plane{.point = {-0.33, 0, 0}, .normal = {1, 0, 0}},
                           .species = 0,
                           .temperature = 300.0});
  } else {
    m.gravity.g = {};
    m.drag.model = DragModel::None;
  }
  m.nearField.enabled = su.nearFieldCutoff > 0.0;
  m.nearField.cutoff = su.nearFieldCutoff;
  m.nearField.taper = 0.1;
  m.contactPairs = su.contacts;
  m.nearFieldPairs = su.nearField;
  return System(std::move(ps), sp, m, NeighborSettings{.method = su.method, .skin = 0.0});
}

/// A few Verlet steps, so that the Mindlin springs and bonds carry history.
void withHistory(System& sys) {
  VelocityVerlet vv(2e-5);
  for (int k = 0; k < 3; ++k) vv.step(sys, 1.0);
  ASSERT_FALSE(sys.history().empty());
}

void expectBitwiseEqual(const Forces& a, const Forces& b, const char* what) {
  ASSERT_EQ(a.f.size(), b.f.size());
  for (std::size_t i = 0; i < a.f.size(); ++i) {
    ASSERT_EQ(a.f[i], b.f[i]) << what << ": force on " << i;
    ASSERT_EQ(a.m[i], b.m[i]) << what << ": moment on " << i;
  }
}

} // namespace

// The mirror of every entry is an entry of the partner's row that points back.
TEST(HalfLists, MirrorEntriesPointBack) {
  for (const NeighborMethod method : {NeighborMethod::CellList, NeighborMethod::BruteForce}) {
    Config su;
    su.method = method;
    System sys = makeSystem(su);
    const NeighborList& list = sys.interactions().contacts();
    const std::size_t n = sys.particles().size();
    MirrorEntries mirror;
    EXPECT_FALSE(mirror.current(list, n));
    mirror.build(list, n);
    EXPECT_TRUE(mirror.current(list, n));
    ASSERT_GT(list.entryCount(), 2 * n) << "a dense set: several contacts per particle";
    for (std::size_t i = 0; i < n; ++i) {
      const auto row = list.neighbors(i);
      for (std::size_t k = 0; k < row.size(); ++k) {
        const std::size_t e = list.entryBegin(i) + k, back = mirror[e];
        const std::uint32_t j = row[k];
        ASSERT_GE(back, list.entryBegin(j));
        ASSERT_LT(back, list.entryBegin(j + 1));
        EXPECT_EQ(list.neighbors(j)[back - list.entryBegin(j)], i);
        EXPECT_EQ(mirror[back], e);
      }
    }
  }
}

// The half contacts are bitwise forceOn's, with either friction law, with and without body
// forces and walls, for both list builds and 1 ... 4 threads (so also bitwise the same for all).
TEST(HalfLists, ContactsBitwiseEqualToForceOnForEveryThreadCount) {
  for (const Friction friction : {Friction::Mindlin, Friction::StickSlip})
    for (const NeighborMethod method : {NeighborMethod::CellList, NeighborMethod::BruteForce})
      for (const bool body : {true, false}) {
        SCOPED_TRACE(::testing::Message()
                     << "mindlin " << (friction == Friction::Mindlin) << " brute "
                     << (method == NeighborMethod::BruteForce) << " body " << body);
        Config su;
        su.friction = friction;
        su.method = method;
        su.bodyForces = body;
        System reference = makeSystem(su);
        withHistory(reference);
        const Forces expected = perParticle(reference);
        for (int threads = 1; threads <= 4; ++threads) {
          ThreadCount tc(threads);
          System sys = makeSystem(su);
          withHistory(sys);
          expectBitwiseEqual(allAtOnce(sys), expected, "half contacts");
          expectBitwiseEqual(perParticle(sys), expected, "forceOn");
        }
      }
}

// The half near field: the same bits for 1 ... 4 threads, and the full SIMD sum's result to
// rounding. Each particle sums the same terms in another order (the SIMD sum adds two lane sums
// at the end); both sums of m terms are within gamma_m = m eps / (1 - m eps) of the exact sum
// of the terms' magnitudes (Higham, Accuracy and Stability, (4.4)), so the two differ by at
// most 2 gamma_m sum |t|. The near field's terms are at most a few times the largest particle
// force here (random signs: little cancellation), and with the row lengths m < 200 a bound of
// 4 m eps max|F| holds with room; it is checked per particle against that particle's row.
TEST(HalfLists, NearFieldIndependentOfThreadsAndCloseToFullSum) {
  Config su;
  su.nearField = PairEvaluation::Half;
  Forces first;
  for (int threads = 1; threads <= 4; ++threads) {
    ThreadCount tc(threads);
    System sys = makeSystem(su);
    withHistory(sys);
    const Forces half = allAtOnce(sys);
    if (threads == 1) {
      first = half;
      const Forces full = perParticle(sys);
      double maxForce = 0.0;
      for (const Vec3& f : full.f) maxForce = std::max(maxForce, norm(f));
      const NeighborList& nl = sys.interactions().nearField();
      std::size_t differ = 0;
      for (std::size_t i = 0; i < half.f.size(); ++i) {
        const double m = static_cast<double>(nl.neighbors(i).size() + 8);
        const double tol = 4.0 * m * std::numeric_limits<double>::epsilon() * maxForce;
        EXPECT_LE(norm(half.f[i] - full.f[i]), tol) << "particle " << i;
        EXPECT_EQ(half.m[i], full.m[i]) << "the near field has no moment";
        differ += half.f[i] != full.f[i];
      }
      EXPECT_GT(differ, 0u) << "another summation order: expected some rounding differences";
    } else {
      expectBitwiseEqual(half, first, "half near field");
    }
  }
}

// Newton's third law: with no body forces and no walls the forces are pair forces only, each
// added as +f to one partner and as the bitwise -f to the other, so their exact sum is zero and
// the computed total is rounding alone: each particle's sum of m_i terms is off by at most
// gamma_m sum_k |t_ik| and the total of n particle forces by gamma_n sum_i |F_i| (Higham (4.4)).
// sum |t| is measured by evaluating every listed pair on its own (a system of the two).
TEST(HalfLists, PairForcesConserveMomentum) {
  double sumTerms = 0.0; // the same pairs for both near-field evaluations: measured once
  for (const PairEvaluation near : {PairEvaluation::Half, PairEvaluation::Full}) {
    Config su;
    su.friction = Friction::StickSlip; // no spring history: a pair alone sees what it saw
    su.bodyForces = false;
    su.nearField = near;
    System sys = makeSystem(su);
    const Forces half = allAtOnce(sys);
    const ParticleStore& s = sys.particles();
    const std::size_t n = s.size();
    Vec3 total;
    double sumF = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      total += half.f[i];
      sumF += norm(half.f[i]);
    }
    const NeighborList& cl = sys.interactions().contacts();
    const NeighborList& nl = sys.interactions().nearField();
    std::size_t maxRow = 0;
    for (std::size_t i = 0; i < n; ++i)
      maxRow = std::max(maxRow, cl.neighbors(i).size() + nl.neighbors(i).size());
    // sum over particles of sum_k |t_ik|: each pair once, counted twice.
    auto pairAlone = [&](std::size_t i, std::size_t j) {
      ParticleStore two;
      SpeciesTable sp = sys.forceField().species();
      for (const std::size_t k : {i, j}) {
        ParticleSpec p;
        p.position = s.position(k);
        p.velocity = s.velocity(k);
        p.angularVelocity = s.angularVelocity(k);
        p.radius = s.radius(k);
        p.species = s.species(k);
        p.charge = s.charge(k);
        p.sign = s.sign(k);
        p.mass = s.mass(k);
        two.add(p, sp);
      }
      System pair(std::move(two), sp, sys.forceField().model());
      return 2.0 * norm(pair.forceOn(0, 2e-5, EvalPoint::Trial).force);
    };
    if (sumTerms == 0.0)
      for (std::size_t i = 0; i < n; ++i) {
        for (const std::uint32_t j : cl.neighbors(i))
          if (j > i) sumTerms += pairAlone(i, j);
        for (const std::uint32_t j : nl.neighbors(i))
          if (j > i) sumTerms += pairAlone(i, j);
      }
    const double eps = std::numeric_limits<double>::epsilon();
    auto gamma = [&](double m) { return m * eps / (1.0 - m * eps); };
    // Contact and near-field terms of one pair are summed apart but measured together: x2.
    const double tol = 2.0 * gamma(static_cast<double>(maxRow + 2)) * sumTerms +
                       gamma(static_cast<double>(n)) * sumF;
    EXPECT_GT(sumTerms, 0.0);
    EXPECT_LE(norm(total), tol) << "sum |t| = " << sumTerms; // seen: 1e-11 against 6e-8
  }
}

// Whole Verlet runs: two dense clusters collide (Mindlin friction, bonds, a wall, the near
// field summed in full). Half and full contacts give bitwise the same trajectory; with the half
// near field too the run does not depend on the thread count.
TEST(HalfLists, VerletRunsBitwiseEqualWithHalfAndFullContacts) {
  auto run = [](PairEvaluation contacts, PairEvaluation near, int threads, bool bonds = true) {
    ThreadCount tc(threads);
    Config su;
    su.contacts = contacts;
    su.nearField = near;
    su.bonds = bonds;
    System sys = makeSystem(su);
    // Split the set into two clusters moving towards each other.
    auto& s = sys.particles();
    for (std::size_t i = 0; i < s.size(); ++i) {
      const double side = s.position(i).y > 0.0 ? 1.0 : -1.0;
      s.position(i).y += 0.1 * side;
      s.velocity(i).y -= 2.0 * side;
    }
    VelocityVerlet vv(2e-5);
    for (int k = 0; k < 300; ++k) vv.step(sys, 1.0);
    EXPECT_FALSE(sys.history().empty());
    std::vector<Vec3> state;
    for (std::size_t i = 0; i < s.size(); ++i) {
      state.push_back(s.position(i));
      state.push_back(s.velocity(i));
      state.push_back(s.angularVelocity(i));
    }
    return state;
  };
  const auto full = run(PairEvaluation::Full, PairEvaluation::Full, 1);
  EXPECT_EQ(run(PairEvaluation::Half, PairEvaluation::Full, 1), full);
  EXPECT_EQ(run(PairEvaluation::Half, PairEvaluation::Full, 3), full);
  const auto halfNear = run(PairEvaluation::Half, PairEvaluation::Half, 1);
  EXPECT_EQ(run(PairEvaluation::Half, PairEvaluation::Half, 2), halfNear);
  EXPECT_EQ(run(PairEvaluation::Half, PairEvaluation::Half, 4), halfNear);
  // Without bonds the Verlet commit stores the half list's springs instead of evaluating the
  // contacts again (ForceField::commitHistory's afterForces): the same bits as the full path.
  const auto springsOnly = run(PairEvaluation::Full, PairEvaluation::Full, 1, false);
  EXPECT_NE(springsOnly, full);
  EXPECT_EQ(run(PairEvaluation::Half, PairEvaluation::Full, 1, false), springsOnly);
  EXPECT_EQ(run(PairEvaluation::Half, PairEvaluation::Full, 2, false), springsOnly);
}
