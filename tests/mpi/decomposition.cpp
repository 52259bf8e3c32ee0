// A System spread over the ranks (parallel/decomposition.hpp) gives the single process's bits:
// a deposition with bonds, friction, the cut-off near field, a substrate, an external field
// and particles crossing periodic faces, stepped by velocity Verlet on 1 to 4 ranks, ends in
// exactly the state (every position, velocity and spin bit, every image count, every bond
// and spring) that one process reaches with the store in id order. Nothing is tolerated:
// the owned particles' sums are the same sums in the same order (docs/parallel.md).
#include "electrodem/parallel/decomposition.hpp"
#include "electrodem/io/checkpoint.hpp"
#include "electrodem/io/scenario.hpp"
#include "electrodem/sim/deposit.hpp"
#include "electrodem/sim/domain.hpp"
#include "electrodem/sim/observables.hpp"
#include "electrodem/system/system.hpp"
#include "support/particles.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include <thread>
#include <utility>

#include <algorithm>
#include <cstring>
#include <memory>
#include <string>

namespace electrodem {
namespace {

using test::commRank;
using test::commSize;

// Example 4's laws in a slab periodic along y and z: binder and functionalizing particles
// thrown at the substrate with a sideways velocity (they cross the periodic faces), charged
// (near field and Lorentz force), bonding on impact. sort_every = 0 keeps one process's
// store in id order.
constexpr const char* kDeposition = R"(
[scenario]
name = "mpi_deposition"
duration = 1.0
seed = 3
[[species]]
name = "binder"
density = 2000.0
[[species]]
name = "functionalizing"
density = 5000.0
[[species]]
name = "substrate"
[[particles.rsa]]
region = "box"
lo = [-1.85, -0.6, -0.6]
hi = [-1.0, 0.6, 0.6]
velocity = [-1.5, 0.8, 0.5]
members = [
  { species = "binder", count = 260, radius = 0.05 },
  { species = "functionalizing", count = 12, radius = 0.15 },
]
[charge]
rule = "per_unit_area"
qbar = 100.0
[[walls]]
point = [-2.0, 0.0, 0.0]
normal = [1.0, 0.0, 0.0]
species = "substrate"
[near_field]
enabled = true
basis = "mass"
cutoff = 0.3
taper = 0.1
[electric]
E = [-100.0, 0.0, 0.0]
[gravity]
g = [-9.81, 0.0, 0.0]
[domain]
lo = [-2.5, -0.6, -0.6]
hi = [3.0, 0.6, 0.6]
periodic = ["y", "z"]
[neighbors]
sort_every = 0
)";

// Velocity Verlet at the explicit bench's step.
const std::vector<std::string> kVerlet = {"integrator.scheme=\"verlet\"", "integrator.dt=1e-4"};
// The implicit scheme's settings that run distributed (the predictor is the default,
// extrapolated: its start forces travel with the particles).
std::vector<std::string> implicitWith(const char* ordering, const char* acceleration) {
  return {"integrator.ordering=\"" + std::string(ordering) + "\"",
          "integrator.acceleration=\"" + std::string(acceleration) + "\"", "integrator.dt0=1e-4",
          "integrator.dt_max=2e-4"};
}
const std::vector<std::string> kImplicitJacobi = implicitWith("jacobi", "none");
const std::vector<std::string> kImplicitAnderson = implicitWith("jacobi", "anderson");

struct Built {
  System sys;
  std::unique_ptr<Integrator> integrator;
};

Built makeSystem(const std::vector<std::string>& overrides = {}) {
  io::BuiltScenario b = io::build(io::parseScenario(kDeposition, "mpi_deposition.toml", overrides));
  std::unique_ptr<Integrator> integrator = b.makeIntegrator();
  return {System(std::move(b.particles), b.species, b.model, b.neighbors), std::move(integrator)};
}

bool sameBits(const Vec3& a, const Vec3& b) {
  return std::memcmp(&a, &b, sizeof(Vec3)) == 0;
}

// Every field of every particle bit for bit, ids and image counts included.
void expectSameParticles(const ParticleStore& a, const ParticleStore& b) {
  ASSERT_EQ(a.size(), b.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const bool same = a.id(i) == b.id(i) && sameBits(a.position(i), b.position(i)) &&
                      sameBits(a.velocity(i), b.velocity(i)) &&
                      sameBits(a.angularVelocity(i), b.angularVelocity(i)) &&
                      a.image(i) == b.image(i);
    if (!same && differ++ < 5)
      ADD_FAILURE() << "particle id " << a.id(i) << " differs: x " << a.position(i).x << " vs "
                    << b.position(i).x;
  }
  EXPECT_EQ(differ, 0u);
}

struct Serial {
  ParticleStore particles;
  std::vector<std::pair<std::pair<std::uint64_t, std::uint64_t>, ContactHistory>> pairs;
  std::size_t bonds = 0, crossed = 0;
};

Serial summary(const System& sys) {
  Serial out;
  const ParticleStore& s = sys.particles();
  sys.history().forEachPair([&](std::uint64_t key, const ContactHistory& e) {
    out.pairs.push_back({{s.id(key >> 32), s.id(key & 0xffffffffu)}, e});
  });
  out.bonds = sys.history().bondCount();
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.image(i) != ImageCount{0, 0, 0}) ++out.crossed;
  out.particles = s;
  return out;
}

// The particles and the contact history of a distributed run against one process's, bit
// for bit, on rank 0 of comm.
void expectSameState(const parallel::Decomposition& dec, const Serial& serial,
                     MPI_Comm comm = MPI_COMM_WORLD) {
  const ParticleStore all = dec.gather(0);
  const auto pairs = dec.gatherPairHistory(0);
  if (commRank(comm) != 0) return;
  expectSameParticles(all, serial.particles);
  ASSERT_EQ(pairs.size(), serial.pairs.size());
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    EXPECT_EQ(pairs[k].first, serial.pairs[k].first);
    EXPECT_EQ(pairs[k].second.bonded, serial.pairs[k].second.bonded);
    EXPECT_TRUE(sameBits(pairs[k].second.spring, serial.pairs[k].second.spring));
  }
}

std::string checkpointBytes(const Snapshot& state) {
  Checkpoint c;
  c.state = state;
  return encodeCheckpoint(c);
}

// The balance the placements recorded (on rank 0; the other ranks keep none): consecutive
// intervals, each ended by a placement or a balance check, the steps measured, busy times
// that are times, and Zoltan called at the first placement and then as the threshold says
// (1: always; beyond any imbalance: never, the cuts kept). Past balanceRows the rows are
// merged in pairs: fewer rows, the same steps and counts in all.
void expectBalanceRecorded(const parallel::Decomposition& dec, std::size_t steps,
                           const parallel::DecompositionOptions& options, std::size_t particles) {
  const parallel::DecompositionStats& st = dec.stats();
  if (commSize() == 1) return;    // no placements, nothing measured
  EXPECT_GE(st.steps + 1, steps); // the last step is ended by the next one (a retried step
                                  // of the implicit scheme starts again)
  const std::vector<parallel::BalanceInterval>& rows = dec.balance();
  if (commRank() != 0) {
    EXPECT_TRUE(rows.empty());
    return;
  }
  EXPECT_LE(rows.size(), std::max<std::size_t>(options.balanceRows, 2));
  const bool merged = options.balanceRows < 64;          // a test's small table: rows merged
  std::size_t next = 0, placements = 1, partitioned = 1; // the first placement ends no row
  for (const parallel::BalanceInterval& b : rows) {
    EXPECT_EQ(b.firstStep, next);
    next += b.steps;
    ASSERT_EQ(b.busy.size(), static_cast<std::size_t>(commSize()));
    double sum = 0.0, most = 0.0, owned = 0.0;
    for (std::size_t r = 0; r < b.busy.size(); ++r) {
      EXPECT_GE(b.busy[r], 0.0);
      sum += b.busy[r];
      most = std::max(most, b.busy[r]);
      owned += b.owned[r];
    }
    EXPECT_EQ(owned, static_cast<double>(particles));
    if (sum > 0.0) {
      EXPECT_DOUBLE_EQ(b.imbalance, most * commSize() / sum);
    }
    EXPECT_LE(b.partitions, b.placements);
    if (!merged) {
      EXPECT_EQ(b.partitions == 1, b.imbalance > options.rebalanceThreshold);
    }
    placements += b.placements;
    partitioned += b.partitions;
    if (b.partitions > 0) {
      // Shares of the weight: one per rank, within half and twice an equal one, summing to 1.
      ASSERT_EQ(b.shares.size(), b.busy.size());
      double total = 0.0;
      for (const double f : b.shares) {
        EXPECT_GE(f, 0.5 / commSize() * (1 - 1e-12));
        EXPECT_LE(f, 2.0 / commSize() * (1 + 1e-12));
        total += f;
      }
      EXPECT_NEAR(total, 1.0, 1e-12);
    }
  }
  EXPECT_LE(next, st.steps);
  EXPECT_EQ(st.redistributions, placements);
  EXPECT_EQ(st.partitions, partitioned);
  if (options.rebalanceThreshold == 1.0) {
    EXPECT_EQ(st.partitions, st.redistributions);
  }
  if (options.rebalanceThreshold > 1e100) {
    EXPECT_EQ(st.partitions, 1u);
  }
}

// `steps` steps of the scenario with `overrides` on one process and on every rank of the
// world, compared bit for bit on rank 0.
void expectRankIndependent(const std::vector<std::string>& overrides, std::size_t steps,
                           const parallel::DecompositionOptions& options = {}) {
  Built one = makeSystem(overrides);
  for (std::size_t k = 0; k < steps; ++k) one.integrator->step(one.sys, 1.0);
  const Serial serial = summary(one.sys);
  // The run must exercise what it claims: bonds formed, periodic crossings.
  ASSERT_GT(serial.bonds, 0u);
  ASSERT_GT(serial.crossed, 0u);

  Built many = makeSystem(overrides);
  parallel::Decomposition dec(MPI_COMM_WORLD, many.sys, many.integrator.get(), options);
  for (std::size_t k = 0; k < steps; ++k) many.integrator->step(many.sys, 1.0);
  EXPECT_GT(dec.stats().listRebuilds, 2u);
  expectBalanceRecorded(dec, steps, options, one.sys.particles().size());
  if (commSize() > 1) { // one rank never redistributes: there is nowhere to migrate
    EXPECT_GT(dec.stats().redistributions, 2u); // migrations with history mid-run
    EXPECT_GT(dec.stats().ghosts, 0u);
  }
  EXPECT_EQ(many.sys.time(), one.sys.time()); // the adaptive steps agree too
  // Bonds across a rank boundary: a pair of an owned particle and a ghost, held (the same
  // entry) by both ranks.
  unsigned long long split = 0;
  many.sys.history().forEachPair([&](std::uint64_t key, const ContactHistory& e) {
    if (e.bonded && dec.owns(key >> 32) != dec.owns(key & 0xffffffffu)) ++split;
  });
  MPI_Allreduce(MPI_IN_PLACE, &split, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, MPI_COMM_WORLD);
  if (commSize() > 1) {
    EXPECT_GT(split, 0u);
  }
  expectSameState(dec, serial);
}

// A checkpoint written from a run on 2 ranks is, byte for byte, the one a single process
// writes at that step, gathered or merged from every rank's piece; resumed on 3 ranks it ends
// where one uninterrupted process ends.
// (With fewer ranks in the world, 1 or 2 of them take each part.)
void expectCheckpointResumes(const std::vector<std::string>& overrides, std::size_t first,
                             std::size_t then) {
  Built one = makeSystem(overrides);
  for (std::size_t k = 0; k < first; ++k) one.integrator->step(one.sys, 1.0);
  const std::string serialBytes = checkpointBytes(capture(one.sys, *one.integrator));
  for (std::size_t k = 0; k < then; ++k) one.integrator->step(one.sys, 1.0);
  const Serial serial = summary(one.sys);

  const int rank = commRank(), size = commSize();
  MPI_Comm before = MPI_COMM_NULL, after = MPI_COMM_NULL;
  MPI_Comm_split(MPI_COMM_WORLD, rank < std::min(size, 2) ? 0 : MPI_UNDEFINED, rank, &before);
  MPI_Comm_split(MPI_COMM_WORLD, rank < std::min(size, 3) ? 0 : MPI_UNDEFINED, rank, &after);
  std::string bytes;
  if (before != MPI_COMM_NULL) {
    Built b = makeSystem(overrides);
    {
      parallel::Decomposition dec(before, b.sys, b.integrator.get());
      for (std::size_t k = 0; k < first; ++k) b.integrator->step(b.sys, 1.0);
      const Snapshot snap = dec.capture(*b.integrator, 0);
      if (rank == 0) bytes = checkpointBytes(snap);
      // Written in pieces by every rank instead, with no gather: merged, the same state.
      Snapshot head;
      const std::string piece = encodeCheckpointPiece(dec.capturePiece(*b.integrator, head));
      int n = static_cast<int>(piece.size()), ranks = 0;
      MPI_Comm_size(before, &ranks);
      std::vector<int> sizes(static_cast<std::size_t>(ranks)), displs(sizes.size(), 0);
      MPI_Gather(&n, 1, MPI_INT, sizes.data(), 1, MPI_INT, 0, before);
      for (std::size_t r = 1; r < sizes.size(); ++r) displs[r] = displs[r - 1] + sizes[r - 1];
      std::string all(rank == 0 ? static_cast<std::size_t>(displs.back() + sizes.back()) : 0, '\0');
      MPI_Gatherv(piece.data(), n, MPI_CHAR, all.data(), sizes.data(), displs.data(), MPI_CHAR, 0,
                  before);
      if (rank == 0) {
        std::vector<SnapshotPiece> pieces;
        for (std::size_t r = 0; r < sizes.size(); ++r)
          pieces.push_back(decodeCheckpointPiece(
              std::string_view(all).substr(static_cast<std::size_t>(displs[r]),
                                           static_cast<std::size_t>(sizes[r])),
              "piece " + std::to_string(r)));
        EXPECT_TRUE(checkpointBytes(mergePieces(head, pieces)) == bytes)
            << "the pieces merged differ from the gathered state";
      }
    }
    MPI_Comm_free(&before);
  }
  unsigned long long length = bytes.size();
  MPI_Bcast(&length, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD);
  bytes.resize(length);
  MPI_Bcast(bytes.data(), static_cast<int>(length), MPI_CHAR, 0, MPI_COMM_WORLD);
  if (rank == 0) {
    EXPECT_EQ(bytes.size(), serialBytes.size());
    EXPECT_TRUE(bytes == serialBytes) << "the checkpoints differ";
  }
  if (after == MPI_COMM_NULL) return;
  {
    Built b = makeSystem(overrides);
    restore(decodeCheckpoint(bytes, "two ranks").state, b.sys, *b.integrator);
    parallel::Decomposition dec(after, b.sys, b.integrator.get());
    for (std::size_t k = 0; k < then; ++k) b.integrator->step(b.sys, 1.0);
    expectSameState(dec, serial, after);
  }
  MPI_Comm_free(&after);
}

// The far removal's question ([domain] far_distance: is some particle far from every nozzle,
// and with far_removes = "in_flight" also not attached to the deposit?) answered by the ranks
// without a gather, their groups of contacts and bonds joined over them, is one process's,
// for every distance from the deposit's far side to the flight: cases where only attached
// particles are far (the join decides) and cases with far ones in flight.
TEST(Decomposition, FarRemovalAnswersAsOneProcess) {
  Built one = makeSystem(kVerlet);
  for (std::size_t k = 0; k < 700; ++k) one.integrator->step(one.sys, 1.0);
  Built b = makeSystem(kVerlet);
  parallel::Decomposition dec(MPI_COMM_WORLD, b.sys, b.integrator.get());
  for (std::size_t k = 0; k < 700; ++k) b.integrator->step(b.sys, 1.0);
  const std::vector<Vec3> nozzles{{3.0, 0.0, 0.0}};
  const PeriodicBox& box = one.sys.interactions().contacts().box();
  const std::vector<std::uint8_t> attached = depositFlags(one.sys, analyze(one.sys), 0.0).attached;
  std::size_t onlyAttached = 0, inFlight = 0;
  for (int k = 0; k <= 104; ++k) {
    const double d = 0.05 * k;
    const std::vector<std::size_t> far = allFarFrom(one.sys.particles(), nozzles, d, &box);
    const bool any = !far.empty();
    const bool loose =
        std::any_of(far.begin(), far.end(), [&](std::size_t i) { return !attached[i]; });
    EXPECT_EQ(dec.anyFarRemovable(nozzles, d, false), any) << "distance " << d;
    EXPECT_EQ(dec.anyFarRemovable(nozzles, d, true), loose) << "distance " << d << " (in flight)";
    onlyAttached += any && !loose ? 1 : 0;
    inFlight += loose ? 1 : 0;
  }
  EXPECT_GT(onlyAttached, 0u);
  EXPECT_GT(inFlight, 0u);
}

TEST(Decomposition, VelocityVerletCheckpointOfTwoRanksResumesOnThree) {
  expectCheckpointResumes(kVerlet, 700, 800);
}

TEST(Decomposition, ImplicitJacobiCheckpointOfTwoRanksResumesOnThree) {
  expectCheckpointResumes(kImplicitJacobi, 300, 300);
}

TEST(Decomposition, VelocityVerletDepositionIsBitwiseTheSingleProcessOnAnyRankCount) {
  expectRankIndependent(kVerlet, 1500);
}

TEST(Decomposition, ImplicitJacobiDepositionIsBitwiseTheSingleProcessOnAnyRankCount) {
  expectRankIndependent(kImplicitJacobi, 600);
}

// Who owns what does not change the bits: the cuts never moved after the first partition
// (particles migrate across them), or Zoltan at every placement balancing the count.
TEST(Decomposition, KeptCutsAndCountWeightsAreBitwiseTheSingleProcess) {
  parallel::DecompositionOptions kept;
  kept.rebalanceThreshold = 1e300;
  expectRankIndependent(kVerlet, 1500, kept);
  parallel::DecompositionOptions count;
  count.weight = parallel::DecompositionOptions::Weight::Count;
  count.rebalanceThreshold = 1.0;
  expectRankIndependent(kVerlet, 1500, count);
}

// `steps` steps with rank 1 sleeping `sleepMs` after each (a slower or shared core); returns
// rank 1's owned particles over an equal share, on every rank.
double slowRankShare(Built& b, const parallel::Decomposition& dec, std::size_t steps, int sleepMs) {
  for (std::size_t k = 0; k < steps; ++k) {
    b.integrator->step(b.sys, 1.0);
    if (commRank() == 1) std::this_thread::sleep_for(std::chrono::milliseconds(sleepMs));
  }
  double owned = static_cast<double>(dec.stats().owned), total = owned;
  MPI_Allreduce(MPI_IN_PLACE, &total, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
  MPI_Bcast(&owned, 1, MPI_DOUBLE, 1, MPI_COMM_WORLD);
  return owned / (total / commSize());
}

// A rank on a slower core: rank 1 sleeps 2 ms after each of its steps (counted as its busy
// time, as a core shared with another job would make it), several times the step's work.
// With shares by speed Zoltan gives it less of the weight, so it ends owning fewer particles
// than an equal share; with equal shares the count stays near an equal share (Zoltan's
// tolerance 1.05 and the pair weights). The results stay bitwise.
TEST(Decomposition, ASlowerRankGetsASmallerShare) {
  if (commSize() == 1) GTEST_SKIP() << "one rank: nothing to share";
  auto ownedBySlowRank = [](bool speedShares) {
    parallel::DecompositionOptions o;
    o.speedShares = speedShares;
    Built b = makeSystem(kVerlet);
    parallel::Decomposition dec(MPI_COMM_WORLD, b.sys, b.integrator.get(), o);
    const double share = slowRankShare(b, dec, 600, 2);
    EXPECT_GT(dec.stats().partitions, 1u); // the imbalance called Zoltan again
    return share;
  };
  const double bySpeed = ownedBySlowRank(true), equal = ownedBySlowRank(false);
  if (commRank() == 0)
    std::printf("%d ranks: the slow rank owns %.2f of an equal share by speed, %.2f by equal "
                "shares\n",
                commSize(), bySpeed, equal);
  EXPECT_LT(bySpeed, 0.75);
  EXPECT_GT(equal, 0.8);
}

// Placements for balance alone (a check every few steps, each partitioning): still bitwise.
TEST(Decomposition, PlacementsForBalanceAloneAreBitwiseTheSingleProcess) {
  parallel::DecompositionOptions often;
  often.balanceEvery = 3;
  often.rebalanceThreshold = 1.0;
  expectRankIndependent(kVerlet, 1500, often);
  // A table of at most 4 rows: merged again and again, the whole run still in it.
  parallel::DecompositionOptions few;
  few.balanceRows = 4;
  expectRankIndependent(kVerlet, 1500, few);
}

// A drift at constant velocity that never moves a particle half the margin: no placement is
// forced, so only the balance checks can give the slow rank (as in ASlowerRankGetsASmallerShare)
// a smaller share. Without them it keeps its first, equal share.
TEST(Decomposition, ABalanceCheckMovesWorkOffASlowRankWhenNothingMoves) {
  if (commSize() == 1) GTEST_SKIP() << "one rank: nothing to share";
  const std::vector<std::string> drift = {"integrator.scheme=\"verlet\"", "integrator.dt=1e-4",
                                          "electric.E=[0.0, 0.0, 0.0]", "gravity.g=[0.0, 0.0, 0.0]",
                                          "near_field.enabled=false"};
  auto ownedBySlowRank = [&](std::size_t balanceEvery) {
    parallel::DecompositionOptions o;
    o.speedShares = true;
    o.haloMargin = 0.3; // 1.8 m/s for 0.04 s: 0.07 m, below half of it
    o.balanceEvery = balanceEvery;
    Built b = makeSystem(drift);
    parallel::Decomposition dec(MPI_COMM_WORLD, b.sys, b.integrator.get(), o);
    const double share = slowRankShare(b, dec, 400, 1);
    EXPECT_EQ(dec.stats().redistributions, dec.stats().partitions); // none kept the cuts
    return std::pair{share, dec.stats().redistributions};
  };
  const auto [checked, checkedPlacements] = ownedBySlowRank(100);
  const auto [unchecked, uncheckedPlacements] = ownedBySlowRank(0);
  EXPECT_EQ(uncheckedPlacements, 1u); // the first distribution only: nothing moved enough
  EXPECT_GT(checkedPlacements, 1u);
  EXPECT_LT(checked, 0.75);
  EXPECT_GT(unchecked, 0.8);
}

// A crossing of a periodic face moves nothing: a drift that carries particles across the
// y and z faces but never moves one half the margin forces no placement after the first,
// and the state stays bitwise the single process's. (Measured by the wrapped centres, every
// crossing looked like a move of a whole period and forced one.)
TEST(Decomposition, APeriodicCrossingForcesNoPlacement) {
  const std::vector<std::string> drift = {"integrator.scheme=\"verlet\"", "integrator.dt=1e-4",
                                          "electric.E=[0.0, 0.0, 0.0]", "gravity.g=[0.0, 0.0, 0.0]",
                                          "near_field.enabled=false"};
  const std::size_t steps = 800; // 0.08 s at 1.8 m/s: 0.14 m, below half the margin
  Built one = makeSystem(drift);
  for (std::size_t k = 0; k < steps; ++k) one.integrator->step(one.sys, 1.0);
  const Serial serial = summary(one.sys);
  ASSERT_GT(serial.crossed, 0u); // y moves 0.064 m: the particles within it of a face cross

  parallel::DecompositionOptions o;
  o.haloMargin = 0.3;
  o.balanceEvery = 0; // only the placements that movement forces
  Built many = makeSystem(drift);
  parallel::Decomposition dec(MPI_COMM_WORLD, many.sys, many.integrator.get(), o);
  for (std::size_t k = 0; k < steps; ++k) many.integrator->step(many.sys, 1.0);
  EXPECT_EQ(dec.stats().redistributions, 1u); // the first placement, at the start
  expectSameState(dec, serial);
}

// A set up that never holds the whole: each rank keeps only its share of the scenario's
// particles before the first step, and the run ends bitwise where one process's does, as
// from the replicated start. The shares are lopsided: the large particles on rank 1 alone
// (its lists' automatic skin, half its smallest radius, is 3x one process's), the small ones
// on ranks 0 and 1, ranks 2 and 3 with none.
TEST(Decomposition, ADisjointStartIsBitwiseTheSingleProcess) {
  const std::size_t steps = 1500;
  Built one = makeSystem(kVerlet);
  for (std::size_t k = 0; k < steps; ++k) one.integrator->step(one.sys, 1.0);
  const Serial serial = summary(one.sys);

  // The System built over the share alone, as a set up that generates it would.
  io::BuiltScenario b = io::build(io::parseScenario(kDeposition, "mpi_deposition.toml", kVerlet));
  const std::size_t small = commSize() >= 4 ? 2 : 1, large = commSize() >= 2 ? 1 : 0;
  std::vector<std::size_t> others;
  for (std::size_t i = 0; i < b.particles.size(); ++i)
    if ((b.particles.radius(i) > 0.1 ? large : i % small) != static_cast<std::size_t>(commRank()))
      others.push_back(i);
  b.particles.remove(others);
  Built many{System(std::move(b.particles), b.species, b.model, b.neighbors), b.makeIntegrator()};
  parallel::DecompositionOptions o;
  o.start = parallel::DecompositionOptions::Start::Disjoint;
  parallel::Decomposition dec(MPI_COMM_WORLD, many.sys, many.integrator.get(), o);
  unsigned long long owned = dec.stats().owned;
  MPI_Allreduce(MPI_IN_PLACE, &owned, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, MPI_COMM_WORLD);
  EXPECT_EQ(owned, one.sys.particles().size()); // each particle owned once
  // The lists' skin is one process's on every rank (the bits would not show a larger one:
  // the extra partners in a row are out of range and add nothing).
  EXPECT_EQ(many.sys.interactions().contacts().skin(), one.sys.interactions().contacts().skin());
  for (std::size_t k = 0; k < steps; ++k) many.integrator->step(many.sys, 1.0);
  EXPECT_EQ(many.sys.time(), one.sys.time());
  expectSameState(dec, serial);
}

// The observables of the whole state without gathering it: every count, the clusters
// joined over the ranks and the largest overlaps, and the kinetic energies (exact sums)
// are one process's, bit for bit, along the deposition as its clusters grow across the cuts.
TEST(Decomposition, ObservablesAndEnergiesReducedAreTheSingleProcess) {
  Built one = makeSystem(kVerlet);
  Built many = makeSystem(kVerlet);
  parallel::Decomposition dec(MPI_COMM_WORLD, many.sys, many.integrator.get());
  std::size_t largest = 0;
  for (int round = 0; round < 5; ++round) {
    for (std::size_t k = 0; k < 300; ++k) {
      one.integrator->step(one.sys, 1.0);
      many.integrator->step(many.sys, 1.0);
    }
    const Observables want = observe(one.sys);
    const Observables got = dec.observe(0);
    const auto [et, er] = dec.kineticEnergies();
    EXPECT_EQ(et, translationalKineticEnergy(one.sys.particles())) << "round " << round;
    EXPECT_EQ(er, rotationalKineticEnergy(one.sys.particles())) << "round " << round;
    if (commRank() != 0) continue;
    EXPECT_EQ(got.contacts, want.contacts) << "round " << round;
    EXPECT_EQ(got.wallContacts, want.wallContacts);
    EXPECT_EQ(got.bonds, want.bonds);
    EXPECT_EQ(got.clusters, want.clusters) << "round " << round;
    EXPECT_EQ(got.clustersAtLeast20, want.clustersAtLeast20);
    EXPECT_EQ(got.largestCluster, want.largestCluster) << "round " << round;
    EXPECT_EQ(got.substrateContacts, want.substrateContacts);
    EXPECT_EQ(got.largestEps, want.largestEps);
    EXPECT_EQ(got.largestActingEps, want.largestActingEps);
    largest = want.largestCluster;
  }
  // The run must exercise the join: a cluster larger than any rank's share of the particles
  // spans several ranks.
  if (commRank() == 0 && commSize() > 1) {
    EXPECT_GT(largest, one.sys.particles().size() / static_cast<std::size_t>(commSize()));
  }
}

// Anderson mixing on every rank, its dot products exact and reduced: its least squares are
// one process's.
TEST(Decomposition, ImplicitAndersonDepositionIsBitwiseTheSingleProcessOnAnyRankCount) {
  expectRankIndependent(kImplicitAnderson, 600);
}

TEST(Decomposition, RefusesWhatDoesNotRunDistributed) {
  auto refused = [](const std::vector<std::string>& sets, const char* key) {
    Built b = makeSystem(sets);
    try {
      parallel::Decomposition dec(MPI_COMM_WORLD, b.sys, b.integrator.get());
      ADD_FAILURE() << key << ": accepted";
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  refused({"near_field.cutoff=\"all_pairs\"", "domain.periodic=[]"}, "[near_field] cutoff");
  refused(implicitWith("gauss_seidel", "none"), "[integrator] ordering");
  refused(implicitWith("coloured", "none"), "[integrator] ordering");
}

} // namespace
} // namespace electrodem
