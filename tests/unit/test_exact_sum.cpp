// The exact sum: rounded once from the exact value (checked where a running sum goes wrong
// and at the rounding boundaries), the same bits for any order of the additions and any
// split into merged or packed partial sums.
#include "electrodem/core/exact_sum.hpp"
#include "electrodem/core/splitmix.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

using namespace electrodem;

namespace {

std::uint64_t bits(double x) {
  return std::bit_cast<std::uint64_t>(x);
}

// Values of wildly different magnitudes and signs, so that the summation order shows.
std::vector<double> wildValues(std::size_t n) {
  std::vector<double> v(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double u = static_cast<double>(splitmix64(2 * k) >> 11) * 0x1p-53 - 0.5;
    const auto e = static_cast<int>(splitmix64(2 * k + 1) % 80) - 40;
    v[k] = std::ldexp(u, e);
  }
  return v;
}

constexpr double kMax = std::numeric_limits<double>::max();
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(ExactSum, IsExactThenRoundedOnce) {
  EXPECT_EQ(exactSum({{1e100, 1.0, -1e100}}), 1.0);
  // 1 + 2^-53 + 2^-106 lies just above the halfway point: rounds up, by the sticky bit.
  EXPECT_EQ(exactSum({{1.0, 0x1p-53, 0x1p-106}}), 1.0 + 0x1p-52);
  // Exactly halfway: ties to even.
  EXPECT_EQ(exactSum({{1.0, 0x1p-53}}), 1.0);
  EXPECT_EQ(exactSum({{1.0 + 0x1p-52, 0x1p-53}}), 1.0 + 0x1p-51);
  EXPECT_EQ(exactSum({{-3.0, 0x1p-1074, -0x1p-1074}}), -3.0);
  EXPECT_EQ(exactSum({{0x1p-1074, 0x1p-1074}}), 0x1p-1073);
  EXPECT_EQ(exactSum({{kMax, -kMax, -2.5}}), -2.5);
  EXPECT_EQ(exactSum({{kMax, kMax}}), kInf);
  EXPECT_EQ(exactSum({{-kMax, -kMax}}), -kInf);
  EXPECT_EQ(exactSum({}), 0.0);
  EXPECT_TRUE(std::isnan(exactSum({{1.0, kInf, -kInf}})));
  EXPECT_TRUE(std::isnan(exactSum({{1.0, std::nan("")}})));
  EXPECT_EQ(exactSum({{1.0, kInf}}), kInf);
  // 0.1 ten thousand times: the exact sum rounded (long double has 11 more bits than the
  // product needs), unlike the running sum.
  const std::vector<double> tenths(10000, 0.1);
  const double naive = std::accumulate(tenths.begin(), tenths.end(), 0.0);
  const auto exact = static_cast<double>(10000.0L * static_cast<long double>(0.1));
  EXPECT_EQ(exactSum(tenths), exact);
  EXPECT_NE(naive, exact);
}

TEST(ExactSum, IsTheSameForAnyOrderAndSplit) {
  std::vector<double> v = wildValues(20000);
  const double forwardNaive = std::accumulate(v.begin(), v.end(), 0.0);
  const double backwardNaive = std::accumulate(v.rbegin(), v.rend(), 0.0);
  ASSERT_NE(bits(forwardNaive), bits(backwardNaive)); // the values are order-sensitive
  const double want = exactSum(v);
  std::mt19937_64 rng(3);
  std::shuffle(v.begin(), v.end(), rng);
  EXPECT_EQ(bits(exactSum(v)), bits(want));
  // Split in three, merged by +=, and by the element-wise sum of the packings (what an
  // MPI_Allreduce does).
  ExactSum a, b, c;
  for (std::size_t k = 0; k < v.size(); ++k) (k % 3 == 0 ? a : k % 3 == 1 ? b : c).add(v[k]);
  ExactSum merged = a;
  merged += b;
  merged += c;
  EXPECT_EQ(bits(merged.value()), bits(want));
  ExactSum::Packed words{};
  for (const ExactSum* s : {&a, &b, &c}) {
    const ExactSum::Packed p = s->packed();
    for (std::size_t k = 0; k < p.size(); ++k) words[k] += p[k];
  }
  EXPECT_EQ(bits(ExactSum::unpacked(words).value()), bits(want));
  // An unpacked sum goes on adding.
  ExactSum more = ExactSum::unpacked(words);
  more.add(-want);
  EXPECT_LT(std::abs(more.value()), std::abs(want) * 0x1p-52);
}

TEST(ExactSum, KeepsItsCarriesOverManyAdditions) {
  // 2^28 additions pass the point where the limbs are renormalized (2^27): the sum of
  // (1 + 2^-52) stays exact, 2^28 + 2^-24, which a running sum loses.
  ExactSum s;
  const double x = 1.0 + 0x1p-52;
  for (std::uint64_t k = 0; k < (std::uint64_t{1} << 28); ++k) s.add(x);
  EXPECT_EQ(s.value(), 0x1p28 + 0x1p-24);
}

} // namespace
