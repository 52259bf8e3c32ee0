#include "electrodem/force/ewald_slab.hpp"

#include "electrodem/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

namespace electrodem {

namespace {

constexpr double kPi = std::numbers::pi;

double comp(const Vec3& v, int a) {
  return PeriodicBox::component(v, a);
}

/// e^{i n g x} for n = 0 ... nmax (by repeated multiplication: one sincos per axis).
void phases(double gx, int nmax, std::vector<std::complex<double>>& out) {
  out.resize(static_cast<std::size_t>(nmax) + 1);
  const std::complex<double> step(std::cos(gx), std::sin(gx));
  out[0] = 1.0;
  for (int n = 1; n <= nmax; ++n) out[static_cast<std::size_t>(n)] = out[n - 1] * step;
}

std::complex<double> phase(const std::vector<std::complex<double>>& p, int n) {
  return n >= 0 ? p[static_cast<std::size_t>(n)] : std::conj(p[static_cast<std::size_t>(-n)]);
}

} // namespace

void EwaldSlab::prepare(const PeriodicBox& box, std::span<const Vec3> sources,
                        std::span<const double> q, double accuracy, double slabFactor) {
  require(sources.size() == q.size(), "Ewald source charges", q.size(), "one per source");
  require(accuracy > 0.0 && accuracy < 1.0, "Ewald accuracy", accuracy, "in (0, 1)");
  require(slabFactor >= 2.0, "Ewald slab factor", slabFactor, ">= 2");
  int periodicCount = 0;
  for (int a = 0; a < 3; ++a) {
    periodic_[static_cast<std::size_t>(a)] = box.axes[static_cast<std::size_t>(a)];
    if (box.axes[static_cast<std::size_t>(a)])
      ++periodicCount;
    else
      p_.slabAxis = a;
  }
  require(periodicCount == 2, "periodic axes of the Ewald slab", periodicCount,
          "exactly 2 (the third is the slab's)");
  src_ = sources;
  q_ = q;
  const int s = p_.slabAxis;
  double lo = 0.0, hi = 0.0, total = 0.0, scale = 0.0;
  for (std::size_t j = 0; j < sources.size(); ++j) {
    const double x = comp(sources[j], s);
    lo = j == 0 ? x : std::min(lo, x);
    hi = j == 0 ? x : std::max(hi, x);
    total += q[j];
    scale += std::abs(q[j]);
  }
  require(std::abs(total) <= 1e-12 * scale, "total charge of the Ewald slab's sources", total,
          "0 (neutral: a grounded substrate's images make it so)");
  double minPeriod = 0.0;
  for (int a = 0; a < 3; ++a) {
    if (a == s) continue;
    p_.length[static_cast<std::size_t>(a)] = box.length(a);
    minPeriod = minPeriod == 0.0 ? box.length(a) : std::min(minPeriod, box.length(a));
  }
  // The slab's cell: slabFactor times the extent, and a gap between the copies of at least
  // L ln(1 / accuracy) / (2 pi): the copies couple beyond their dipoles (which the
  // Yeh-Berkowitz term removes) through the in-plane modes, |k| >= 2 pi / L, which decay
  // as exp(-|k| gap) across it.
  const double logA = -std::log(accuracy);
  const double extent = hi - lo;
  p_.length[static_cast<std::size_t>(s)] =
      std::max(slabFactor * extent, extent + minPeriod * logA / (2.0 * kPi));
  origin_ = lo;
  p_.volume = p_.length[0] * p_.length[1] * p_.length[2];
  p_.cutoff = 0.5 * minPeriod;
  p_.alpha = std::sqrt(logA) / p_.cutoff;
  const double kmax = 2.0 * p_.alpha * std::sqrt(logA);
  for (int a = 0; a < 3; ++a)
    p_.nmax[static_cast<std::size_t>(a)] =
        static_cast<int>(std::ceil(kmax * p_.length[static_cast<std::size_t>(a)] / (2.0 * kPi)));
  // The half space: n0 > 0, or n0 = 0 and n1 > 0, or n0 = n1 = 0 and n2 > 0.
  k_.clear();
  n_.clear();
  weight_.clear();
  const auto& nm = p_.nmax;
  for (int a = 0; a <= nm[0]; ++a)
    for (int b = a == 0 ? 0 : -nm[1]; b <= nm[1]; ++b)
      for (int c = (a == 0 && b == 0) ? 1 : -nm[2]; c <= nm[2]; ++c) {
        const Vec3 k{2.0 * kPi * a / p_.length[0], 2.0 * kPi * b / p_.length[1],
                     2.0 * kPi * c / p_.length[2]};
        const double k2 = norm2(k);
        if (k2 > kmax * kmax) continue;
        k_.push_back(k);
        n_.push_back({a, b, c});
        weight_.push_back(2.0 * (4.0 * kPi / p_.volume) *
                          std::exp(-k2 / (4.0 * p_.alpha * p_.alpha)) / k2);
      }
  p_.waveVectors = k_.size();
  cosSum_.assign(k_.size(), 0.0);
  sinSum_.assign(k_.size(), 0.0);
  std::array<std::vector<std::complex<double>>, 3> ph;
  dipole_ = 0.0;
  for (std::size_t j = 0; j < sources.size(); ++j) {
    if (q[j] == 0.0) continue;
    for (int a = 0; a < 3; ++a)
      phases(2.0 * kPi * comp(sources[j], a) / p_.length[static_cast<std::size_t>(a)],
             nm[static_cast<std::size_t>(a)], ph[static_cast<std::size_t>(a)]);
    for (std::size_t m = 0; m < k_.size(); ++m) {
      const std::complex<double> e =
          phase(ph[0], n_[m][0]) * phase(ph[1], n_[m][1]) * phase(ph[2], n_[m][2]);
      cosSum_[m] += q[j] * e.real();
      sinSum_[m] += q[j] * e.imag();
    }
    dipole_ += q[j] * (comp(sources[j], s) - origin_);
  }
}

Vec3 EwaldSlab::field(const Vec3& r, std::ptrdiff_t self) const {
  Vec3 e;
  // Real space: minimum image along the periodic axes, within r_c.
  const double rc2 = p_.cutoff * p_.cutoff, a = p_.alpha;
  const double twoOverSqrtPi = 2.0 / std::sqrt(kPi);
  for (std::size_t j = 0; j < src_.size(); ++j) {
    if (static_cast<std::ptrdiff_t>(j) == self || q_[j] == 0.0) continue;
    Vec3 d = r - src_[j];
    for (int ax = 0; ax < 3; ++ax) {
      if (!periodic_[static_cast<std::size_t>(ax)]) continue;
      const double L = p_.length[static_cast<std::size_t>(ax)];
      double& c = ax == 0 ? d.x : ax == 1 ? d.y : d.z;
      c -= L * std::round(c / L);
    }
    const double d2 = norm2(d);
    if (d2 >= rc2 || d2 == 0.0) continue;
    const double dist = std::sqrt(d2);
    const double g = std::erfc(a * dist) + twoOverSqrtPi * a * dist * std::exp(-a * a * d2);
    e += (q_[j] * g / (d2 * dist)) * d;
  }
  // Reciprocal space: sum_k w_k k [sin(k.r) C_k - cos(k.r) S_k]. The phase tables are kept
  // per thread: field() runs once per particle and evaluation, without allocating.
  thread_local std::array<std::vector<std::complex<double>>, 3> ph;
  for (int ax = 0; ax < 3; ++ax)
    phases(2.0 * kPi * comp(r, ax) / p_.length[static_cast<std::size_t>(ax)],
           p_.nmax[static_cast<std::size_t>(ax)], ph[static_cast<std::size_t>(ax)]);
  for (std::size_t m = 0; m < k_.size(); ++m) {
    const std::complex<double> p =
        phase(ph[0], n_[m][0]) * phase(ph[1], n_[m][1]) * phase(ph[2], n_[m][2]);
    e += (weight_[m] * (p.imag() * cosSum_[m] - p.real() * sinSum_[m])) * k_[m];
  }
  // Yeh-Berkowitz: the copies' dipoles along the slab axis, -(4 pi / V) M.
  const double slab = -(4.0 * kPi / p_.volume) * dipole_;
  (p_.slabAxis == 0 ? e.x : p_.slabAxis == 1 ? e.y : e.z) += slab;
  return e;
}

} // namespace electrodem
