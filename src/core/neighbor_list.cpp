#include "electrodem/neighbor/neighbor_list.hpp"

#include "electrodem/core/error.hpp"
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
}

bool NeighborList::update(const ParticleStore& s) {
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

void NeighborList::buildBrute(const ParticleStore& s) {
  const std::size_t n = s.size();
  offsets_.assign(n + 1, 0);
  indices_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      const double range = rule_.range(s.radius(i), s.radius(j)) + skin_;
      if (norm2(s.position(j) - s.position(i)) < range * range)
        indices_.push_back(static_cast<std::uint32_t>(j));
    }
    offsets_[i + 1] = static_cast<std::uint32_t>(indices_.size());
  }
}

void NeighborList::buildCells(const ParticleStore& s) {
  const std::size_t n = s.size();
  offsets_.assign(n + 1, 0);
  indices_.clear();
  if (n == 0) return;
  // Cell edge >= the largest pair range + skin, so every partner lies in the 27 cells around
  // a particle's own cell, whatever the size ratio (polydisperse-safe).
  double rmax = 0.0;
  Vec3 lo = s.position(0), hi = s.position(0);
  for (std::size_t i = 0; i < n; ++i) {
    rmax = std::max(rmax, s.radius(i));
    const Vec3& r = s.position(i);
    lo = {std::min(lo.x, r.x), std::min(lo.y, r.y), std::min(lo.z, r.z)};
    hi = {std::max(hi.x, r.x), std::max(hi.y, r.y), std::max(hi.z, r.z)};
  }
  double cell = rule_.range(rmax, rmax) + skin_;
  // Finite positions can still span more than the largest double (x = +-1e308): hi - lo is
  // then inf, the cell count NaN and its cast to size_t undefined (found with
  // docs/bad_input.md's far_apart input: a bad_alloc, exit 3). Such an axis gets a single
  // cell: correct, only slower.
  auto span = [](double a, double b) {
    const double e = b - a;
    return std::isfinite(e) ? e : 0.0;
  };
  Vec3 extent{span(lo.x, hi.x), span(lo.y, hi.y), span(lo.z, hi.z)};
  // Keep the grid at most ~2 cells per particle: a particle far from the rest would otherwise
  // blow up memory. Larger cells only cost time, never correctness.
  const double maxCells = 2.0 * static_cast<double>(n) + 27.0;
  auto cellsFor = [&](double c) {
    return std::array<double, 3>{std::floor(extent.x / c) + 1, std::floor(extent.y / c) + 1,
                                 std::floor(extent.z / c) + 1};
  };
  auto dims = cellsFor(cell);
  if (dims[0] * dims[1] * dims[2] > maxCells && n >= 64) {
    // A few far particles (ejecta after an impact fly off at hundreds of m/s) would make the
    // grid's cells huge and the scan quadratic in the bulk. Grid the central 98% on each axis
    // instead: the rest are clamped into the border cells (coord() below). Clamping never
    // moves two particles more than one cell apart that were within a cell's edge of each
    // other, so no pair is lost; only the border cells grow more crowded.
    auto central = [&](auto component, double& a, double& b) {
      axisScratch_.resize(n);
      for (std::size_t i = 0; i < n; ++i) axisScratch_[i] = component(s.position(i));
      const std::size_t k = n / 100;
      std::nth_element(axisScratch_.begin(), axisScratch_.begin() + k, axisScratch_.end());
      a = axisScratch_[k];
      std::nth_element(axisScratch_.begin(), axisScratch_.end() - 1 - k, axisScratch_.end());
      b = axisScratch_[n - 1 - k];
    };
    central([](const Vec3& r) { return r.x; }, lo.x, hi.x);
    central([](const Vec3& r) { return r.y; }, lo.y, hi.y);
    central([](const Vec3& r) { return r.z; }, lo.z, hi.z);
    extent = {span(lo.x, hi.x), span(lo.y, hi.y), span(lo.z, hi.z)};
    dims = cellsFor(cell);
  }
  while (dims[0] * dims[1] * dims[2] > maxCells) {
    cell *= 1.5;
    dims = cellsFor(cell);
  }
  const auto nx = static_cast<std::size_t>(dims[0]), ny = static_cast<std::size_t>(dims[1]),
             nz = static_cast<std::size_t>(dims[2]);
  const double inv = 1.0 / cell;
  auto coord = [&](double x, double x0, std::size_t nmax) {
    // Compared as doubles before the cast: (x - x0) * inv may be inf or beyond size_t.
    const double u = std::max(0.0, (x - x0) * inv);
    return u < static_cast<double>(nmax - 1) ? static_cast<std::size_t>(u) : nmax - 1;
  };
  // Counting sort of the particles by cell.
  cellOf_.resize(n);
  cellStart_.assign(nx * ny * nz + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& r = s.position(i);
    const std::size_t c =
        (coord(r.z, lo.z, nz) * ny + coord(r.y, lo.y, ny)) * nx + coord(r.x, lo.x, nx);
    cellOf_[i] = static_cast<std::uint32_t>(c);
    cellStart_[c + 1] += 1;
  }
  for (std::size_t c = 0; c + 1 < cellStart_.size(); ++c) cellStart_[c + 1] += cellStart_[c];
  sorted_.resize(n);
  {
    std::vector<std::uint32_t> fill(cellStart_.begin(), cellStart_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) sorted_[fill[cellOf_[i]]++] = static_cast<std::uint32_t>(i);
  }
  // Threads scan contiguous particle ranges into their own buffers, which are then joined in
  // range order: the list (and each particle's neighbour order) is the same for any thread
  // count.
  const int threads = omp_get_max_threads();
  threadBuffers_.resize(static_cast<std::size_t>(threads));
  for (auto& b : threadBuffers_) b.clear(); // fewer threads may run than asked for
#pragma omp parallel num_threads(threads)
  {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    const auto nt = static_cast<std::size_t>(omp_get_num_threads());
    const std::size_t begin = n * t / nt, end = n * (t + 1) / nt;
    std::vector<std::uint32_t>& buf = threadBuffers_[t];
    for (std::size_t i = begin; i < end; ++i) {
      const std::size_t c = cellOf_[i];
      const std::size_t cx = c % nx, cy = (c / nx) % ny, cz = c / (nx * ny);
      const Vec3& ri = s.position(i);
      const double rad = s.radius(i);
      const std::size_t before = buf.size();
      for (std::size_t z = cz > 0 ? cz - 1 : 0; z <= std::min(cz + 1, nz - 1); ++z)
        for (std::size_t y = cy > 0 ? cy - 1 : 0; y <= std::min(cy + 1, ny - 1); ++y)
          for (std::size_t x = cx > 0 ? cx - 1 : 0; x <= std::min(cx + 1, nx - 1); ++x) {
            const std::size_t cc = (z * ny + y) * nx + x;
            for (std::size_t k = cellStart_[cc]; k < cellStart_[cc + 1]; ++k) {
              const std::uint32_t j = sorted_[k];
              if (j == i) continue;
              const double range = rule_.range(rad, s.radius(j)) + skin_;
              if (norm2(s.position(j) - ri) < range * range) buf.push_back(j);
            }
          }
      offsets_[i + 1] = static_cast<std::uint32_t>(buf.size() - before); // a count for now
    }
  }
  for (std::size_t i = 0; i < n; ++i) offsets_[i + 1] += offsets_[i];
  indices_.resize(offsets_[n]);
  std::size_t at = 0;
  for (std::size_t t = 0; t < static_cast<std::size_t>(threads); ++t) {
    std::copy(threadBuffers_[t].begin(), threadBuffers_[t].end(), indices_.begin() + at);
    at += threadBuffers_[t].size();
  }
}

} // namespace electrodem
