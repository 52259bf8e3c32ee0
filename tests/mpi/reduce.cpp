// Reproducible reductions: the exact sum is bitwise the serial exact sum for any rank count
// and distribution; the maximum does not depend on the distribution.
#include "electrodem/parallel/reduce.hpp"
#include "electrodem/parallel/migrate.hpp"
#include "electrodem/parallel/partition.hpp"

#include "mpi/support/particles.hpp"

#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cmath>
#include <limits>

namespace electrodem::test {
namespace {

// Values of wildly different magnitudes and signs, so that the summation order shows.
double valueOf(std::uint64_t id) {
  const double u = counterUniform(7, id, 0) - 0.5;
  return std::ldexp(u, static_cast<int>(counterUniform(7, id, 1) * 80.0) - 40);
}

std::vector<double> valuesOf(const ParticleStore& s) {
  std::vector<double> v;
  for (const std::uint64_t id : s.ids()) v.push_back(valueOf(id));
  return v;
}

std::uint64_t bits(double x) {
  return std::bit_cast<std::uint64_t>(x);
}

TEST(GlobalMax, TakesPositiveZeroOverNegativeZeroAndNaNOverAll) {
  const int rank = commRank(), ranks = commSize();
  // -0 on every rank, +0 on the last one only.
  std::vector<double> v{-0.0, -1.0};
  if (rank == ranks - 1) v.push_back(0.0);
  EXPECT_EQ(bits(parallel::globalMax(MPI_COMM_WORLD, v)), bits(0.0));
  v = {-0.0};
  EXPECT_EQ(bits(parallel::globalMax(MPI_COMM_WORLD, v)), bits(-0.0));
  v = {1.0, -std::numeric_limits<double>::infinity()};
  if (rank == 0) v.push_back(std::nan(""));
  EXPECT_TRUE(std::isnan(parallel::globalMax(MPI_COMM_WORLD, v)));
  v = {};
  if (rank == ranks - 1) v.push_back(-3.5);
  EXPECT_EQ(parallel::globalMax(MPI_COMM_WORLD, v), -3.5);
  EXPECT_EQ(parallel::globalMax(MPI_COMM_WORLD, {}), -std::numeric_limits<double>::infinity());
}

} // namespace
} // namespace electrodem::test

namespace electrodem::test {
namespace {

TEST(ExactSum, IsTheSameForAnyDistributionAndOrder) {
  const SpeciesTable species = testSpecies();
  const std::size_t n = 20000;
  ParticleStore s = localShare(n, Layout::Uniform, species);
  // Serially, in two orders: the bits agree.
  ExactSum forward, backward;
  for (std::uint64_t id = 0; id < 3 * n / 2; ++id)
    if (id % 3 != 2) forward.add(valueOf(id));
  for (std::uint64_t id = 3 * n / 2; id-- > 0;)
    if (id % 3 != 2) backward.add(valueOf(id));
  const double want = forward.value();
  ASSERT_EQ(bits(backward.value()), bits(want));
  EXPECT_EQ(bits(parallel::exactSum(MPI_COMM_WORLD, valuesOf(s))), bits(want));
  const parallel::Partition p = parallel::partition(MPI_COMM_WORLD, s.positions(), s.ids());
  parallel::migrate(MPI_COMM_WORLD, s, species, p.owner);
  EXPECT_EQ(bits(parallel::exactSum(MPI_COMM_WORLD, valuesOf(s))), bits(want));
}

TEST(ExactSum, ReducesEachOfSeveralSums) {
  // Three sums in one reduction: the k-th of rank r's three holds k + r and the
  // order-sensitive values at index k mod 3 of its share; every rank gets each total.
  const int rank = commRank(), ranks = commSize();
  std::array<ExactSum, 3> sums;
  const std::array<double, 3> tricky{1e100, 1.0, -1e100};
  for (std::size_t k = 0; k < 3; ++k) {
    sums[k].add(static_cast<double>(k) + rank);
    if (rank == 0) sums[k].add(tricky[k]);
  }
  if (rank == ranks - 1) sums[2].add(std::numeric_limits<double>::infinity());
  parallel::allreduce(MPI_COMM_WORLD, sums);
  const double ranksSum = ranks * (ranks - 1) / 2.0;
  EXPECT_EQ(sums[0].value(), 1e100); // 0 + ranksSum is lost against 1e100 once rounded
  EXPECT_EQ(sums[1].value(), ranks + ranksSum + 1.0);
  EXPECT_EQ(sums[2].value(), std::numeric_limits<double>::infinity());
}

} // namespace
} // namespace electrodem::test
