#include "electrodem/neighbor/neighbor_list.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/core/parallel.hpp"
#include "electrodem/core/parallel_exceptions.hpp"
#include "electrodem/core/radix_sort.hpp"
#include "electrodem/state/particles.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>

#include <omp.h>

namespace electrodem {

namespace {
std::atomic<std::uint64_t> nextBuildStamp{1};
} // namespace

NeighborList::NeighborList(CutoffRule rule, NeighborSettings settings)
    : rule_(rule), settings_(settings) {
  require(std::isfinite(rule.fixed) && rule.fixed >= 0.0, "neighbour cut-off", rule.fixed,
          "finite and >= 0");
  require(std::isfinite(settings.skin), "neighbour skin", settings.skin,
          "finite (<= 0 chooses half the smallest radius)");
  const PeriodicBox& box = settings.periodic;
  for (int a = 0; a < 3; ++a)
    if (box.axes[static_cast<std::size_t>(a)]) {
      const double lo = PeriodicBox::component(box.lo, a), hi = PeriodicBox::component(box.hi, a);
      require(std::isfinite(lo) && std::isfinite(hi) && hi > lo,
              detail::concat("periodic box extent along ", "xyz"[a]).c_str(), hi - lo,
              "finite and > 0 (hi > lo)");
    }
}

bool NeighborList::update(const ParticleStore& s) {
  if (!reference_.empty() && skin_ > 0.0 && !periodic() && s.size() > reference_.size())
    insertAppended(s);
  bool stale = reference_.size() != s.size();
  if (!stale) {
    // Rebuild rule: any displacement above skin/2 could bring an unlisted pair into range.
    const double limit2 = 0.25 * skin_ * skin_;
    const auto pos = s.positions();
    for (std::size_t i = 0; i < pos.size() && !stale; ++i)
      stale = norm2(pos[i] - reference_[i]) > limit2;
  }
  if (stale) build(s);
  return stale;
}

void NeighborList::build(const ParticleStore& s) {
  const std::size_t n = s.size();
  require(n < std::numeric_limits<std::uint32_t>::max(), "particle count", n, "< 2^32 - 1");
  // A non-finite position cannot be binned (and would make the grid unbounded).
  for (std::size_t i = 0; i < n; ++i)
    if (!isFinite(s.position(i)))
      throw SolverError(detail::concat("particle ", s.id(i), " has a non-finite position (",
                                       s.position(i).x, ", ", s.position(i).y, ", ",
                                       s.position(i).z, "): cannot build the interaction list"),
                        FailureKind::NonFinite);
  if (reference_.empty() || skin_ <= 0.0) {
    skin_ = settings_.skin;
    if (skin_ <= 0.0) {
      double rmin = std::numeric_limits<double>::infinity();
      for (double r : s.radii()) rmin = std::min(rmin, r);
      skin_ = n > 0 ? 0.5 * rmin : 0.0;
    }
  }
  if (settings_.method == NeighborMethod::BruteForce)
    buildBrute(s);
  else
    buildCells(s);
  reference_.assign(s.positions().begin(), s.positions().end());
  stats_.builds += 1;
  stats_.pairs = indices_.size();
  stats_.stamp = nextBuildStamp.fetch_add(1, std::memory_order_relaxed);
}

void NeighborList::insertAppended(const ParticleStore& s) {
  const std::size_t n0 = reference_.size(), n = s.size();
  require(n < std::numeric_limits<std::uint32_t>::max(), "particle count", n, "< 2^32 - 1");
  for (std::size_t j = n0; j < n; ++j)
    if (!isFinite(s.position(j)))
      throw SolverError(detail::concat("particle ", s.id(j), " has a non-finite position (",
                                       s.position(j).x, ", ", s.position(j).y, ", ",
                                       s.position(j).z, "): cannot insert it into the list"),
                        FailureKind::NonFinite);
  for (std::size_t j = n0; j < n; ++j) reference_.push_back(s.position(j));
  // Partners of the new particles; old rows gain the new partners at their end.
  std::vector<std::vector<std::uint32_t>> added(n);
  for (std::size_t j = n0; j < n; ++j)
    for (std::size_t a = 0; a < n; ++a) {
      if (a == j) continue;
      const double range = rule_.range(s.radius(a), s.radius(j)) + skin_;
      if (norm2(reference_[j] - reference_[a]) < range * range)
        added[a].push_back(static_cast<std::uint32_t>(j)); // j ascending per row a
    }
  // A new row holds its partners below n0 and among the new ones, all in `added`'s mirror.
  std::vector<std::vector<std::uint32_t>> rows(n - n0);
  for (std::size_t a = 0; a < n; ++a)
    for (const std::uint32_t j : added[a]) rows[j - n0].push_back(static_cast<std::uint32_t>(a));
  std::vector<std::uint32_t> offsets(n + 1, 0), indices;
  indices.reserve(indices_.size() + 2 * (n - n0) * 8);
  for (std::size_t a = 0; a < n; ++a) {
    if (a < n0)
      indices.insert(indices.end(), indices_.begin() + offsets_[a],
                     indices_.begin() + offsets_[a + 1]);
    else
      indices.insert(indices.end(), rows[a - n0].begin(), rows[a - n0].end());
    if (a < n0) indices.insert(indices.end(), added[a].begin(), added[a].end());
    offsets[a + 1] = static_cast<std::uint32_t>(indices.size());
  }
  offsets_ = std::move(offsets);
  indices_ = std::move(indices);
  mirrors_.clear();
  stats_.inserted += n - n0;
  stats_.pairs = indices_.size();
  // A new stamp: data derived from the list (mirror entries, colourings, history slots) is
  // taken again, as after a build.
  stats_.stamp = nextBuildStamp.fetch_add(1, std::memory_order_relaxed);
}

void NeighborList::restore(const ParticleStore& s, const NeighborListState& st) {
  if (st.reference.empty()) return;
  require(st.reference.size() == s.size(), "neighbour list reference position count",
          st.reference.size(), detail::concat("the particle count ", s.size()).c_str());
  require(std::isfinite(st.skin) && st.skin > 0.0, "neighbour list skin", st.skin,
          "finite and > 0");
  ParticleStore at = s;
  std::copy(st.reference.begin(), st.reference.end(), at.positions().begin());
  reference_ = st.reference; // non-empty, so build() keeps skin_
  skin_ = st.skin;
  build(at);
}

namespace {

// Image packing of a list entry: partner index in the high 32 bits, the image's three int8
// offsets (biased by 128) below, so sorting packed entries sorts by partner.
std::uint64_t packEntry(std::uint32_t j, const PeriodicImage& m) {
  return (static_cast<std::uint64_t>(j) << 32) |
         (static_cast<std::uint64_t>(static_cast<std::uint8_t>(m.x + 128)) << 16) |
         (static_cast<std::uint64_t>(static_cast<std::uint8_t>(m.y + 128)) << 8) |
         static_cast<std::uint64_t>(static_cast<std::uint8_t>(m.z + 128));
}
PeriodicImage unpackImage(std::uint64_t e) {
  return {static_cast<std::int8_t>(static_cast<int>((e >> 16) & 0xff) - 128),
          static_cast<std::int8_t>(static_cast<int>((e >> 8) & 0xff) - 128),
          static_cast<std::int8_t>(static_cast<int>(e & 0xff) - 128)};
}
PeriodicImage difference(const PeriodicImage& a, const PeriodicImage& b) {
  return {static_cast<std::int8_t>(a.x - b.x), static_cast<std::int8_t>(a.y - b.y),
          static_cast<std::int8_t>(a.z - b.z)};
}

// Cell coordinates of the sparse grid: 21 bits per axis, clamped. Clamping is monotone, so two
// points whose coordinates differ by at most one cell edge still land at most one cell apart
// (points beyond the range, e.g. ejecta at x = 1e300, only crowd the border cells).
constexpr double kMaxCoord = static_cast<double>((1u << 21) - 2);
std::uint64_t cellCoord(double x, double origin, double inv) {
  const double u = (x - origin) * inv; // may be inf for far points: clamped below
  return u > 0.0 ? static_cast<std::uint64_t>(std::min(u, kMaxCoord)) : 0;
}
std::uint64_t cellKey(std::uint64_t x, std::uint64_t y, std::uint64_t z) {
  return (z << 42) | (y << 21) | x;
}
constexpr std::uint64_t kMaxKey = (1ull << 21) - 1;
std::uint64_t coordOf(std::uint64_t key, int axis) {
  return (key >> (21 * axis)) & kMaxKey;
}

} // namespace

void NeighborList::requireHalfPeriod(double reach) const {
  const PeriodicBox& box = settings_.periodic;
  for (int a = 0; a < 3; ++a)
    if (box.axes[static_cast<std::size_t>(a)])
      require(2.0 * reach <= box.length(a), "largest pair range plus skin", reach,
              detail::concat("at most half the period ", box.length(a), " m along axis ", "xyz"[a])
                  .c_str());
}

void NeighborList::buildBrute(const ParticleStore& s) {
  const std::size_t n = s.size();
  const PeriodicBox& box = settings_.periodic;
  const bool periodic = box.any();
  double rmax = 0.0;
  for (double r : s.radii()) rmax = std::max(rmax, r);
  if (periodic) requireHalfPeriod(rule_.range(rmax, rmax) + skin_);
  offsets_.assign(n + 1, 0);
  indices_.clear();
  images_.clear();
  mirrors_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      Vec3 d = s.position(j) - s.position(i);
      PeriodicImage m;
      if (periodic) { // minimum image: the nearest copy of j along each periodic axis
        m = box.nearest(s.position(i), s.position(j));
        const int far = std::max({std::abs(m.x), std::abs(m.y), std::abs(m.z)});
        require(far <= 60, "periodic image offset of a pair", far,
                "at most 60 periods (a particle far outside its periodic box)");
        d = s.position(j) + box.shift(m) - s.position(i);
      }
      const double range = rule_.range(s.radius(i), s.radius(j)) + skin_;
      if (norm2(d) < range * range) {
        indices_.push_back(static_cast<std::uint32_t>(j));
        if (periodic) images_.push_back(m);
      }
    }
    offsets_[i + 1] = static_cast<std::uint32_t>(indices_.size());
  }
}

void NeighborList::makePoints(const ParticleStore& s, double reach) {
  const std::size_t n = s.size();
  const PeriodicBox& box = settings_.periodic;
  points_.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    points_[i] = {s.position(i), s.radius(i), static_cast<std::uint32_t>(i), {}, 0, false};
  if (!box.any()) return;
  // Each particle is wrapped into the box (for binning only: the store keeps its positions)
  // and gets a ghost image across every periodic face it is within `reach` of, corners and
  // edges included. A pair is then found once, between a particle and a point, and its
  // image is the point's image minus the particle's. The same ghost list is what a domain
  // decomposition's halo exchange would send.
  requireHalfPeriod(reach);
  for (std::size_t i = 0; i < n; ++i) {
    Point& p = points_[i];
    double* c[3] = {&p.r.x, &p.r.y, &p.r.z};
    std::int8_t* m[3] = {&p.image.x, &p.image.y, &p.image.z};
    for (int a = 0; a < 3; ++a) {
      if (!box.axes[static_cast<std::size_t>(a)]) continue;
      const double l = box.length(a), lo = PeriodicBox::component(box.lo, a);
      const double k = std::floor((*c[a] - lo) / l);
      if (std::abs(k) > 60.0)
        throw SolverError(detail::concat("particle ", i, " is ", k, " periods outside its box ",
                                         "along the periodic axis ", "xyz"[a],
                                         ": cannot build the interaction list"),
                          FailureKind::NonFinite);
      *m[a] = static_cast<std::int8_t>(-k);
      *c[a] -= k * l;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Point base = points_[i];
    // Per axis the image offsets {0, and +-1 when near a face}.
    int options[3][2], count[3];
    const double c[3] = {base.r.x, base.r.y, base.r.z};
    for (int a = 0; a < 3; ++a) {
      count[a] = 1;
      options[a][0] = 0;
      if (!box.axes[static_cast<std::size_t>(a)]) continue;
      if (c[a] - PeriodicBox::component(box.lo, a) < reach)
        options[a][count[a]++] = 1;
      else if (PeriodicBox::component(box.hi, a) - c[a] < reach)
        options[a][count[a]++] = -1;
    }
    for (int ix = 0; ix < count[0]; ++ix)
      for (int iy = 0; iy < count[1]; ++iy)
        for (int iz = 0; iz < count[2]; ++iz) {
          const PeriodicImage g{static_cast<std::int8_t>(options[0][ix]),
                                static_cast<std::int8_t>(options[1][iy]),
                                static_cast<std::int8_t>(options[2][iz])};
          if (g.zero()) continue;
          Point ghost = base;
          ghost.ghost = true;
          ghost.r += box.shift(g);
          ghost.image = {static_cast<std::int8_t>(base.image.x + g.x),
                         static_cast<std::int8_t>(base.image.y + g.y),
                         static_cast<std::int8_t>(base.image.z + g.z)};
          points_.push_back(ghost);
        }
  }
}

Vec3 NeighborList::makeSizeClasses(const ParticleStore& s) {
  const std::size_t n = s.size();
  // Size classes by radius, powers of two above the smallest (only when the range grows with
  // the radii; a fixed cut-off has one class).
  double rmin = std::numeric_limits<double>::infinity(), rmax = 0.0;
  for (double r : s.radii()) {
    rmin = std::min(rmin, r);
    rmax = std::max(rmax, r);
  }
  const int maxClasses = rule_.radiusFactor > 0.0 ? std::clamp(settings_.maxSizeClasses, 1, 8) : 1;
  auto classOf = [&](double r) {
    if (maxClasses == 1 || !(rmin > 0.0)) return 0;
    const double level = std::floor(std::log2(r / rmin));
    return static_cast<int>(std::clamp(level, 0.0, static_cast<double>(maxClasses - 1)));
  };
  makePoints(s, rule_.range(rmax, rmax) + skin_);
  stats_.ghosts = points_.size() - n;
  // Classes in use and their largest radius; each class's cells are sized for its own pairs.
  std::array<double, 8> classMax{};
  std::array<bool, 8> used{};
  classOfParticle_.resize(n); // one log2 per particle, none per ghost
  for (std::size_t i = 0; i < n; ++i) {
    const int c = classOf(s.radius(i));
    classOfParticle_[i] = static_cast<std::uint8_t>(c);
    classMax[static_cast<std::size_t>(c)] =
        std::max(classMax[static_cast<std::size_t>(c)], s.radius(i));
    used[static_cast<std::size_t>(c)] = true;
  }
  std::array<std::uint8_t, 8> remap{};
  classes_.resize(0);
  for (int c = 0; c < maxClasses; ++c)
    if (used[static_cast<std::size_t>(c)]) {
      remap[static_cast<std::size_t>(c)] = static_cast<std::uint8_t>(classes_.size());
      classes_.emplace_back();
      SizeClass& k = classes_.back();
      k.rmax = classMax[static_cast<std::size_t>(c)];
      k.edge = rule_.range(k.rmax, k.rmax) + skin_;
      k.inv = k.edge > 0.0 ? 1.0 / k.edge : 0.0;
    }
  stats_.sizeClasses = classes_.size();
  Vec3 origin = points_[0].r;
  for (Point& p : points_) {
    p.sizeClass = remap[classOfParticle_[p.owner]];
    origin = {std::min(origin.x, p.r.x), std::min(origin.y, p.r.y), std::min(origin.z, p.r.z)};
  }
  return origin;
}

void NeighborList::binClass(std::size_t c, const Vec3& origin) {
  // Sort the class's points by cell key (then id): the occupied cells, O(N) memory.
  SizeClass& k = classes_[c];
  keyed_.clear();
  for (std::size_t q = 0; q < points_.size(); ++q) {
    const Point& p = points_[q];
    if (p.sizeClass != c) continue;
    keyed_.emplace_back(cellKey(cellCoord(p.r.x, origin.x, k.inv),
                                cellCoord(p.r.y, origin.y, k.inv),
                                cellCoord(p.r.z, origin.z, k.inv)),
                        static_cast<std::uint32_t>(q));
  }
  radixSortByKey(keyed_, sortScratch_); // stable: ties stay in point order, as (key, point)
  k.keys.clear();
  k.start.clear();
  k.points.resize(keyed_.size());
  for (std::size_t e = 0; e < keyed_.size(); ++e) {
    if (e == 0 || keyed_[e].first != keyed_[e - 1].first) {
      k.keys.push_back(keyed_[e].first);
      k.start.push_back(static_cast<std::uint32_t>(e));
    }
    k.points[e] = points_[keyed_[e].second];
  }
  k.start.push_back(static_cast<std::uint32_t>(keyed_.size()));
  k.lo = {kMaxKey, kMaxKey, kMaxKey};
  k.hi = {0, 0, 0};
  for (std::uint64_t key : k.keys)
    for (int a = 0; a < 3; ++a) {
      const std::uint64_t v = coordOf(key, a);
      k.lo[static_cast<std::size_t>(a)] = std::min(k.lo[static_cast<std::size_t>(a)], v);
      k.hi[static_cast<std::size_t>(a)] = std::max(k.hi[static_cast<std::size_t>(a)], v);
    }
}

void NeighborList::indexCells(SizeClass& k) {
  // A dense index of the occupied cells' bounding box when it is not much larger than their
  // count (a stencil cell is then one array read); sparse sets (ejecta far away) keep the
  // hash table. Probing the hash was half of a build after impact (BENCHMARKS.md).
  const double boxCells = static_cast<double>(k.hi[0] - k.lo[0] + 1) *
                          static_cast<double>(k.hi[1] - k.lo[1] + 1) *
                          static_cast<double>(k.hi[2] - k.lo[2] + 1);
  k.dense.clear();
  k.nx = k.hi[0] - k.lo[0] + 1;
  k.ny = k.hi[1] - k.lo[1] + 1;
  if (boxCells <= std::max(4096.0, kDenseCellsPerOccupied * static_cast<double>(k.keys.size()))) {
    k.dense.assign(static_cast<std::size_t>(boxCells), ~0u);
    for (std::size_t cell = 0; cell < k.keys.size(); ++cell) {
      const std::uint64_t key = k.keys[cell];
      k.dense[k.denseIndex(coordOf(key, 0), coordOf(key, 1), coordOf(key, 2))] =
          static_cast<std::uint32_t>(cell);
    }
    return;
  }
  std::size_t size = 16;
  unsigned bits = 4;
  while (size < 2 * k.keys.size()) {
    size *= 2;
    ++bits;
  }
  k.shift = 64 - bits;
  k.table.assign(size, {~0ull, 0u});
  for (std::size_t cell = 0; cell < k.keys.size(); ++cell) {
    const std::size_t mask = size - 1;
    std::size_t h = static_cast<std::size_t>((k.keys[cell] * 0x9E3779B97F4A7C15ull) >> k.shift);
    while (k.table[h].first != ~0ull) h = (h + 1) & mask;
    k.table[h] = {k.keys[cell], static_cast<std::uint32_t>(cell)};
  }
}

void NeighborList::buildCells(const ParticleStore& s) {
  const std::size_t n = s.size();
  offsets_.assign(n + 1, 0);
  indices_.clear();
  images_.clear();
  mirrors_.clear();
  stats_.ghosts = 0;
  stats_.sizeClasses = 0;
  if (n == 0) return;
  const Vec3 origin = makeSizeClasses(s);
  for (std::size_t c = 0; c < classes_.size(); ++c) {
    binClass(c, origin);
    indexCells(classes_[c]);
  }
  scanCells(n, origin);
  assemble(n);
}

void NeighborList::scanCells(std::size_t n, const Vec3& origin) {
  // Work items: every occupied cell of every class (cells of ghosts alone scan nothing).
  std::vector<std::array<std::uint32_t, 2>> work; // (class, cell)
  for (std::size_t c = 0; c < classes_.size(); ++c)
    for (std::size_t cell = 0; cell < classes_[c].keys.size(); ++cell)
      work.push_back({static_cast<std::uint32_t>(c), static_cast<std::uint32_t>(cell)});
  const int threads = omp_get_max_threads();
  scans_.resize(static_cast<std::size_t>(threads));
  for (auto& t : scans_) {
    t.entries.clear();
    t.owners.clear();
  }
  where_.resize(n);
  const auto items = static_cast<std::ptrdiff_t>(work.size());
  ParallelExceptions guard; // a failed allocation in a thread is rethrown below
#pragma omp parallel num_threads(threads) if (worthThreads(n))
  {
    ThreadScan& out = scans_[static_cast<std::size_t>(omp_get_thread_num())];
    const auto thread = static_cast<std::uint32_t>(omp_get_thread_num());
#pragma omp for schedule(dynamic, 64)
    for (std::ptrdiff_t w = 0; w < items; ++w) {
      guard.run([&] {
        const auto& item = work[static_cast<std::size_t>(w)];
        scanCell(classes_[item[0]], item[1], origin, out, thread);
      });
    }
  }
  guard.rethrow();
}

void NeighborList::scanCell(const SizeClass& ka, std::uint32_t cell, const Vec3& origin,
                            ThreadScan& out, std::uint32_t thread) {
  const std::uint32_t mBegin = ka.start[cell], mEnd = ka.start[cell + 1];
  // The bounding box of the cell's particles (ghosts are never the scanning side).
  Vec3 lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
          std::numeric_limits<double>::infinity()};
  Vec3 hi = -lo;
  bool anyOwner = false;
  for (std::uint32_t m = mBegin; m < mEnd; ++m) {
    if (ka.points[m].ghost) continue;
    anyOwner = true;
    const Vec3& r = ka.points[m].r;
    lo = {std::min(lo.x, r.x), std::min(lo.y, r.y), std::min(lo.z, r.z)};
    hi = {std::max(hi.x, r.x), std::max(hi.y, r.y), std::max(hi.z, r.z)};
  }
  if (!anyOwner) return;
  // Candidate cells of every class: those overlapping the box grown by the largest range
  // of a pair between the two classes (a per-class-pair stencil, as LAMMPS's multi).
  out.ranges.clear();
  for (const SizeClass& kb : classes_) {
    const double reach = rule_.range(ka.rmax, kb.rmax) + skin_;
    // The stencil, clipped to the class's occupied cells.
    const std::array<std::uint64_t, 3> s0{
        std::max(cellCoord(lo.x - reach, origin.x, kb.inv), kb.lo[0]),
        std::max(cellCoord(lo.y - reach, origin.y, kb.inv), kb.lo[1]),
        std::max(cellCoord(lo.z - reach, origin.z, kb.inv), kb.lo[2])};
    const std::array<std::uint64_t, 3> s1{
        std::min(cellCoord(hi.x + reach, origin.x, kb.inv), kb.hi[0]),
        std::min(cellCoord(hi.y + reach, origin.y, kb.inv), kb.hi[1]),
        std::min(cellCoord(hi.z + reach, origin.z, kb.inv), kb.hi[2])};
    if (s0[0] <= s1[0] && s0[1] <= s1[1] && s0[2] <= s1[2]) stencilRanges(kb, s0, s1, out.ranges);
    // A marker ends each class's ranges: they are consumed class by class below.
    out.ranges.push_back({std::numeric_limits<std::uint32_t>::max(), 0});
  }
  halfRows(ka, mBegin, mEnd, out, thread);
}

void NeighborList::stencilRanges(const SizeClass& kb, const std::array<std::uint64_t, 3>& s0,
                                 const std::array<std::uint64_t, 3>& s1,
                                 std::vector<std::array<std::uint32_t, 2>>& ranges) {
  const std::uint64_t x0 = s0[0], y0 = s0[1], z0 = s0[2], x1 = s1[0], y1 = s1[1], z1 = s1[2];
  // A stencil with more rows than the class has occupied cells (a huge sphere among small
  // ones: its reach spans millions of the small class's cells) scans the occupied cells
  // instead, so a scan never costs more than the class's cell count.
  if ((z1 - z0 + 1) * (y1 - y0 + 1) > kb.keys.size()) {
    for (std::size_t c = 0; c < kb.keys.size(); ++c) {
      const std::uint64_t key = kb.keys[c], x = coordOf(key, 0), y = coordOf(key, 1),
                          z = coordOf(key, 2);
      if (x >= x0 && x <= x1 && y >= y0 && y <= y1 && z >= z0 && z <= z1)
        ranges.push_back({kb.start[c], kb.start[c + 1]});
    }
  } else if (!kb.dense.empty()) {
    for (std::uint64_t z = z0; z <= z1; ++z)
      for (std::uint64_t y = y0; y <= y1; ++y) {
        const std::uint32_t* row = kb.dense.data() + kb.denseIndex(x0, y, z);
        for (std::uint64_t x = 0; x <= x1 - x0; ++x)
          if (const std::uint32_t c = row[x]; c != ~0u)
            ranges.push_back({kb.start[c], kb.start[c + 1]});
      }
  } else
    for (std::uint64_t z = z0; z <= z1; ++z)
      for (std::uint64_t y = y0; y <= y1; ++y) {
        if (x1 - x0 < 4) { // a short row: one hash probe per cell
          for (std::uint64_t x = x0; x <= x1; ++x) {
            const std::uint32_t c = kb.find(cellKey(x, y, z));
            if (c != ~0u) ranges.push_back({kb.start[c], kb.start[c + 1]});
          }
          continue;
        }
        const std::uint64_t first = cellKey(x0, y, z), last = cellKey(x1, y, z);
        auto it = std::lower_bound(kb.keys.begin(), kb.keys.end(), first);
        for (; it != kb.keys.end() && *it <= last; ++it) {
          const auto c = static_cast<std::size_t>(it - kb.keys.begin());
          ranges.push_back({kb.start[c], kb.start[c + 1]});
        }
      }
}

void NeighborList::halfRows(const SizeClass& ka, std::uint32_t mBegin, std::uint32_t mEnd,
                            ThreadScan& out, std::uint32_t thread) {
  for (std::uint32_t m = mBegin; m < mEnd; ++m) {
    const Point& pi = ka.points[m];
    if (pi.ghost) continue;
    const std::uint32_t i = pi.owner;
    const double ri = pi.radius;
    const auto begin = static_cast<std::uint32_t>(out.entries.size());
    std::size_t cls = 0;
    for (const auto& range : out.ranges) {
      if (range[0] == std::numeric_limits<std::uint32_t>::max()) {
        ++cls;
        continue;
      }
      const std::vector<Point>& points = classes_[cls].points;
      for (std::uint32_t e = range[0]; e < range[1]; ++e) {
        const Point& pq = points[e];
        // Half rows: each pair is tested once, from its lower particle (this skips the
        // particle itself and its own ghosts too); assemble() mirrors it.
        if (pq.owner <= i) continue;
        const double reach = rule_.range(ri, pq.radius) + skin_;
        if (norm2(pq.r - pi.r) < reach * reach)
          out.entries.push_back(packEntry(pq.owner, difference(pq.image, pi.image)));
      }
    }
    where_[i] = {thread, static_cast<std::uint32_t>(out.owners.size())};
    out.owners.push_back({i, begin, static_cast<std::uint32_t>(out.entries.size()) - begin});
  }
}

void NeighborList::assemble(std::size_t n) {
  // Row i is its partners below i (the rows of lower particles that hold i), then its own half
  // row (partners above i). Both parts come out sorted by partner without a sort: the lower
  // parts are filled by walking the half rows in ascending particle order (a transpose), and
  // the upper parts by walking those lower parts in ascending order (a second transpose).
  // Each pair's criterion was evaluated once, so the list is symmetric by construction, and
  // it does not depend on the binning, the thread count or the schedule.
  cursor_.assign(n, 0);
  for (const ThreadScan& t : scans_)
    for (const std::uint64_t e : t.entries) ++cursor_[static_cast<std::size_t>(e >> 32)];
  for (std::size_t i = 0; i < n; ++i) {
    const auto& w = where_[i];
    offsets_[i + 1] = offsets_[i] + cursor_[i] + scans_[w[0]].owners[w[1]][2];
    cursor_[i] = offsets_[i]; // the next lower entry of row i
  }
  const std::size_t total = offsets_[n];
  indices_.resize(total);
  mirrors_.resize(total);
  const bool periodic = settings_.periodic.any();
  if (periodic) images_.resize(total);
  auto negated = [](const PeriodicImage& m) {
    return PeriodicImage{static_cast<std::int8_t>(-m.x), static_cast<std::int8_t>(-m.y),
                         static_cast<std::int8_t>(-m.z)};
  };
  // Lower parts: j's entry of i, whose image is the opposite of i's entry of j.
  for (std::size_t i = 0; i < n; ++i) {
    const auto& w = where_[i];
    const ThreadScan& t = scans_[w[0]];
    const auto& o = t.owners[w[1]];
    for (std::uint32_t k = o[1]; k < o[1] + o[2]; ++k) {
      const std::uint64_t e = t.entries[k];
      const std::uint32_t slot = cursor_[static_cast<std::size_t>(e >> 32)]++;
      indices_[slot] = static_cast<std::uint32_t>(i);
      if (periodic) images_[slot] = negated(unpackImage(e));
    }
  }
  // Upper parts: cursor_[i] is now where row i's own half row starts. The entry read and
  // the entry written are each other's mirrors.
  for (std::size_t j = 0; j < n; ++j) {
    const std::uint32_t lowerEnd = cursor_[j];
    for (std::uint32_t k = offsets_[j]; k < lowerEnd; ++k) {
      const std::uint32_t slot = cursor_[indices_[k]]++;
      indices_[slot] = static_cast<std::uint32_t>(j);
      if (periodic) images_[slot] = negated(images_[k]);
      mirrors_[slot] = k;
      mirrors_[k] = slot;
    }
  }
}

} // namespace electrodem
