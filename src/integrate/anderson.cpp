#include "electrodem/integrate/anderson.hpp"

#include "electrodem/core/error.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>

namespace electrodem {

void validate(const AndersonParams& p) {
  require(p.window >= 1 && p.window <= 16, "Anderson window m", p.window,
          "an integer in [1, 16] (2 to 8 is the useful range)");
  require(std::isfinite(p.regularization) && p.regularization >= 0.0, "Anderson regularization",
          p.regularization, "finite and >= 0");
  require(p.maxCondition > 1.0, "Anderson maximum condition number", p.maxCondition,
          "> 1 (infinity: never drop a difference for its conditioning)");
}

AndersonMixer::AndersonMixer(AndersonParams p) : p_(p) {
  validate(p_);
}

void AndersonMixer::reset(std::size_t n, std::size_t block) {
  require(block >= 1 && n % block == 0, "Anderson block length", block,
          ::electrodem::detail::concat(">= 1 and dividing the vector length ", n).c_str());
  n_ = n;
  block_ = block;
  const auto m = static_cast<std::size_t>(p_.window);
  dF_.resize(m * n);
  dG_.resize(m * n);
  fPrev_.resize(n);
  gPrev_.resize(n);
  f_.resize(n);
  H_.assign(m * m, 0.0);
  clearWindow();
  havePrev_ = false;
  fNorm_ = fPrevNorm_ = 0.0;
}

void AndersonMixer::clearWindow() {
  cols_ = 0;
  lastMixed_ = false;
}

void AndersonMixer::dropOldest() {
  // Columns are stored oldest first; shifting m <= 16 columns costs less than one sweep.
  const std::size_t n = n_;
  const auto m = static_cast<std::size_t>(p_.window);
  const auto cols = static_cast<std::size_t>(cols_);
  std::copy(dF_.begin() + static_cast<std::ptrdiff_t>(n), dF_.begin() + cols * n, dF_.begin());
  std::copy(dG_.begin() + static_cast<std::ptrdiff_t>(n), dG_.begin() + cols * n, dG_.begin());
  for (std::size_t a = 1; a < cols; ++a)
    for (std::size_t c = 1; c < cols; ++c) H_[(a - 1) * m + (c - 1)] = H_[a * m + c];
  --cols_;
}

void AndersonMixer::dots(std::span<const double* const> a, std::span<const double* const> b,
                         std::span<double> out, const AndersonReduction& reduction) {
  const std::size_t blocks = n_ / block_, k = a.size();
  sums_.assign(k, ExactSum{});
  for (std::size_t blk = 0; blk < blocks; ++blk) {
    if (!reduction.counted.empty() && !reduction.counted[blk]) continue;
    const std::size_t first = blk * block_;
    for (std::size_t d = 0; d < k; ++d) {
      double s = 0.0;
      for (std::size_t i = first; i < first + block_; ++i) s += a[d][i] * b[d][i];
      sums_[d].add(s);
    }
  }
  if (reduction.reduce) reduction.reduce(sums_);
  for (std::size_t d = 0; d < k; ++d) out[d] = sums_[d].value();
}

AndersonMixer::Outcome AndersonMixer::next(std::span<double> x, std::span<const double> g,
                                           const AndersonReduction& reduction) {
  require(x.size() == n_ && g.size() == n_, "Anderson vector length", x.size(),
          "the length given to reset()");
  require(reduction.counted.empty() || reduction.counted.size() == n_ / block_,
          "Anderson counted flags", reduction.counted.size(), "one per block, or none");
  const std::size_t n = n_;
  const auto m = static_cast<std::size_t>(p_.window);
  for (std::size_t i = 0; i < n; ++i) f_[i] = g[i] - x[i];
  {
    const double* f = f_.data();
    double ff = 0.0;
    dots({&f, 1}, {&f, 1}, {&ff, 1}, reduction);
    fNorm_ = std::sqrt(ff);
  }

  // Safeguard: the last mixed iterate made the residual worse than the iterate it came from.
  // Its image is not trusted; go on from the previous image (the plain iteration's choice)
  // with an empty window. The previous point stays the base of the next difference.
  if (p_.safeguard && lastMixed_ && !(fNorm_ <= fPrevNorm_)) {
    std::copy(gPrev_.begin(), gPrev_.end(), x.begin());
    clearWindow();
    ++fallbacks_;
    return Outcome::Fallback;
  }

  if (havePrev_) {
    if (cols_ == p_.window) dropOldest();
    double* df = dF_.data() + static_cast<std::size_t>(cols_) * n;
    double* dg = dG_.data() + static_cast<std::size_t>(cols_) * n;
    for (std::size_t i = 0; i < n; ++i) {
      df[i] = f_[i] - fPrev_[i];
      dg[i] = g[i] - gPrev_[i];
    }
    ++cols_;
  }
  const bool added = havePrev_;
  std::copy(f_.begin(), f_.end(), fPrev_.begin());
  std::copy(g.begin(), g.end(), gPrev_.begin());
  fPrevNorm_ = fNorm_;
  havePrev_ = true;

  // The normal equations of the small least-squares problem: H = dF^T dF, b = dF^T f. H is
  // kept between calls: only the new column's row is new (with b, one reduction).
  const auto cols = static_cast<std::size_t>(cols_);
  constexpr std::size_t kMaxDots = 2 * 16; // the window is at most 16 (validate)
  std::array<const double*, kMaxDots> left{}, right{};
  std::array<double, kMaxDots> products{};
  std::size_t count = 0;
  for (std::size_t c = 0; c < cols; ++c, ++count) {
    left[count] = dF_.data() + c * n;
    right[count] = f_.data();
  }
  if (added)
    for (std::size_t c = 0; c < cols; ++c, ++count) {
      left[count] = dF_.data() + (cols - 1) * n;
      right[count] = dF_.data() + c * n;
    }
  dots(std::span(left).first(count), std::span(right).first(count),
       std::span(products).first(count), reduction);
  const std::span<const double> bAll = std::span(products).first(cols);
  if (added)
    for (std::size_t c = 0; c < cols; ++c)
      H_[(cols - 1) * m + c] = H_[c * m + cols - 1] = products[cols + c];

  Eigen::VectorXd gamma;
  while (cols_ > 0) {
    const int k = cols_;
    // The window's newest k columns: after drops, the last k of the ones b was taken over.
    const std::size_t skip = cols - static_cast<std::size_t>(k);
    Eigen::MatrixXd H(k, k);
    Eigen::VectorXd b(k);
    for (int a = 0; a < k; ++a) {
      b(a) = bAll[skip + static_cast<std::size_t>(a)];
      for (int c = 0; c < k; ++c)
        H(a, c) = H_[static_cast<std::size_t>(a) * m + static_cast<std::size_t>(c)];
    }
    // Conditioning: nearly dependent differences make gamma large and meaningless; drop the
    // oldest (the least relevant to the current iterate) until the rest is well posed.
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(H, Eigen::EigenvaluesOnly);
    const double lo = eig.eigenvalues().minCoeff(), hi = eig.eigenvalues().maxCoeff();
    if (!(hi > 0.0) || !std::isfinite(hi)) {
      clearWindow(); // zero or non-finite differences carry no information
      break;
    }
    if (k > 1 && !(lo > 0.0 && hi / lo <= p_.maxCondition)) {
      dropOldest();
      ++dropped_;
      continue;
    }
    const double lambda = p_.regularization * H.trace() / k;
    H.diagonal().array() += lambda;
    gamma = H.ldlt().solve(b);
    if (!gamma.allFinite()) clearWindow();
    break;
  }

  if (cols_ == 0) {
    std::copy(g.begin(), g.end(), x.begin());
    lastMixed_ = false;
    return Outcome::Plain;
  }
  for (std::size_t i = 0; i < n; ++i) {
    double s = g[i];
    for (int c = 0; c < cols_; ++c) s -= dG_[static_cast<std::size_t>(c) * n + i] * gamma(c);
    x[i] = s;
  }
  lastMixed_ = true;
  return Outcome::Mixed;
}

} // namespace electrodem
