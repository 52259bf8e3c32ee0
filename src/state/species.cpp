#include "electrodem/state/species.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/force/models/dissipation.hpp"

#include <cmath>

namespace electrodem {

namespace {
void requireNonNegative(double v, const std::string& species, const char* key) {
  require(std::isfinite(v) && v >= 0.0, ("species '" + species + "': " + key).c_str(), v,
          "finite and >= 0");
}
} // namespace

void SpeciesTable::validate(const Species& s) {
  require(std::isfinite(s.density) && s.density > 0.0,
          ("species '" + s.name + "': density").c_str(), s.density, "finite and > 0");
  require(std::isfinite(s.pp) && s.pp > 0.0, ("species '" + s.name + "': pp").c_str(), s.pp,
          "finite and > 0");
  require(std::isfinite(s.pb) && s.pb > 0.0, ("species '" + s.name + "': pb").c_str(), s.pb,
          "finite and > 0");
  require(std::isfinite(s.poisson) && s.poisson > -1.0 && s.poisson < 0.5,
          ("species '" + s.name + "': poisson").c_str(), s.poisson, "in (-1, 0.5)");
  requireNonNegative(s.kp0, s.name, "kp0");
  requireNonNegative(s.damping, s.name, "damping");
  requireNonNegative(s.kf, s.name, "kf");
  requireNonNegative(s.muS, s.name, "mu_s");
  requireNonNegative(s.muD, s.name, "mu_d");
  requireNonNegative(s.knb, s.name, "knb");
  requireNonNegative(s.ktb, s.name, "ktb");
  requireNonNegative(s.kt, s.name, "kt");
  requireNonNegative(s.muR, s.name, "mu_r");
  require(std::isfinite(s.youngs) && s.youngs > 0.0, ("species '" + s.name + "': youngs").c_str(),
          s.youngs, "finite and > 0");
  require(std::isfinite(s.conductivity) && s.conductivity > 0.0,
          ("species '" + s.name + "': conductivity").c_str(), s.conductivity, "finite and > 0");
  require(std::isfinite(s.restitution) && s.restitution > 0.0 && s.restitution <= 1.0,
          ("species '" + s.name + "': restitution").c_str(), s.restitution, "in (0, 1]");
}

std::size_t SpeciesTable::add(const Species& s) {
  validate(s);
  species_.push_back(s);
  // The new row: (n, 0), ..., (n, n).
  const std::size_t n = species_.size() - 1;
  for (std::size_t b = 0; b <= n; ++b) pairs_.push_back(combine(species_[n], species_[b]));
  return n;
}

void SpeciesTable::setPair(std::size_t a, std::size_t b, const PairParams& p) {
  require(a < species_.size() && b < species_.size(), "species pair index", std::max(a, b),
          "an existing species id");
  PairParams& q = a >= b ? pairs_[a * (a + 1) / 2 + b] : pairs_[b * (b + 1) / 2 + a];
  q = p;
  q.tsujiAlpha = tsujiAlpha(p.restitution);
}

PairParams SpeciesTable::combine(const Species& a, const Species& b) {
  auto mean = [](double x, double y) { return 0.5 * (x + y); };
  const double invE =
      (1.0 - a.poisson * a.poisson) / a.youngs + (1.0 - b.poisson * b.poisson) / b.youngs;
  const double invG = 2.0 * (2.0 - a.poisson) * (1.0 + a.poisson) / a.youngs +
                      2.0 * (2.0 - b.poisson) * (1.0 + b.poisson) / b.youngs;
  const double restitution = mean(a.restitution, b.restitution);
  return {.pp = mean(a.pp, b.pp),
          .damping = mean(a.damping, b.damping),
          .kf = mean(a.kf, b.kf),
          .muS = mean(a.muS, b.muS),
          .muD = mean(a.muD, b.muD),
          .knb = mean(a.knb, b.knb),
          .pb = mean(a.pb, b.pb),
          .ktb = mean(a.ktb, b.ktb),
          .kt = mean(a.kt, b.kt),
          .youngsStar = 1.0 / invE,
          .shearStar = 1.0 / invG,
          .restitution = restitution,
          .muR = mean(a.muR, b.muR),
          .tsujiAlpha = tsujiAlpha(restitution)};
}

} // namespace electrodem
