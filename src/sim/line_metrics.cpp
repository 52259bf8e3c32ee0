#include "electrodem/sim/line_metrics.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/sim/deposit.hpp"
#include "electrodem/sim/nozzle_path.hpp"
#include "electrodem/state/particles.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

namespace electrodem {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// The outer crossings of `level` of the profile (w, h) around index p (h[p] >= level), walking
/// out over the contiguous bins at or above the level and interpolating linearly between the
/// last bin inside and the first below (docs/printing.md "Width"). NaN values are skipped.
/// A profile still above the level at its end gives that end's w.
std::pair<double, double> crossings(const std::vector<double>& w, const std::vector<double>& h,
                                    std::size_t p, double level) {
  auto edge = [&](int step) {
    std::size_t in = p; // the last bin at or above the level
    for (std::size_t k = p;;) {
      if (step < 0 ? k == 0 : k + 1 == w.size()) return w[in];
      k = step < 0 ? k - 1 : k + 1;
      if (std::isnan(h[k])) continue;
      if (h[k] < level) return w[k] + (level - h[k]) * (w[in] - w[k]) / (h[in] - h[k]);
      in = k;
    }
  };
  return {edge(-1), edge(+1)};
}

/// The population standard deviation of the finite values; NaN for fewer than two.
double spread(const std::vector<double>& x) {
  double sum = 0.0;
  std::size_t n = 0;
  for (const double v : x)
    if (std::isfinite(v)) {
      sum += v;
      ++n;
    }
  if (n < 2) return kNaN;
  const double mean = sum / static_cast<double>(n);
  double ss = 0.0;
  for (const double v : x)
    if (std::isfinite(v)) ss += (v - mean) * (v - mean);
  return std::sqrt(ss / static_cast<double>(n));
}

} // namespace

std::optional<LineTrack> lineTrackOf(const NozzlePath& path, double start, double stop, double t) {
  if (path.kind != NozzlePath::Kind::Line) return std::nullopt;
  LineTrack track{.direction = path.direction, .point = path.origin, .passed = std::nullopt};
  // Before the feed opens the range is empty (one point twice): no metrics yet.
  const double end = std::clamp(t, start, std::max(start, stop));
  track.passed = std::pair{path.position(start), path.position(end)};
  return track;
}

LineMetrics computeLine(const DepositMetrics& m, const ParticleStore& particles,
                        const LineTrack& track, const LineOptions& o) {
  require(o.fraction > 0.0 && o.fraction < 1.0, "line metrics: fraction", o.fraction, "in (0, 1)");
  require(std::isfinite(o.sliceLength) && o.sliceLength >= 0.0, "line metrics: slice length",
          o.sliceLength, "finite and >= 0");
  require(std::isfinite(o.trim) && o.trim >= 0.0, "line metrics: trim", o.trim, "finite and >= 0");
  require(std::isfinite(o.binWidth) && o.binWidth >= 0.0, "line metrics: bin width", o.binWidth,
          "finite and >= 0");
  const double dn = norm(track.direction);
  require(std::isfinite(dn) && dn > 0.0, "line metrics: track direction", dn,
          "finite and not all 0");
  require(isFinite(track.point), "line metrics: track point", track.point.x, "finite");
  LineMetrics r;
  r.fraction = o.fraction;
  r.peak = r.peakW = r.leftEdge = r.rightEdge = r.width = r.centreOffset = kNaN;
  r.meanThickness = r.thicknessCv = r.crossSection = r.oversprayFraction = kNaN;
  r.lerLeft = r.lerRight = r.ler = r.ler3Sigma = r.centreWander = kNaN;
  if (!m.hasSubstrate) return r;
  const Vec3& n = m.planeNormal;
  // The direction projected onto the plane; along the normal there is no track.
  const Vec3 d = track.direction / dn;
  const Vec3 t = d - dot(d, n) * n;
  require(norm(t) > 1e-9, "line metrics: track direction's part in the substrate plane", norm(t),
          "> 1e-9 of its length (a direction not normal to the substrate)");
  r.along = t / norm(t);
  r.across = cross(r.along, n); // to the right of travel, seen from the deposit side
  r.origin = track.point - dot(track.point - m.planeOrigin, n) * n;
  const Vec3 rel = r.origin - m.planeOrigin;
  r.originU = dot(rel, m.planeU);
  r.originV = dot(rel, m.planeV);
  r.alongU = dot(r.along, m.planeU);
  r.alongV = dot(r.along, m.planeV);
  r.acrossU = dot(r.across, m.planeU);
  r.acrossV = dot(r.across, m.planeV);

  const HeightMap& map = m.map;
  if (map.height.empty() || !(map.h > 0.0)) return r;
  const double h = map.h;
  // Track coordinates of a plane point (u, v).
  auto sw = [&](double u, double v) {
    const double du = u - r.originU, dv = v - r.originV;
    return std::pair{du * r.alongU + dv * r.alongV, du * r.acrossU + dv * r.acrossV};
  };
  // The map rectangle's extent in s and w.
  double sMin = std::numeric_limits<double>::infinity(), sMax = -sMin, wMin = sMin, wMax = -sMin;
  for (const double u : {map.u0, map.u0 + static_cast<double>(map.nu) * h})
    for (const double v : {map.v0, map.v0 + static_cast<double>(map.nv) * h}) {
      const auto [s, w] = sw(u, v);
      sMin = std::min(sMin, s);
      sMax = std::max(sMax, s);
      wMin = std::min(wMin, w);
      wMax = std::max(wMax, w);
    }
  // The along-track range: where the nozzle passed, else the covered cells' extent.
  double lo = 0.0, hi = 0.0;
  if (track.passed) {
    require(isFinite(track.passed->first) && isFinite(track.passed->second),
            "line metrics: the nozzle's range", track.passed->second.x, "finite");
    lo = dot(track.passed->first - r.origin, r.along);
    hi = dot(track.passed->second - r.origin, r.along);
    if (lo > hi) std::swap(lo, hi);
  } else {
    lo = std::numeric_limits<double>::infinity();
    hi = -lo;
    for (std::size_t iv = 0; iv < map.nv; ++iv)
      for (std::size_t iu = 0; iu < map.nu; ++iu) {
        if (!map.covered[iu + map.nu * iv]) continue;
        const double s = sw(map.u0 + (static_cast<double>(iu) + 0.5) * h,
                            map.v0 + (static_cast<double>(iv) + 0.5) * h)
                             .first;
        lo = std::min(lo, s);
        hi = std::max(hi, s);
      }
  }
  // Within the map (nothing is deposited beyond it): what the deposit has not reached yet is
  // left out, and the range's size stays bounded.
  r.sLo = std::max(lo, sMin) + o.trim;
  r.sHi = std::min(hi, sMax) - o.trim;
  r.binWidth = std::max(o.binWidth, h); // a narrower bin could hold no cell centre
  r.sliceLength = o.sliceLength > 0.0 ? std::max(o.sliceLength, h) : 4.0 * h;
  if (!(r.sHi > r.sLo)) return r;

  // Bins of w centred on k b, k in [k0, k1], two beyond the map on each side (zero height
  // there: every profile falls below the level inside the bins).
  const double b = r.binWidth;
  const auto k0 = static_cast<long>(std::floor(wMin / b + 0.5)) - 2;
  const auto k1 = static_cast<long>(std::floor(wMax / b + 0.5)) + 2;
  const auto nb = static_cast<std::size_t>(k1 - k0 + 1);
  r.slices = static_cast<std::size_t>(std::floor((r.sHi - r.sLo) / r.sliceLength));
  const std::size_t ns = r.slices;
  // Per bin (and per slice and bin): the sum of heights and the count of the lattice of cell
  // centres inside, extended beyond the map with zero height, so each bin's mean is over the
  // same area of the plane whatever the track's angle to the grid (docs/printing.md).
  std::vector<double> sum(nb, 0.0), sliceSum(ns * nb, 0.0);
  std::vector<std::size_t> count(nb, 0), sliceCount(ns * nb, 0);
  // The lattice indices covering the range x [wMin - 2b, wMax + 2b] in (u, v).
  double uLo = std::numeric_limits<double>::infinity(), uHi = -uLo, vLo = uLo, vHi = -uLo;
  for (const double s : {r.sLo, r.sHi})
    for (const double w : {static_cast<double>(k0) * b - b, static_cast<double>(k1) * b + b}) {
      const auto [u, v] = r.uvOf(s, w);
      uLo = std::min(uLo, u);
      uHi = std::max(uHi, u);
      vLo = std::min(vLo, v);
      vHi = std::max(vHi, v);
    }
  const auto iu0 = static_cast<long>(std::floor((uLo - map.u0) / h - 0.5));
  const auto iu1 = static_cast<long>(std::ceil((uHi - map.u0) / h - 0.5));
  const auto iv0 = static_cast<long>(std::floor((vLo - map.v0) / h - 0.5));
  const auto iv1 = static_cast<long>(std::ceil((vHi - map.v0) / h - 0.5));
  const auto nu = static_cast<long>(map.nu), nv = static_cast<long>(map.nv);
  for (long iv = iv0; iv <= iv1; ++iv)
    for (long iu = iu0; iu <= iu1; ++iu) {
      const auto [s, w] = sw(map.u0 + (static_cast<double>(iu) + 0.5) * h,
                             map.v0 + (static_cast<double>(iv) + 0.5) * h);
      if (s < r.sLo || s >= r.sHi) continue;
      const long k = static_cast<long>(std::floor(w / b + 0.5));
      if (k < k0 || k > k1) continue;
      const bool inMap = iu >= 0 && iu < nu && iv >= 0 && iv < nv;
      const double height =
          inMap ? map.height[static_cast<std::size_t>(iu + nu * iv)] : 0.0; // 0: uncovered
      const auto bin = static_cast<std::size_t>(k - k0);
      sum[bin] += height;
      ++count[bin];
      const auto j = static_cast<std::size_t>(std::floor((s - r.sLo) / r.sliceLength));
      if (j < ns) {
        sliceSum[j * nb + bin] += height;
        ++sliceCount[j * nb + bin];
      }
    }

  r.profileW.resize(nb);
  r.profileH.resize(nb);
  std::size_t p = 0;
  for (std::size_t k = 0; k < nb; ++k) {
    r.profileW[k] = static_cast<double>(k0 + static_cast<long>(k)) * b;
    r.profileH[k] = count[k] > 0 ? sum[k] / static_cast<double>(count[k]) : kNaN;
    const double hk = r.profileH[k];
    if (!std::isnan(hk) && (std::isnan(r.profileH[p]) || hk > r.profileH[p])) p = k;
  }
  if (!(r.profileH[p] > 0.0)) return r; // nothing deposited in the range
  r.valid = true;
  r.peak = r.profileH[p];
  r.peakW = r.profileW[p];
  const double level = o.fraction * r.peak;
  std::tie(r.leftEdge, r.rightEdge) = crossings(r.profileW, r.profileH, p, level);
  r.width = r.rightEdge - r.leftEdge;
  r.centreOffset = 0.5 * (r.leftEdge + r.rightEdge);
  double inside = 0.0, all = 0.0;
  std::size_t inBins = 0;
  std::vector<double> band;
  for (std::size_t k = 0; k < nb; ++k) {
    if (std::isnan(r.profileH[k])) continue;
    all += r.profileH[k] * b;
    if (r.profileW[k] >= r.leftEdge && r.profileW[k] <= r.rightEdge) {
      inside += r.profileH[k];
      ++inBins;
      band.push_back(r.profileH[k]);
    }
  }
  r.crossSection = all;
  r.meanThickness = inBins > 0 ? inside / static_cast<double>(inBins) : kNaN;
  r.thicknessCv = spread(band) / r.meanThickness;

  // Per slice: the mean height inside the band, and its own edges at the track's level
  // around its largest value inside the band (none: the slice does not reach the level).
  r.sliceS.resize(ns);
  r.sliceH.assign(ns, kNaN);
  r.sliceLeft.assign(ns, kNaN);
  r.sliceRight.assign(ns, kNaN);
  std::vector<double> centre(ns, kNaN), ph(nb);
  for (std::size_t j = 0; j < ns; ++j) {
    r.sliceS[j] = r.sLo + (static_cast<double>(j) + 0.5) * r.sliceLength;
    double in = 0.0;
    std::size_t cells = 0, q = nb;
    for (std::size_t k = 0; k < nb; ++k) {
      const std::size_t c = sliceCount[j * nb + k];
      ph[k] = c > 0 ? sliceSum[j * nb + k] / static_cast<double>(c) : kNaN;
      if (c == 0 || r.profileW[k] < r.leftEdge || r.profileW[k] > r.rightEdge) continue;
      in += sliceSum[j * nb + k];
      cells += c;
      if (q == nb || ph[k] > ph[q]) q = k;
    }
    if (cells > 0) r.sliceH[j] = in / static_cast<double>(cells);
    if (q == nb || !(ph[q] >= level)) continue;
    std::tie(r.sliceLeft[j], r.sliceRight[j]) = crossings(r.profileW, ph, q, level);
    centre[j] = 0.5 * (r.sliceLeft[j] + r.sliceRight[j]);
    ++r.slicesUsed;
  }
  r.lerLeft = spread(r.sliceLeft);
  r.lerRight = spread(r.sliceRight);
  r.ler = 0.5 * (r.lerLeft + r.lerRight);
  r.ler3Sigma = 3.0 * r.ler;
  r.centreWander = spread(centre);

  // Overspray: the deposited mass whose centre projects outside the band (any s).
  for (std::size_t i = 0; i < particles.size() && i < m.deposited.size(); ++i) {
    if (!m.deposited[i]) continue;
    const double w = dot(particles.position(i) - r.origin, r.across);
    r.depositedMass += particles.mass(i);
    if (w < r.leftEdge || w > r.rightEdge) r.outsideMass += particles.mass(i);
  }
  r.oversprayFraction = r.depositedMass > 0.0 ? r.outsideMass / r.depositedMass : kNaN;
  return r;
}

} // namespace electrodem
