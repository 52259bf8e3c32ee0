// Partition: every particle gets exactly one owner, lies in its owner's box, the same
// input gives the same partition, and a clustered deposit is balanced by count.
#include "electrodem/parallel/partition.hpp"
#include "electrodem/parallel/halo.hpp"
#include "electrodem/parallel/migrate.hpp"

#include "mpi/support/particles.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <chrono>
#include <cstdio>

namespace electrodem::test {
namespace {

using parallel::PartitionMethod;
using parallel::PartitionOptions;

std::vector<std::uint64_t> idsOf(const ParticleStore& s) {
  return {s.ids().begin(), s.ids().end()};
}

class Partition : public ::testing::TestWithParam<PartitionMethod> {};

TEST_P(Partition, OwnsEveryParticleOnceAndBoxesHoldTheirParticles) {
  const SpeciesTable species = testSpecies();
  const int rank = commRank(), ranks = commSize();
  ParticleStore s = localShare(4000, Layout::Uniform, species);
  const parallel::Partition p =
      parallel::partition(MPI_COMM_WORLD, s.positions(), s.ids(), {}, {GetParam(), 1.05});
  ASSERT_EQ(p.owner.size(), s.size());
  ASSERT_EQ(p.boxes.size(), static_cast<std::size_t>(ranks));
  for (const int o : p.owner) EXPECT_TRUE(o >= 0 && o < ranks) << o;
  parallel::migrate(MPI_COMM_WORLD, s, species, p.owner);
  for (std::size_t i = 0; i < s.size(); ++i)
    EXPECT_TRUE(p.boxes[static_cast<std::size_t>(rank)].contains(s.position(i)))
        << "id " << s.id(i) << " outside its owner's box";
  // Every id of the set exactly once over all ranks.
  std::vector<std::uint64_t> all = gatherToAll(idsOf(s));
  std::sort(all.begin(), all.end());
  std::vector<std::uint64_t> want;
  for (std::uint64_t id = 0; id < 6000; ++id)
    if (id % 3 != 2) want.push_back(id);
  EXPECT_EQ(all, want);
}

TEST_P(Partition, IsDeterministic) {
  const SpeciesTable species = testSpecies();
  const ParticleStore s = localShare(3000, Layout::Deposit, species);
  std::vector<double> w(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) w[i] = 1.0 + static_cast<double>(s.id(i) % 4);
  const PartitionOptions o{GetParam(), 1.05};
  const parallel::Partition a = parallel::partition(MPI_COMM_WORLD, s.positions(), s.ids(), w, o);
  const parallel::Partition b = parallel::partition(MPI_COMM_WORLD, s.positions(), s.ids(), w, o);
  EXPECT_EQ(a.owner, b.owner);
  for (std::size_t r = 0; r < a.boxes.size(); ++r)
    EXPECT_EQ(std::memcmp(&a.boxes[r], &b.boxes[r], sizeof(parallel::Box)), 0) << "box " << r;
}

// 95 % of the particles in a layer 5 % of the height thick: a bisection by volume would
// leave most ranks idle; by count each rank gets its share within 10 %.
TEST_P(Partition, BalancesAClusteredDepositByCount) {
  const SpeciesTable species = testSpecies();
  const int ranks = commSize();
  const std::size_t n = 20000;
  const ParticleStore s = localShare(n, Layout::Deposit, species);
  const parallel::Partition p =
      parallel::partition(MPI_COMM_WORLD, s.positions(), s.ids(), {}, {GetParam(), 1.05});
  std::vector<long> count(static_cast<std::size_t>(ranks), 0);
  for (const int o : p.owner) ++count[static_cast<std::size_t>(o)];
  MPI_Allreduce(MPI_IN_PLACE, count.data(), ranks, MPI_LONG, MPI_SUM, MPI_COMM_WORLD);
  const double mean = static_cast<double>(n) / ranks;
  for (int r = 0; r < ranks; ++r)
    EXPECT_LE(static_cast<double>(count[static_cast<std::size_t>(r)]), 1.1 * mean)
        << "rank " << r << " of " << ranks;
}

INSTANTIATE_TEST_SUITE_P(Methods, Partition,
                         ::testing::Values(PartitionMethod::Rcb, PartitionMethod::Hsfc),
                         [](const auto& info) {
                           return info.param == PartitionMethod::Rcb ? "Rcb" : "Hsfc";
                         });

// The bisection's cells tile space: kept, they give each particle the owner Zoltan gave it,
// and a particle anywhere (far outside every particle's box) an owner whose box then holds it.
TEST(PartitionCells, KeptCutsGiveZoltansOwnersAndTileSpace) {
  const SpeciesTable species = testSpecies();
  const int rank = commRank(), ranks = commSize();
  const ParticleStore s = localShare(4000, Layout::Deposit, species);
  const parallel::Partition p =
      parallel::partition(MPI_COMM_WORLD, s.positions(), s.ids(), {}, {PartitionMethod::Rcb, 1.05});
  ASSERT_EQ(p.cells.size(), static_cast<std::size_t>(ranks));
  const parallel::Partition kept = parallel::assignToCells(MPI_COMM_WORLD, s.positions(), p.cells);
  // Zoltan may send a particle that lies on a cut to either side; the kept cuts send it to
  // the first cell holding it. Any other difference is a wrong cell.
  ASSERT_EQ(kept.owner.size(), p.owner.size());
  for (std::size_t i = 0; i < s.size(); ++i)
    if (kept.owner[i] != p.owner[i]) {
      EXPECT_TRUE(p.cells[static_cast<std::size_t>(p.owner[i])].contains(s.position(i)) &&
                  p.cells[static_cast<std::size_t>(kept.owner[i])].contains(s.position(i)))
          << "id " << s.id(i) << ": Zoltan's rank " << p.owner[i] << ", kept cuts' "
          << kept.owner[i];
    }
  for (std::size_t r = 0; r < p.boxes.size(); ++r)
    EXPECT_EQ(std::memcmp(&kept.boxes[r], &p.boxes[r], sizeof(parallel::Box)), 0) << "box " << r;
  // Moved: every particle 100 m along x on rank 0, and one far below on every rank.
  std::vector<Vec3> moved(s.positions().begin(), s.positions().end());
  for (Vec3& x : moved)
    if (rank == 0) x.x += 100.0;
  moved.push_back({-50.0, 3.0, -80.0});
  const parallel::Partition after = parallel::assignToCells(MPI_COMM_WORLD, moved, p.cells);
  for (std::size_t i = 0; i < moved.size(); ++i) {
    const int o = after.owner[i];
    ASSERT_TRUE(o >= 0 && o < ranks);
    EXPECT_TRUE(p.cells[static_cast<std::size_t>(o)].contains(moved[i]));
    EXPECT_TRUE(after.boxes[static_cast<std::size_t>(o)].contains(moved[i]));
  }
}

TEST(PartitionCells, RejectsAParticleInNoCellOnEveryRank) {
  const SpeciesTable species = testSpecies();
  const ParticleStore s = localShare(400, Layout::Uniform, species);
  const parallel::Partition p =
      parallel::partition(MPI_COMM_WORLD, s.positions(), s.ids(), {}, {PartitionMethod::Rcb, 1.05});
  std::vector<Vec3> bad(s.positions().begin(), s.positions().end());
  if (commRank() == commSize() - 1) bad.push_back({std::nan(""), 0.0, 0.0});
  EXPECT_THROW(parallel::assignToCells(MPI_COMM_WORLD, bad, p.cells), InvalidArgument);
}

TEST(PartitionInput, RejectsMismatchedSpans) {
  const std::vector<Vec3> x(3);
  const std::vector<std::uint64_t> ids(2);
  EXPECT_THROW(parallel::partition(MPI_COMM_WORLD, x, ids), InvalidArgument);
}

// Not a benchmark: one partition, migration and halo exchange of 100k particles, timed
// (printed by rank 0).
TEST(PartitionTiming, HundredThousandParticles) {
  const SpeciesTable species = testSpecies();
  ParticleStore s = localShare(100000, Layout::Deposit, species);
  using clock = std::chrono::steady_clock;
  MPI_Barrier(MPI_COMM_WORLD);
  const auto t0 = clock::now();
  const parallel::Partition p = parallel::partition(MPI_COMM_WORLD, s.positions(), s.ids());
  MPI_Barrier(MPI_COMM_WORLD);
  const auto t1 = clock::now();
  parallel::migrate(MPI_COMM_WORLD, s, species, p.owner);
  MPI_Barrier(MPI_COMM_WORLD);
  const auto t2 = clock::now();
  // A range of twice the largest radius, as a contact search would need.
  const auto sends =
      parallel::selectHalo(commRank(), s.positions(), s.radii(), p.boxes, 4e-3, PeriodicBox{});
  const parallel::Ghosts g = parallel::exchangeHalo(MPI_COMM_WORLD, s, sends, PeriodicBox{});
  MPI_Barrier(MPI_COMM_WORLD);
  const auto t3 = clock::now();
  auto seconds = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
  long ghosts = static_cast<long>(g.size());
  MPI_Allreduce(MPI_IN_PLACE, &ghosts, 1, MPI_LONG, MPI_SUM, MPI_COMM_WORLD);
  if (commRank() == 0)
    std::printf("100000 particles on %d ranks: partition (RCB) %.3f s, migration %.3f s, "
                "halo selection and exchange %.3f s (%ld ghosts)\n",
                commSize(), seconds(t0, t1), seconds(t1, t2), seconds(t2, t3), ghosts);
  long n = static_cast<long>(s.size());
  MPI_Allreduce(MPI_IN_PLACE, &n, 1, MPI_LONG, MPI_SUM, MPI_COMM_WORLD);
  EXPECT_EQ(n, 100000);
}

} // namespace
} // namespace electrodem::test
