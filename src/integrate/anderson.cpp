#include "electrodem/integrate/anderson.hpp"

#include "electrodem/core/error.hpp"

#include <Eigen/Dense>

#include <algorithm>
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

namespace {

// Serial dot product: a fixed summation order, so the mixing weights (and so the run) do not
// depend on the thread count.
double dot(const double* a, const double* b, std::size_t n) {
  double s = 0.0;
  for (std::size_t i = 0; i < n; ++i) s += a[i] * b[i];
  return s;
}

} // namespace

void AndersonMixer::reset(std::size_t n) {
  n_ = n;
  const auto m = static_cast<std::size_t>(p_.window);
  dF_.resize(m * n);
  dG_.resize(m * n);
  fPrev_.resize(n);
  gPrev_.resize(n);
  f_.resize(n);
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
  std::copy(dF_.begin() + static_cast<std::ptrdiff_t>(n), dF_.begin() + cols_ * n, dF_.begin());
  std::copy(dG_.begin() + static_cast<std::ptrdiff_t>(n), dG_.begin() + cols_ * n, dG_.begin());
  --cols_;
}

AndersonMixer::Outcome AndersonMixer::next(std::span<double> x, std::span<const double> g) {
  require(x.size() == n_ && g.size() == n_, "Anderson vector length", x.size(),
          "the length given to reset()");
  const std::size_t n = n_;
  for (std::size_t i = 0; i < n; ++i) f_[i] = g[i] - x[i];
  fNorm_ = std::sqrt(dot(f_.data(), f_.data(), n));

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
  std::copy(f_.begin(), f_.end(), fPrev_.begin());
  std::copy(g.begin(), g.end(), gPrev_.begin());
  fPrevNorm_ = fNorm_;
  havePrev_ = true;

  // The normal equations of the small least-squares problem: H = dF^T dF, b = dF^T f.
  Eigen::VectorXd gamma;
  while (cols_ > 0) {
    const int m = cols_;
    Eigen::MatrixXd H(m, m);
    Eigen::VectorXd b(m);
    for (int a = 0; a < m; ++a) {
      const double* ca = dF_.data() + static_cast<std::size_t>(a) * n;
      b(a) = dot(ca, f_.data(), n);
      for (int c = 0; c <= a; ++c)
        H(a, c) = H(c, a) = dot(ca, dF_.data() + static_cast<std::size_t>(c) * n, n);
    }
    // Conditioning: nearly dependent differences make gamma large and meaningless; drop the
    // oldest (the least relevant to the current iterate) until the rest is well posed.
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(H, Eigen::EigenvaluesOnly);
    const double lo = eig.eigenvalues().minCoeff(), hi = eig.eigenvalues().maxCoeff();
    if (!(hi > 0.0) || !std::isfinite(hi)) {
      clearWindow(); // zero or non-finite differences carry no information
      break;
    }
    if (m > 1 && !(lo > 0.0 && hi / lo <= p_.maxCondition)) {
      dropOldest();
      ++dropped_;
      continue;
    }
    const double lambda = p_.regularization * H.trace() / m;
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
