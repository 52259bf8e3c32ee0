#include "electrodem/core/exact_sum.hpp"

#include <bit>
#include <cmath>
#include <limits>

namespace electrodem {

namespace {
constexpr std::int64_t kMask = 0xffffffff;
} // namespace

void ExactSum::add(double v) {
  if (!std::isfinite(v)) {
    nan_ = nan_ || std::isnan(v);
    posInf_ = posInf_ || v > 0;
    negInf_ = negInf_ || v < 0;
    return;
  }
  // v = mant * 2^(p - 1074) with p the position of the mantissa's lowest bit.
  const auto b = std::bit_cast<std::uint64_t>(v);
  const auto e = static_cast<int>((b >> 52) & 0x7ff);
  std::uint64_t mant = b & ((std::uint64_t{1} << 52) - 1);
  int p = 0;
  if (e > 0) {
    mant |= std::uint64_t{1} << 52;
    p = e - 1;
  }
  const auto k = static_cast<std::size_t>(p / 32);
  const int s = p % 32;
  // mant = a + 2^32 c, each part shifted by s stays below 2^63.
  const auto a = static_cast<std::int64_t>((mant & kMask) << s);
  const auto c = static_cast<std::int64_t>((mant >> 32) << s);
  const std::int64_t d0 = a & kMask, d1 = (a >> 32) + (c & kMask), d2 = c >> 32;
  if (std::signbit(v)) {
    limb_[k] -= d0;
    limb_[k + 1] -= d1;
    limb_[k + 2] -= d2;
  } else {
    limb_[k] += d0;
    limb_[k + 1] += d1;
    limb_[k + 2] += d2;
  }
  // Each add moves a limb by < 2^34: carry long before 2^63.
  if (++sinceNormalized_ == (std::uint64_t{1} << 27)) normalize();
}

// Every limb but the top into [0, 2^32), the carries upwards (the top keeps the sign).
void ExactSum::normalize() {
  for (std::size_t k = 0; k + 1 < limb_.size(); ++k) {
    const std::int64_t carry = limb_[k] >> 32; // floor: C++20 shifts are arithmetic
    limb_[k] -= carry * (std::int64_t{1} << 32);
    limb_[k + 1] += carry;
  }
  sinceNormalized_ = 0;
}

double ExactSum::rounded(ExactSum s) {
  if (s.nan_ || (s.posInf_ && s.negInf_)) return std::numeric_limits<double>::quiet_NaN();
  if (s.posInf_) return std::numeric_limits<double>::infinity();
  if (s.negInf_) return -std::numeric_limits<double>::infinity();
  s.normalize();
  const bool negative = s.limb_.back() < 0;
  if (negative) {
    for (std::int64_t& l : s.limb_) l = -l;
    s.normalize();
  }
  int t = kLimbs - 1;
  while (t >= 0 && s.limb_[static_cast<std::size_t>(t)] == 0) --t;
  if (t < 0) return 0.0;
  // Limb 66 starts at 2^1038: beyond the largest double.
  if (t >= 66)
    return negative ? -std::numeric_limits<double>::infinity()
                    : std::numeric_limits<double>::infinity();
  auto at = [&](int k) {
    return k >= 0 ? static_cast<std::uint64_t>(s.limb_[static_cast<std::size_t>(k)]) : 0;
  };
  // The top 64 significant bits, with every bit below them folded into a sticky last bit,
  // so that the one rounding of uint64 -> double rounds the exact value.
  const std::uint64_t hi = (at(t) << 32) | at(t - 1);
  const int lz = std::countl_zero(hi);
  std::uint64_t m = hi << lz;
  std::uint64_t rest = at(t - 2);
  if (lz > 0) {
    m |= rest >> (32 - lz);
    rest &= (std::uint64_t{1} << (32 - lz)) - 1;
  }
  bool sticky = rest != 0;
  for (int k = t - 3; k >= 0 && !sticky; --k) sticky = at(k) != 0;
  const double r =
      std::ldexp(static_cast<double>(m | (sticky ? 1u : 0u)), 32 * (t - 1) - 1074 - lz);
  return negative ? -r : r;
}

double ExactSum::value() const {
  return rounded(*this);
}

ExactSum& ExactSum::operator+=(const ExactSum& other) {
  ExactSum o = other;
  o.normalize();
  normalize();
  // Normalized limbs lie in [0, 2^32) but the top one: the sum of two stays far below 2^63.
  for (std::size_t k = 0; k < limb_.size(); ++k) limb_[k] += o.limb_[k];
  nan_ = nan_ || o.nan_;
  posInf_ = posInf_ || o.posInf_;
  negInf_ = negInf_ || o.negInf_;
  return *this;
}

ExactSum::Packed ExactSum::packed() const {
  ExactSum s = *this;
  s.normalize();
  Packed p{};
  for (std::size_t k = 0; k < s.limb_.size(); ++k) p[k] = s.limb_[k];
  p[kLimbs] = s.nan_;
  p[kLimbs + 1] = s.posInf_;
  p[kLimbs + 2] = s.negInf_;
  return p;
}

ExactSum ExactSum::unpacked(std::span<const std::int64_t, kPacked> words) {
  ExactSum s;
  for (std::size_t k = 0; k < s.limb_.size(); ++k) s.limb_[k] = words[k];
  s.nan_ = words[kLimbs] != 0;
  s.posInf_ = words[kLimbs + 1] != 0;
  s.negInf_ = words[kLimbs + 2] != 0;
  // A sum of packings has limbs up to (ranks) 2^32: normalized before any further add.
  s.normalize();
  return s;
}

double exactSum(std::span<const double> values) {
  ExactSum s;
  for (const double v : values) s.add(v);
  return s.value();
}

} // namespace electrodem
