#include "electrodem/sim/deposit.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/geometry/wall.hpp"
#include "electrodem/sim/observables.hpp"
#include "electrodem/system/system.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>

namespace electrodem {

namespace {

/// An orthonormal frame (u, v, n) of the plane: u is the coordinate axis least aligned with n,
/// made normal to it, so a substrate z = const gets u = x, v = y.
void planeFrame(const Vec3& normal, Vec3& u, Vec3& v, Vec3& n) {
  n = normal / norm(normal);
  const double ax = std::abs(n.x), ay = std::abs(n.y), az = std::abs(n.z);
  const Vec3 a = ax <= ay && ax <= az ? Vec3{1, 0, 0} : (ay <= az ? Vec3{0, 1, 0} : Vec3{0, 0, 1});
  u = a - dot(a, n) * n;
  u = u / norm(u);
  v = cross(n, u);
}

/// The mass fractions of the deposit (the attached particles) against the feed and the
/// transfer efficiencies (docs/analysis.md "Transfer efficiency", "Mass fractions"); an empty
/// feed: the present masses.
void composition(DepositMetrics& m, const std::vector<double>& feed) {
  const std::size_t ns = m.attachedMass.size();
  m.feedMass = feed;
  if (m.feedMass.empty()) {
    m.feedMass.assign(ns, 0.0);
    for (std::size_t sp = 0; sp < ns; ++sp)
      m.feedMass[sp] = m.attachedMass[sp] + m.inFlightMass[sp];
  }
  const double dep = m.attachedMassTotal();
  const double fed = std::accumulate(m.feedMass.begin(), m.feedMass.end(), 0.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto ratio = [&](double a, double b) { return b > 0.0 ? a / b : nan; };
  m.totalTransferEfficiency = ratio(dep, fed);
  m.transferEfficiency.assign(ns, nan);
  m.depositMassFraction.assign(ns, 0.0);
  m.feedMassFraction.assign(ns, 0.0);
  m.enrichment.assign(ns, nan);
  m.depositRatioToFirst.assign(ns, nan);
  m.feedRatioToFirst.assign(ns, nan);
  for (std::size_t sp = 0; sp < ns; ++sp) {
    m.transferEfficiency[sp] = ratio(m.attachedMass[sp], m.feedMass[sp]);
    if (dep > 0.0) m.depositMassFraction[sp] = m.attachedMass[sp] / dep;
    if (fed > 0.0) m.feedMassFraction[sp] = m.feedMass[sp] / fed;
    if (dep > 0.0) m.enrichment[sp] = ratio(m.depositMassFraction[sp], m.feedMassFraction[sp]);
    m.depositRatioToFirst[sp] = ratio(m.attachedMass[sp], m.attachedMass[0]);
    m.feedRatioToFirst[sp] = ratio(m.feedMass[sp], m.feedMass[0]);
  }
}

std::size_t sum(const std::vector<std::size_t>& v) {
  return std::accumulate(v.begin(), v.end(), std::size_t{0});
}
double sum(const std::vector<double>& v) {
  return std::accumulate(v.begin(), v.end(), 0.0);
}

} // namespace

void setFeed(DepositMetrics& m, const std::vector<double>& feedMass) {
  if (feedMass.size() == m.depositedMass.size()) composition(m, feedMass);
}

std::size_t DepositMetrics::depositedTotal() const {
  return sum(depositedCount);
}
std::size_t DepositMetrics::attachedTotal() const {
  return sum(attachedCount);
}
std::size_t DepositMetrics::inFlightTotal() const {
  return sum(inFlightCount);
}
double DepositMetrics::depositedMassTotal() const {
  return sum(depositedMass);
}
double DepositMetrics::attachedMassTotal() const {
  return sum(attachedMass);
}

double DepositMetrics::depositedFraction() const {
  const double all = static_cast<double>(attachedTotal() + inFlightTotal() + lost.value_or(0));
  return all > 0.0 ? static_cast<double>(depositedTotal()) / all
                   : std::numeric_limits<double>::quiet_NaN();
}

double DepositMetrics::attachedFraction() const {
  const double all = static_cast<double>(attachedTotal() + inFlightTotal() + lost.value_or(0));
  return all > 0.0 ? static_cast<double>(attachedTotal()) / all
                   : std::numeric_limits<double>::quiet_NaN();
}

std::vector<std::uint8_t> depositedFlags(const System& sys, double gap,
                                         std::span<const std::uint8_t> counted) {
  const ParticleStore& s = sys.particles();
  const std::size_t n = s.size();
  const auto& walls = sys.forceField().model().walls;
  const auto counts = [&](std::size_t i) { return counted.empty() || counted[i] != 0; };
  // Deposited: resting on a wall, i.e. the surface within gap * R of it (the sphere grown by
  // that much touches it, docs/model.md §7; any wall shape of docs/substrates.md), or bonded to
  // one (a bond on any feature of a mesh too).
  std::vector<std::uint8_t> deposited(n, 0);
  for (const auto& [key, entry] : sys.history().walls())
    if (entry.bonded && (key >> 32) < n && counts(static_cast<std::size_t>(key >> 32)))
      deposited[static_cast<std::size_t>(key >> 32)] = 1;
  for (std::size_t i = 0; i < n; ++i) {
    if (!counts(i)) continue;
    const double grown = s.radius(i) * (1.0 + gap);
    for (std::size_t w = 0; w < walls.size() && !deposited[i]; ++w)
      deposited[i] = touchesWall(s.position(i), grown, walls[w]) ? 1 : 0;
  }
  return deposited;
}

DepositFlags depositFlags(const System& sys, const StateAnalysis& analysis, double gap) {
  const std::size_t n = sys.particles().size();
  // Attached: a cluster of analyze() (contacts and bonds, walls excluded) that holds a
  // deposited particle.
  DepositFlags f;
  f.deposited = depositedFlags(sys, gap);
  std::vector<std::uint8_t> heldCluster(analysis.clusters.sizes.size(), 0);
  for (std::size_t i = 0; i < n; ++i)
    if (f.deposited[i]) heldCluster[analysis.clusters.id[i]] = 1;
  f.attached.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) f.attached[i] = heldCluster[analysis.clusters.id[i]];
  return f;
}

DepositMetrics computeDeposit(const System& sys, const DepositOptions& options) {
  return computeDeposit(sys, analyze(sys), options);
}

namespace {

/// The deposited and attached flags and, per species, the deposited, attached and in-flight
/// counts and masses (docs/analysis.md "Deposited, attached, in flight"), the bonded fraction
/// and the largest overlap.
void perSpeciesMass(const System& sys, const StateAnalysis& analysis, double gap,
                    DepositMetrics& m) {
  const ParticleStore& s = sys.particles();
  const std::size_t n = s.size();
  const std::size_t nSpecies = sys.forceField().species().size();
  for (auto* counts : {&m.depositedCount, &m.attachedCount, &m.inFlightCount})
    counts->assign(nSpecies, 0);
  for (auto* masses : {&m.depositedMass, &m.attachedMass, &m.inFlightMass})
    masses->assign(nSpecies, 0.0);
  m.largestOverlap = analysis.summary.largestEps;
  if (n > 0) {
    const auto bonded = static_cast<std::size_t>(std::count_if(
        analysis.bondCount.begin(), analysis.bondCount.end(), [](auto c) { return c > 0; }));
    m.bondedFraction = static_cast<double>(bonded) / static_cast<double>(n);
  }
  DepositFlags f = depositFlags(sys, analysis, gap);
  m.deposited = std::move(f.deposited);
  m.attached = std::move(f.attached);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t sp = s.species(i);
    if (m.deposited[i]) {
      m.depositedCount[sp] += 1;
      m.depositedMass[sp] += s.mass(i);
    }
    (m.attached[i] ? m.attachedCount : m.inFlightCount)[sp] += 1;
    (m.attached[i] ? m.attachedMass : m.inFlightMass)[sp] += s.mass(i);
  }
}

/// The substrate plane's frame and the nozzle axis's plane coordinates (docs/analysis.md
/// "The substrate plane and its grid", "Footprint": the axis point, else the present centre
/// of mass).
void setPlaneAndAxis(const Plane& plane, const ParticleStore& s, const DepositOptions& options,
                     DepositMetrics& m) {
  planeFrame(plane.normal, m.planeU, m.planeV, m.planeNormal);
  m.planeOrigin = plane.point;
  Vec3 axis;
  if (options.axisPoint) {
    axis = *options.axisPoint;
  } else {
    double mass = 0.0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      axis += s.mass(i) * s.position(i);
      mass += s.mass(i);
    }
    if (mass > 0.0) axis = axis / mass;
  }
  m.axisU = dot(axis - m.planeOrigin, m.planeU);
  m.axisV = dot(axis - m.planeOrigin, m.planeV);
}

/// The grid: the bounding rectangle of the attached particles' projected disks, cells of
/// edge h (docs/analysis.md "The substrate plane and its grid"). False when nothing is
/// deposited (the map is left empty).
bool setGrid(const ParticleStore& s, const DepositOptions& options, DepositMetrics& m) {
  double uLo = std::numeric_limits<double>::infinity(), uHi = -uLo, vLo = uLo, vHi = -uLo;
  double rMin = uLo;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!m.attached[i]) continue;
    const Vec3 rel = s.position(i) - m.planeOrigin;
    const double pu = dot(rel, m.planeU), pv = dot(rel, m.planeV), R = s.radius(i);
    uLo = std::min(uLo, pu - R);
    uHi = std::max(uHi, pu + R);
    vLo = std::min(vLo, pv - R);
    vHi = std::max(vHi, pv + R);
    rMin = std::min(rMin, R);
  }
  if (!(rMin < std::numeric_limits<double>::infinity())) return false; // nothing deposited
  const double maxCells = static_cast<double>(kMaxDepositCellsPerSide);
  double h = options.cellSize > 0.0 ? options.cellSize : 0.25 * rMin;
  h = std::max({h, (uHi - uLo) / maxCells, (vHi - vLo) / maxCells});
  HeightMap& map = m.map;
  map.h = h;
  map.u0 = uLo;
  map.v0 = vLo;
  map.nu = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil((uHi - uLo) / h)));
  map.nv = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil((vHi - vLo) / h)));
  map.height.assign(map.nu * map.nv, 0.0);
  map.covered.assign(map.nu * map.nv, 0);
  return true;
}

/// The cells [first, last] of `cells` (edge h from `origin`) whose centres may lie in [lo, hi].
std::pair<std::size_t, std::size_t> cellRange(double lo, double hi, double origin,
                                              std::size_t cells, double h) {
  const double a = std::floor((lo - origin) / h - 0.5), b = std::ceil((hi - origin) / h - 0.5);
  return std::pair{static_cast<std::size_t>(std::max(0.0, a)),
                   std::min(cells - 1, static_cast<std::size_t>(std::max(0.0, b)))};
}

/// Each attached sphere's rows of the grid are [iv0, iv1]: the strips of kStripRows rows it
/// reaches list it, so the chords are held for one strip at a time (all of them at once were
/// 24 bytes per sphere and covered cell: 0.6 GB for a bed of 256000 spheres).
constexpr std::size_t kStripRows = 64;
struct StripIndex { // a CSR: the spheres of strip k are members[start[k] ... start[k+1]-1]
  std::vector<std::uint32_t> start, members;
};
StripIndex stripsOf(const ParticleStore& s, const DepositMetrics& m) {
  const HeightMap& map = m.map;
  const std::size_t strips = (map.nv + kStripRows - 1) / kStripRows;
  StripIndex x;
  x.start.assign(strips + 1, 0);
  for (int pass = 0; pass < 2; ++pass) { // count, then fill
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (!m.attached[i]) continue;
      const double pv = dot(s.position(i) - m.planeOrigin, m.planeV), R = s.radius(i);
      const auto [iv0, iv1] = cellRange(pv - R, pv + R, map.v0, map.nv, map.h);
      for (std::size_t k = iv0 / kStripRows; k <= iv1 / kStripRows; ++k) {
        if (pass == 0)
          ++x.start[k + 1];
        else
          x.members[x.start[k]++] = static_cast<std::uint32_t>(i);
      }
    }
    if (pass == 0) {
      for (std::size_t k = 0; k < strips; ++k) x.start[k + 1] += x.start[k];
      x.members.resize(x.start[strips]);
    } else {
      for (std::size_t k = strips; k > 0; --k) x.start[k] = x.start[k - 1];
      x.start[0] = 0;
    }
  }
  return x;
}

/// The footprint's error bound and the spheres' volume above the plane (docs/analysis.md
/// "Footprint", "Packing fraction").
void setSphereBounds(const ParticleStore& s, DepositMetrics& m) {
  const double h = m.map.h;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!m.attached[i]) continue;
    const Vec3 rel = s.position(i) - m.planeOrigin;
    const double d = dot(rel, m.planeNormal), R = s.radius(i);
    // |A_est - A| <= the area within h / sqrt(2) of the disks' boundaries (docs/analysis.md).
    m.footprintAreaBound += 2.0 * std::numbers::sqrt2 * std::numbers::pi * R * h;
    // The spheres' volume above the plane: each sphere less the cap of height delta = R - d
    // below it (overlaps between spheres counted twice).
    const double below = std::clamp(R - d, 0.0, 2.0 * R);
    m.sphereVolume +=
        std::numbers::pi * (4.0 / 3.0 * R * R * R - below * below * (3.0 * R - below) / 3.0);
  }
}

/// A sphere's chord over a cell centre, above the plane (the solid's column).
struct Chord {
  std::size_t cell;
  double lo, hi;
};

/// The height map and the chords of one strip of rows: a cell is covered when its centre lies
/// in a projected disk; its height is the largest height of a deposited sphere's surface over
/// that centre, d_i + sqrt(R_i^2 - rho^2) (docs/analysis.md "Height map and thickness").
void rasterizeStrip(const ParticleStore& s, const StripIndex& x, std::size_t strip,
                    DepositMetrics& m, std::vector<Chord>& chords) {
  HeightMap& map = m.map;
  const double h = map.h;
  const std::size_t rowLo = strip * kStripRows, rowHi = std::min(map.nv, rowLo + kStripRows);
  chords.clear();
  for (std::uint32_t e = x.start[strip]; e < x.start[strip + 1]; ++e) {
    const std::size_t i = x.members[e];
    const Vec3 rel = s.position(i) - m.planeOrigin;
    const double pu = dot(rel, m.planeU), pv = dot(rel, m.planeV), d = dot(rel, m.planeNormal);
    const double R = s.radius(i);
    const auto [iu0, iu1] = cellRange(pu - R, pu + R, map.u0, map.nu, h);
    auto [iv0, iv1] = cellRange(pv - R, pv + R, map.v0, map.nv, h);
    iv0 = std::max(iv0, rowLo);
    iv1 = std::min(iv1, rowHi - 1);
    for (std::size_t iv = iv0; iv <= iv1; ++iv) {
      const double dv = map.v0 + (static_cast<double>(iv) + 0.5) * h - pv;
      for (std::size_t iu = iu0; iu <= iu1; ++iu) {
        const double du = map.u0 + (static_cast<double>(iu) + 0.5) * h - pu;
        const double rho2 = du * du + dv * dv;
        if (rho2 > R * R) continue;
        const std::size_t c = iu + map.nu * iv;
        const double half = std::sqrt(R * R - rho2);
        map.covered[c] = 1;
        map.height[c] = std::max(map.height[c], d + half);
        if (d + half > 0.0) chords.push_back({c, std::max(0.0, d - half), d + half});
      }
    }
  }
}

/// The solid's column length over a strip: per covered cell the length of the union of the
/// chords over its centre, by the same midpoint rule as the envelope (so solid <= envelope
/// cell by cell; docs/analysis.md "Packing fraction"), added to `length` (one running sum
/// over all strips, as a single pass). Sorts the chords.
void addUnionLength(std::vector<Chord>& chords, double& length) {
  std::sort(chords.begin(), chords.end(), [](const Chord& a, const Chord& b) {
    return a.cell != b.cell ? a.cell < b.cell : a.lo < b.lo;
  });
  for (std::size_t k = 0; k < chords.size();) {
    double lo = chords[k].lo, hi = chords[k].hi;
    const std::size_t cell = chords[k].cell;
    for (++k; k < chords.size() && chords[k].cell == cell; ++k) {
      if (chords[k].lo > hi) { // a gap in the column: close the run
        length += hi - lo;
        lo = chords[k].lo;
      }
      hi = std::max(hi, chords[k].hi);
    }
    length += hi - lo;
  }
}

/// The footprint, the thickness and the packing fraction from the height map
/// (docs/analysis.md "Footprint", "Height map and thickness", "Packing fraction").
void setMapMoments(DepositMetrics& m) {
  const HeightMap& map = m.map;
  const double h = map.h;
  std::size_t covered = 0;
  double su = 0.0, sv = 0.0, sh = 0.0, shh = 0.0;
  for (std::size_t iv = 0; iv < map.nv; ++iv)
    for (std::size_t iu = 0; iu < map.nu; ++iu) {
      const std::size_t c = iu + map.nu * iv;
      if (!map.covered[c]) continue;
      ++covered;
      su += map.u0 + (static_cast<double>(iu) + 0.5) * h;
      sv += map.v0 + (static_cast<double>(iv) + 0.5) * h;
      sh += map.height[c];
      m.maxThickness = std::max(m.maxThickness, map.height[c]);
    }
  const auto k = static_cast<double>(covered);
  m.footprintArea = k * h * h;
  m.coverage = k / static_cast<double>(map.nu * map.nv);
  if (covered == 0) return;
  m.envelopeVolume = sh * h * h;
  m.envelopeVolumeBound = m.footprintAreaBound * m.maxThickness;
  if (m.envelopeVolume > 0.0) m.packingFraction = m.solidVolume / m.envelopeVolume;
  m.centroidU = su / k;
  m.centroidV = sv / k;
  m.meanThickness = sh / k;
  double rg2 = 0.0;
  for (std::size_t iv = 0; iv < map.nv; ++iv)
    for (std::size_t iu = 0; iu < map.nu; ++iu) {
      const std::size_t c = iu + map.nu * iv;
      if (!map.covered[c]) continue;
      const double du = map.u0 + (static_cast<double>(iu) + 0.5) * h - m.centroidU;
      const double dv = map.v0 + (static_cast<double>(iv) + 0.5) * h - m.centroidV;
      rg2 += du * du + dv * dv;
      shh += (map.height[c] - m.meanThickness) * (map.height[c] - m.meanThickness);
    }
  m.radiusOfGyration = std::sqrt(rg2 / k);
  m.roughness = std::sqrt(shh / k);
  m.centroidOffset = std::hypot(m.centroidU - m.axisU, m.centroidV - m.axisV);
}

} // namespace

DepositMetrics computeDeposit(const System& sys, const StateAnalysis& analysis,
                              const DepositOptions& options) {
  const ParticleStore& s = sys.particles();
  const auto& walls = sys.forceField().model().walls;
  DepositMetrics m;
  m.depositGap = options.depositGap;
  perSpeciesMass(sys, analysis, options.depositGap, m);
  composition(m, {});
  if (walls.empty()) return m;
  m.hasSubstrate = true;

  const Wall& substrate = walls[std::min(options.substrateWall, walls.size() - 1)];
  // The height map and footprint are over a plane (docs/substrates.md).
  require(substrate.shape == WallShape::Plane, "deposit: substrate wall shape",
          static_cast<int>(substrate.shape), "a plane (shape 0)");
  setPlaneAndAxis(substrate.plane, s, options, m);
  if (!setGrid(s, options, m)) return m;

  const StripIndex strips = stripsOf(s, m);
  setSphereBounds(s, m);
  std::vector<Chord> chords;
  double solidLength = 0.0;
  for (std::size_t strip = 0; strip + 1 < strips.start.size(); ++strip) {
    rasterizeStrip(s, strips, strip, m, chords);
    addUnionLength(chords, solidLength);
  }
  m.solidVolume = solidLength * m.map.h * m.map.h;
  setMapMoments(m);
  return m;
}

DepositSetup depositSetup(const ParticleStore& initial, std::size_t speciesCount,
                          DepositOptions options) {
  DepositSetup d;
  d.options = options;
  d.initialFeed.assign(speciesCount, 0.0);
  Vec3 com;
  double mass = 0.0;
  for (std::size_t i = 0; i < initial.size(); ++i) {
    com += initial.mass(i) * initial.position(i);
    mass += initial.mass(i);
    if (initial.species(i) < speciesCount) d.initialFeed[initial.species(i)] += initial.mass(i);
  }
  if (mass > 0.0) d.options.axisPoint = com / mass;
  return d;
}

const Wall* substrateWallOf(const std::vector<Wall>& walls, std::size_t substrateWall) {
  if (walls.empty()) return nullptr;
  return &walls[std::min(substrateWall, walls.size() - 1)];
}

} // namespace electrodem
