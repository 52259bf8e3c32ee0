#include "electrodem/parallel/reduce.hpp"

#include "electrodem/core/error.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

namespace electrodem::parallel {

namespace {
// Maps doubles to integers of the same IEEE total order (negatives: all bits flipped).
std::int64_t orderKey(double v) {
  const auto b = std::bit_cast<std::int64_t>(v);
  return b >= 0 ? b : b ^ std::numeric_limits<std::int64_t>::max();
}
double fromKey(std::int64_t k) {
  return std::bit_cast<double>(k >= 0 ? k : k ^ std::numeric_limits<std::int64_t>::max());
}
} // namespace

double globalMax(MPI_Comm comm, std::span<const double> values) {
  std::int64_t best[2] = {orderKey(-std::numeric_limits<double>::infinity()), 0};
  for (const double v : values) {
    if (std::isnan(v))
      best[1] = 1;
    else
      best[0] = std::max(best[0], orderKey(v));
  }
  MPI_Allreduce(MPI_IN_PLACE, best, 2, MPI_INT64_T, MPI_MAX, comm);
  return best[1] ? std::numeric_limits<double>::quiet_NaN() : fromKey(best[0]);
}

} // namespace electrodem::parallel

namespace electrodem::parallel {

void allreduce(MPI_Comm comm, std::span<ExactSum> sums) {
  std::vector<std::int64_t> words(sums.size() * ExactSum::kPacked);
  for (std::size_t k = 0; k < sums.size(); ++k) {
    const ExactSum::Packed p = sums[k].packed();
    std::copy(p.begin(), p.end(), words.begin() + static_cast<std::ptrdiff_t>(k * p.size()));
  }
  MPI_Allreduce(MPI_IN_PLACE, words.data(), static_cast<int>(words.size()), MPI_INT64_T, MPI_SUM,
                comm);
  for (std::size_t k = 0; k < sums.size(); ++k)
    sums[k] = ExactSum::unpacked(std::span<const std::int64_t, ExactSum::kPacked>(
        words.data() + k * ExactSum::kPacked, ExactSum::kPacked));
}

double exactSum(MPI_Comm comm, std::span<const double> values) {
  ExactSum s;
  for (const double v : values) s.add(v);
  allreduce(comm, std::span<ExactSum>(&s, 1));
  return s.value();
}

} // namespace electrodem::parallel
