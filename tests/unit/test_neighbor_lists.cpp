// Unit test: interaction lists (paper Remark 3, docs/model.md §9). The cell-binned lists with a
// Verlet skin must give exactly the pairs within range, rebuild when (and only when) some
// particle has moved more than skin/2, never miss a contact, and give the same forces as the
// O(N^2) references: the brute-force list for contacts and a finite near-field cut-off, and
// the exact all-pairs path (cut-off = infinity) for the near field.
//
// Force tolerance: both paths evaluate the same pair terms with the same arithmetic (each pair
// in canonical order), only the order in which a particle's pair terms are summed differs. A
// sum of n terms reordered changes by at most ~n eps sum|terms|; with n <= N = 301 and random
// directions (|F_i| ~ sqrt(n) |f|, rounding ~ sqrt(n) eps |f|) the relative difference is a few
// eps. 1e-12 relative leaves 3 orders of magnitude for cancellation in F_i, and a missing or
// duplicated pair changes F_i by O(|f|/|F_i|) = O(1e-2) or more.
#include "electrodem/integrate/velocity_verlet.hpp"
#include "electrodem/neighbor/neighbor_list.hpp"
#include "electrodem/sim/run.hpp"
#include "support/random.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <ostream>
#include <set>
#include <string>
#include <utility>
#include <vector>

using namespace electrodem;

namespace {

constexpr double kForceRel = 1e-12;

using electrodem::test_support::Rng;

/// A random polydisperse configuration.
struct ConfigSpec {
  std::string name;
  double rSmall, rLarge; ///< radii; size ratio rLarge / rSmall
  bool continuous;       ///< log-uniform radii in [rSmall, rLarge] instead of two sizes
  bool outlier;          ///< add one particle far from the rest (tests the cell-count cap)
  std::uint64_t seed;
};

struct Config {
  SpeciesTable species;
  ParticleStore particles;
};

/// n particles at random in a cube sized for the given solid fraction (sum of sphere volumes /
/// cube volume), 10% of them large (or log-uniform radii),
/// random velocities converging on the centre and random spins. Overlapping placement (for
/// static checks: contacts of every depth) or random sequential addition without overlap (for
/// dynamic runs, which would otherwise start with explosive deep overlaps).
Config makeConfig(const ConfigSpec& c, std::size_t n = 300, double fraction = 0.3,
                  double speed = 1.0, bool overlapping = true) {
  Config cfg;
  Species a, b;
  a.density = 2000;
  b.density = 5000;
  cfg.species.add(a);
  cfg.species.add(b);
  Rng rng{c.seed};
  std::vector<double> radii;
  for (std::size_t k = 0; k < n; ++k) {
    radii.push_back(c.continuous ? c.rSmall * std::pow(c.rLarge / c.rSmall, rng.uniform())
                                 : (k < n / 10 ? c.rLarge : c.rSmall));
  }
  std::sort(radii.begin(), radii.end(), std::greater<>()); // large first (easier RSA)
  double volume = 0.0;
  for (const double r : radii) volume += 4.0 / 3.0 * 3.14159265358979 * r * r * r;
  const double half = 0.5 * std::cbrt(volume / fraction);
  std::vector<Vec3> placed;
  for (std::size_t k = 0; k < n; ++k) {
    ParticleSpec p;
    p.radius = radii[k];
    p.species = p.radius > 0.5 * (c.rSmall + c.rLarge) ? 1 : 0;
    for (;;) {
      p.position = rng.inBox(half - p.radius);
      bool free = true;
      for (std::size_t q = 0; q < placed.size() && free && !overlapping; ++q)
        free = norm(p.position - placed[q]) > p.radius + radii[q];
      if (free) break;
    }
    placed.push_back(p.position);
    p.velocity = rng.inBox(speed) - (speed / half) * p.position;
    p.angularVelocity = rng.inBox(10.0);
    p.sign = rng.uniform() < 0.3 ? -1 : 1;
    p.charge = rng.uniform(-1e-3, 1e-3);
    cfg.particles.add(p, cfg.species);
  }
  if (c.outlier) {
    // Far from the cluster and on the domain side of the walls used below (y > wallY).
    ParticleSpec p;
    p.radius = c.rSmall;
    p.position = {1.0e6, 3.0e5, 2.0e5};
    p.velocity = {1.0, 0.0, 0.0};
    cfg.particles.add(p, cfg.species);
  }
  return cfg;
}

enum class Forces { Contacts, NearFieldFinite, Everything };

/// wallY: a plane y = wallY with normal +y (a half-space: centres below it are deep inside).
ForceModel modelFor(Forces f, double cutoff = 0.3, double wallY = -0.57) {
  ForceModel m;
  m.gravity.g = {0, -9.81, 0};
  m.nearField.enabled = f != Forces::Contacts;
  m.nearField.basis = NearFieldBasis::Mass;
  m.nearField.abar1 = 1e-3;
  m.nearField.abar2 = 1e-5;
  m.nearField.cutoff = cutoff;
  m.contacts = f != Forces::NearFieldFinite;
  if (f == Forces::Everything) {
    m.walls.push_back(Wall{.plane = Plane{.point = {0.0, wallY, 0.0}, .normal = {0.0, 1.0, 0.0}}});
    m.lorentz.electric = {0.0, -100.0, 0.0};
  }
  return m;
}

std::vector<ParticleForce> allForces(const System& sys, double dt = 1e-4) {
  std::vector<ParticleForce> out;
  for (std::size_t i = 0; i < sys.particles().size(); ++i)
    out.push_back(sys.forceOn(i, dt, EvalPoint::Trial));
  return out;
}

/// Compares two force sets particle by particle; returns the worst relative difference.
double worstRelative(const std::vector<ParticleForce>& a, const std::vector<ParticleForce>& b) {
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double fs = std::max(norm(b[i].force), std::numeric_limits<double>::min());
    const double ms = std::max(norm(b[i].moment), std::numeric_limits<double>::min());
    worst = std::max(worst, norm(a[i].force - b[i].force) / fs);
    if (norm(a[i].moment) + norm(b[i].moment) > 0)
      worst = std::max(worst, norm(a[i].moment - b[i].moment) / ms);
  }
  return worst;
}

using PairSet = std::set<std::pair<std::uint32_t, std::uint32_t>>;

/// The pairs {i < j} with d < R_i + R_j (touching), by O(N^2) search.
PairSet touchingBrute(const ParticleStore& s) {
  PairSet out;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j)
      if (pairGeometry(s.position(i), s.radius(i), s.position(j), s.radius(j)).touching)
        out.insert({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j)});
  return out;
}

/// The touching pairs the contact list reports.
PairSet touchingFromList(const ParticleStore& s, const NeighborList& list) {
  PairSet out;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (const std::uint32_t j : list.neighbors(i))
      if (j > i && pairGeometry(s.position(i), s.radius(i), s.position(j), s.radius(j)).touching)
        out.insert({static_cast<std::uint32_t>(i), j});
  return out;
}

const ConfigSpec kConfigs[] = {
    {"Ratio4", 0.05, 0.2, false, false, 11},
    {"Ratio4Outlier", 0.05, 0.2, false, true, 12},
    {"Ratio20", 0.02, 0.4, false, false, 13},
    {"LogUniform20", 0.01, 0.2, true, false, 14},
    {"LogUniform20Outlier", 0.01, 0.2, true, true, 15},
};

void PrintTo(const ConfigSpec& c, std::ostream* os) {
  *os << c.name;
}

} // namespace

// ---------------------------------------------------------------- list contents

struct ListCase {
  ConfigSpec config;
  NeighborMethod method;
  CutoffRule rule;
  double skin; ///< <= 0: the default (half the smallest radius)
};

void PrintTo(const ListCase& c, std::ostream* os) {
  *os << c.config.name << (c.method == NeighborMethod::CellList ? " cells" : " brute") << " rule ("
      << c.rule.radiusFactor << ", " << c.rule.fixed << ") skin " << c.skin;
}

class NeighborListContents : public ::testing::TestWithParam<ListCase> {};

TEST_P(NeighborListContents, ExactlyThePairsWithinRange) {
  const ListCase c = GetParam();
  const Config cfg = makeConfig(c.config);
  const ParticleStore& s = cfg.particles;
  NeighborList list(c.rule, NeighborSettings{.method = c.method, .skin = c.skin});
  EXPECT_TRUE(list.update(s)); // never built: builds
  const double skin = list.skin();
  if (c.skin > 0) {
    EXPECT_EQ(skin, c.skin);
  } else {
    const auto r = s.radii();
    EXPECT_EQ(skin, 0.5 * *std::min_element(r.begin(), r.end()));
  }
  std::size_t entries = 0, listed = 0, boundary = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto nb = list.neighbors(i);
    entries += nb.size();
    const std::set<std::uint32_t> got(nb.begin(), nb.end());
    EXPECT_EQ(got.size(), nb.size()) << "duplicate neighbour of " << i;
    EXPECT_EQ(got.count(static_cast<std::uint32_t>(i)), 0u) << "particle " << i << " lists itself";
    for (std::size_t j = 0; j < s.size(); ++j) {
      if (j == i) continue;
      // O(N^2) oracle: listed iff d < range(R_i, R_j) + skin. Pairs within 1e-12 relative of
      // the boundary may go either way (rounding of d vs d^2) and are not judged.
      const double d = norm(s.position(j) - s.position(i));
      const double range = c.rule.range(s.radius(i), s.radius(j)) + skin;
      if (std::abs(d - range) <= 1e-12 * range) {
        ++boundary;
        continue;
      }
      const bool expected = d < range;
      listed += expected ? 1 : 0;
      EXPECT_EQ(got.count(static_cast<std::uint32_t>(j)) == 1, expected)
          << "pair (" << i << ", " << j << "): d = " << d << ", range + skin = " << range;
    }
  }
  EXPECT_EQ(entries, list.stats().pairs);
  EXPECT_EQ(entries, listed); // no boundary pairs in these random configurations
  EXPECT_EQ(boundary, 0u);
  EXPECT_GE(listed, 10u); // non-trivial (the configurations list hundreds to thousands of pairs)
  // Symmetric: j in N(i) iff i in N(j).
  for (std::size_t i = 0; i < s.size(); ++i)
    for (const std::uint32_t j : list.neighbors(i)) {
      const auto nj = list.neighbors(j);
      EXPECT_TRUE(std::find(nj.begin(), nj.end(), static_cast<std::uint32_t>(i)) != nj.end());
    }
}

std::vector<ListCase> listCases() {
  std::vector<ListCase> out;
  for (const auto& cfg : kConfigs)
    for (const auto method : {NeighborMethod::CellList, NeighborMethod::BruteForce}) {
      out.push_back({cfg, method, CutoffRule{.radiusFactor = 1.0, .fixed = 0.0},
                     0.0}); // contacts, default skin
      out.push_back(
          {cfg, method, CutoffRule{.radiusFactor = 1.0, .fixed = 0.0}, 0.1}); // contacts, wide skin
      out.push_back({cfg, method, CutoffRule{.radiusFactor = 0.0, .fixed = 0.3},
                     0.0}); // near field r_c = 0.3
      // r_c = 1.5 R_large: shorter than the largest contact range 2 R_large
      out.push_back(
          {cfg, method, CutoffRule{.radiusFactor = 0.0, .fixed = 1.5 * cfg.rLarge}, 0.01});
    }
  return out;
}

std::string listCaseName(const ::testing::TestParamInfo<ListCase>& info) {
  const ListCase& c = info.param;
  std::string n = c.config.name;
  n += c.method == NeighborMethod::CellList ? "_Cell" : "_Brute";
  n += c.rule.radiusFactor > 0 ? "_Contact" : "_Fixed";
  n += '_';
  n += std::to_string(info.index);
  return n;
}

INSTANTIATE_TEST_SUITE_P(Configs, NeighborListContents, ::testing::ValuesIn(listCases()),
                         listCaseName);

// ---------------------------------------------------------------- rebuild rule

TEST(NeighborListRebuild, RebuildsAfterHalfTheSkinAndNotBefore) {
  Config cfg = makeConfig(kConfigs[0], 60);
  ParticleStore& s = cfg.particles;
  const double skin = 0.02;
  NeighborList list(CutoffRule{.radiusFactor = 1.0, .fixed = 0.0},
                    NeighborSettings{.method = NeighborMethod::CellList, .skin = skin});
  EXPECT_TRUE(list.update(s));
  EXPECT_EQ(list.stats().builds, 1u);
  EXPECT_FALSE(list.update(s)); // nothing moved
  const Vec3 dir = Vec3{2.0, -1.0, 2.0} / 3.0;
  const Vec3 start = s.position(7);
  // 0.49 skin: no rebuild; 0.51 skin (from the position at the last build): rebuild.
  s.position(7) = start + (0.49 * skin) * dir;
  EXPECT_FALSE(list.update(s));
  s.position(7) = start + (0.51 * skin) * dir;
  EXPECT_TRUE(list.update(s));
  EXPECT_EQ(list.stats().builds, 2u);
  // The displacement counts from the last build, not from the last update: ten moves of
  // 0.06 skin each rebuild only once the total passes 0.5 skin (after the 9th move, 0.54).
  const Vec3 base = s.position(7);
  for (int k = 1; k <= 10; ++k) {
    s.position(7) = base + (0.06 * skin * k) * dir;
    const bool rebuilt = list.update(s);
    EXPECT_EQ(rebuilt, k == 9) << "move " << k;
  }
  EXPECT_EQ(list.stats().builds, 3u);
  // Every particle is watched, not only the first one: move the last one.
  const std::size_t last = s.size() - 1;
  s.position(last) += Vec3{0.0, 0.0, 0.45 * skin};
  EXPECT_FALSE(list.update(s));
  s.position(last) += Vec3{0.0, 0.0, 0.1 * skin};
  EXPECT_TRUE(list.update(s));
  // An appended particle is inserted without a rebuild (a feed); a removal
  // forces one.
  ParticleSpec extra;
  extra.radius = 0.05;
  extra.position = {3.0, 3.0, 3.0};
  s.add(extra, cfg.species);
  EXPECT_FALSE(list.update(s));
  EXPECT_EQ(list.stats().builds, 4u);
  EXPECT_EQ(list.stats().inserted, 1u);
  const std::size_t gone[] = {0};
  s.remove(gone);
  EXPECT_TRUE(list.update(s));
  EXPECT_EQ(list.stats().builds, 5u);
}

TEST(NeighborListRebuild, SkinCoversEveryPairThatCanComeIntoContact) {
  // Two particles just outside the listed range (d = R_i + R_j + 1.01 skin) approach each
  // other by 0.49 skin each without triggering a rebuild; they are still apart, so nothing is
  // missed. One more small step of each triggers the rebuild before they can touch.
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore s;
  const double r = 0.05, skin = 0.02;
  s.add({{0.0, 0.0, 0.0}, {}, {}, r}, sp);
  s.add({{2 * r + 1.01 * skin, 0.0, 0.0}, {}, {}, r}, sp);
  NeighborList list(CutoffRule{.radiusFactor = 1.0, .fixed = 0.0},
                    NeighborSettings{.method = NeighborMethod::CellList, .skin = skin});
  list.update(s);
  EXPECT_TRUE(list.neighbors(0).empty());
  s.position(0).x += 0.49 * skin;
  s.position(1).x -= 0.49 * skin;
  EXPECT_FALSE(list.update(s));
  EXPECT_GT(norm(s.position(1) - s.position(0)), 2 * r); // not touching yet
  s.position(0).x += 0.02 * skin;
  s.position(1).x -= 0.02 * skin;
  EXPECT_TRUE(list.update(s));
  ASSERT_EQ(list.neighbors(0).size(), 1u);
  EXPECT_EQ(list.neighbors(0)[0], 1u);
}

namespace {
/// The cell list of the particles (contact rule, default skin), after checking that it holds
/// exactly the brute-force list's pairs.
NeighborList cellListMatchingBruteForce(const ParticleStore& particles) {
  NeighborList cells(CutoffRule{.radiusFactor = 1.0, .fixed = 0.0},
                     NeighborSettings{.method = NeighborMethod::CellList, .skin = 0.0});
  NeighborList brute(CutoffRule{.radiusFactor = 1.0, .fixed = 0.0},
                     NeighborSettings{.method = NeighborMethod::BruteForce, .skin = 0.0});
  cells.build(particles);
  brute.build(particles);
  for (std::size_t i = 0; i < particles.size(); ++i) {
    auto a = cells.neighbors(i), b = brute.neighbors(i);
    EXPECT_EQ(std::set<std::uint32_t>(a.begin(), a.end()),
              std::set<std::uint32_t>(b.begin(), b.end()))
        << "particle " << i;
  }
  return cells;
}
} // namespace

TEST(NeighborListRebuild, FarOutlierKeepsTheGridSmall) {
  // One particle 1e12 away: an unbounded grid would need ~1e37 cells. The cap keeps the build
  // cheap and the list exact.
  Config cfg = makeConfig(kConfigs[0], 200);
  ParticleSpec far;
  far.radius = 0.05;
  far.position = {1e12, -1e12, 1e12};
  cfg.particles.add(far, cfg.species);
  const NeighborList cells = cellListMatchingBruteForce(cfg.particles);
  EXPECT_TRUE(cells.neighbors(cfg.particles.size() - 1).empty());
}

TEST(NeighborListRebuild, EjectaOutsideTheCentralBoxKeepEveryPair) {
  // 3% of the particles thrown far out on every side, in touching pairs and chains, as
  // ejecta after an impact: the grid covers the central 98% per axis and clamps the rest
  // into its border cells. Every pair must still be listed, the far ones included.
  Config cfg = makeConfig(kConfigs[0], 400);
  const std::size_t bulk = cfg.particles.size();
  for (int k = 0; k < 12; ++k) {
    const double sgn = k % 2 == 0 ? 1.0 : -1.0;
    const Vec3 base{sgn * 50.0 * (k + 1), (k % 3) * 40.0 - 40.0, (k % 4) * 30.0 - 45.0};
    for (int m = 0; m < 3; ++m) { // a chain of three, neighbours 0.09 apart (R = 0.05)
      ParticleSpec p;
      p.radius = 0.05;
      p.position = base + Vec3{0.09 * m, 0.0, 0.0};
      cfg.particles.add(p, cfg.species);
    }
  }
  const NeighborList cells = cellListMatchingBruteForce(cfg.particles);
  EXPECT_EQ(cells.neighbors(bulk + 1).size(), 2u); // the middle of the first chain
}

// ---------------------------------------------------------------- forces through the lists

struct ForceCase {
  ConfigSpec config;
  Forces forces;
};

void PrintTo(const ForceCase& c, std::ostream* os) {
  *os << c.config.name << " forces " << static_cast<int>(c.forces);
}

class ListForces : public ::testing::TestWithParam<ForceCase> {};

TEST_P(ListForces, CellListMatchesBruteForce) {
  const ForceCase c = GetParam();
  const Config cfg = makeConfig(c.config);
  const ForceModel m = modelFor(c.forces);
  System cell(cfg.particles, cfg.species, m, {NeighborMethod::CellList, 0.0});
  System brute(cfg.particles, cfg.species, m, {NeighborMethod::BruteForce, 0.0});
  // Bonds from the contacts of this state (history through the lists as well).
  cell.commitHistory(1e-4);
  brute.commitHistory(1e-4);
  EXPECT_EQ(cell.history().bondCount(), brute.history().bondCount());
  if (c.forces != Forces::NearFieldFinite) {
    EXPECT_GT(cell.history().bondCount(), 0u);
  }
  const auto fc = allForces(cell), fb = allForces(brute);
  const double worst = worstRelative(fc, fb);
  std::printf("worst relative difference %.3g, %zu bonds\n", worst, cell.history().bondCount());
  EXPECT_LE(worst, kForceRel);
}

std::vector<ForceCase> forceCases() {
  std::vector<ForceCase> out;
  for (const auto& cfg : kConfigs)
    for (const auto f : {Forces::Contacts, Forces::NearFieldFinite, Forces::Everything})
      out.push_back({cfg, f});
  return out;
}

std::string forceCaseName(const ::testing::TestParamInfo<ForceCase>& info) {
  const char* f[] = {"Contacts", "NearField", "Everything"};
  std::string n = info.param.config.name;
  n += '_';
  n += f[static_cast<int>(info.param.forces)];
  return n;
}

INSTANTIATE_TEST_SUITE_P(Configs, ListForces, ::testing::ValuesIn(forceCases()), forceCaseName);

class NearFieldAllPairs : public ::testing::TestWithParam<ForceCase> {};

TEST_P(NearFieldAllPairs, ListPathMatchesAllPairsPath) {
  // A finite cut-off beyond every distance in the cluster puts every pair in the near-field
  // list: the list path must then equal the exact all-pairs path (cut-off = infinity). (Only
  // the cases with a near field and without the far outlier, which no finite range reaches.)
  const ForceCase c = GetParam();
  const Config cfg = makeConfig(c.config);
  const ForceModel all = modelFor(c.forces, std::numeric_limits<double>::infinity());
  const ForceModel wide = modelFor(c.forces, 10.0);
  double maxD = 0.0; // the cut-off must exceed every centre distance (box diagonals ~5 here)
  for (const Vec3& a : cfg.particles.positions())
    for (const Vec3& b : cfg.particles.positions()) maxD = std::max(maxD, norm(a - b));
  ASSERT_LT(maxD, 10.0);
  System ref(cfg.particles, cfg.species, all);
  for (const auto method : {NeighborMethod::CellList, NeighborMethod::BruteForce}) {
    System lists(cfg.particles, cfg.species, wide, {method, 0.0});
    EXPECT_FALSE(lists.interactions().nearFieldAllPairs());
    EXPECT_TRUE(ref.interactions().nearFieldAllPairs());
    const double worst = worstRelative(allForces(lists), allForces(ref));
    std::printf("worst relative difference %.3g\n", worst);
    EXPECT_LE(worst, kForceRel);
  }
}

std::vector<ForceCase> allPairsCases() {
  std::vector<ForceCase> out;
  for (const auto& c : forceCases())
    if (c.forces != Forces::Contacts && !c.config.outlier) out.push_back(c);
  return out;
}

INSTANTIATE_TEST_SUITE_P(Configs, NearFieldAllPairs, ::testing::ValuesIn(allPairsCases()),
                         forceCaseName);

// ---------------------------------------------------------------- dynamic runs

class ListsDuringRun : public ::testing::TestWithParam<ConfigSpec> {};

TEST_P(ListsDuringRun, NoContactMissedAndForcesMatchBruteForceAfterRebuilds) {
  // Hundreds of steps of a converging cloud (contacts form and break) with a small skin so the
  // lists rebuild often. At every step: the touching pairs seen through the maintained list
  // equal the O(N^2) set; every few steps: the forces of the maintained lists equal those of a
  // freshly built brute-force evaluation of the same state and history.
  const ConfigSpec spec = GetParam();
  const Config cfg = makeConfig(spec, 200, 0.25, 2.0, false);
  double floorY = 0.0; // a wall just below the lowest particle: nothing starts behind it
  for (const Vec3& r : cfg.particles.positions()) floorY = std::min(floorY, r.y - 0.5);
  const ForceModel m = modelFor(Forces::Everything, 0.3, floorY);
  const NeighborSettings cellSettings{NeighborMethod::CellList, 0.004};
  System sys(cfg.particles, cfg.species, m, cellSettings);
  ForceField ff(m, cfg.species);
  ff.prepare(cfg.particles);
  VelocityVerlet integ(1e-4); // explicit: one force evaluation per step
  std::size_t steps = 0, checked = 0, maxTouching = 0, changes = 0;
  double worst = 0.0;
  PairSet previous;
  advanceTo(sys, integ, 0.04, [&](const System& s, const StepRecord&) {
    ++steps;
    const ParticleStore& p = s.particles();
    const PairSet truth = touchingBrute(p);
    const PairSet seen = touchingFromList(p, s.interactions().contacts());
    EXPECT_EQ(seen, truth) << "step " << steps;
    maxTouching = std::max(maxTouching, truth.size());
    changes += truth != previous ? 1 : 0;
    previous = truth;
    if (steps % 20 == 0) {
      Interactions fresh(nearFieldRange(m), {NeighborMethod::BruteForce, 0.0});
      fresh.update(p);
      std::vector<ParticleForce> a, b;
      for (std::size_t i = 0; i < p.size(); ++i) {
        a.push_back(s.forceOn(i, 1e-4, EvalPoint::Trial));
        b.push_back(ff.forceOn(i, p, fresh, s.history(), 1e-4, EvalPoint::Trial));
      }
      worst = std::max(worst, worstRelative(a, b));
      ++checked;
    }
  });
  const std::size_t builds = sys.interactions().contacts().stats().builds;
  const std::size_t nfBuilds = sys.interactions().nearField().stats().builds;
  std::printf("%s: %zu steps, %zu contact-list builds, %zu near-field builds, <= %zu touching "
              "pairs, contact set changed in %zu steps, worst force difference %.3g\n",
              spec.name.c_str(), steps, builds, nfBuilds, maxTouching, changes, worst);
  EXPECT_EQ(steps, 400u);
  EXPECT_GT(builds, 20u); // the run really exercised rebuilds
  EXPECT_GT(nfBuilds, 20u);
  EXPECT_GT(maxTouching, 20u);
  EXPECT_GE(changes, 20u); // contacts formed and broke during the run (>= 5% of the steps)
  EXPECT_EQ(checked, 20u);
  EXPECT_LE(worst, kForceRel);
}

INSTANTIATE_TEST_SUITE_P(Configs, ListsDuringRun, ::testing::ValuesIn(kConfigs),
                         [](const ::testing::TestParamInfo<ConfigSpec>& info) {
                           return info.param.name;
                         });
