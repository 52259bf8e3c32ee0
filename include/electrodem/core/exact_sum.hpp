#pragma once
// An exact sum of doubles: a fixed-point superaccumulator over the whole double range, so
// that neither the order of the additions nor their split between threads or processes
// changes a single bit of the result (docs/model.md §9, the error w_K).
#include <array>
#include <cstdint>
#include <span>

namespace electrodem {

/// The sum of every add()ed value, held exactly and rounded once, to nearest even, when read
/// (results in the subnormal range may round twice). Partial sums merge exactly (+=), and
/// pack into integers whose element-wise sum is the packing of the merged sum: what an
/// MPI_Allreduce with MPI_SUM needs (parallel/reduce.hpp). NaN if a NaN or both infinities
/// were added, an infinity if one was or the exact sum lies beyond the largest double.
class ExactSum {
public:
  /// 32 bits per limb from 2^-1074, with room for carries.
  static constexpr int kLimbs = 70;
  /// Packed: the limbs, then the counts of NaN, +inf and -inf additions (nonzero: seen).
  static constexpr int kPacked = kLimbs + 3;
  using Packed = std::array<std::int64_t, kPacked>;

  void add(double v);
  ExactSum& operator+=(const ExactSum& other);
  double value() const;

  /// The normalized limbs and the flags. Element-wise sums of up to 2^31 packings cannot
  /// overflow.
  Packed packed() const;
  static ExactSum unpacked(std::span<const std::int64_t, kPacked> words);

private:
  void normalize();
  static double rounded(ExactSum s);
  std::array<std::int64_t, kLimbs> limb_{};
  std::uint64_t sinceNormalized_ = 0;
  bool nan_ = false, posInf_ = false, negInf_ = false;
};

/// The exact sum of values, rounded once.
double exactSum(std::span<const double> values);

} // namespace electrodem
