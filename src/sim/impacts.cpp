#include "electrodem/sim/impacts.hpp"

#include "electrodem/geometry/wall.hpp"
#include "electrodem/system/system.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

namespace electrodem {

ImpactRecorder::ImpactRecorder(const System& initial) {
  const ParticleStore& s = initial.particles();
  const auto& walls = initial.forceField().model().walls;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (const Wall& w : walls)
      if (touchesWall(s.position(i), s.radius(i), w)) {
        mark(s.id(i));
        break;
      }
}

void ImpactRecorder::mark(std::uint64_t id) {
  if (id >= done_.size()) done_.resize(id + 1, 0);
  done_[id] = 1;
}

void ImpactRecorder::observe(const System& sys) {
  observe(sys, {});
}

void ImpactRecorder::record(std::span<const Impact> found) {
  for (const Impact& e : found) {
    if (e.id < done_.size() && done_[e.id]) continue;
    impacts_.push_back(e);
    mark(e.id);
  }
}

std::vector<Impact> ImpactRecorder::observe(const System& sys,
                                            std::span<const std::uint8_t> counted) {
  const ParticleStore& s = sys.particles();
  const auto& walls = sys.forceField().model().walls;
  const std::size_t first = impacts_.size();
  if (walls.empty()) return {};
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!counted.empty() && !counted[i]) continue;
    const std::uint64_t id = s.id(i);
    if (id < done_.size() && done_[id]) continue;
    for (const Wall& w : walls) {
      // The normal speed towards the wall: along the plane's normal, or for a box or a mesh
      // along the normal of its first contact (docs/substrates.md).
      std::optional<Vec3> towards;
      forEachWallContact(s.position(i), s.radius(i), w, [&](const WallContact& c) {
        if (!towards) towards = c.g.n;
      });
      if (!towards) continue;
      const Vec3& v = s.velocity(i);
      const double normalSpeed = w.shape == WallShape::Plane
                                     ? -dot(v, w.plane.normal) / norm(w.plane.normal)
                                     : dot(v, *towards);
      impacts_.push_back({.id = id,
                          .species = s.species(i),
                          .t = sys.time(),
                          .speed = norm(v),
                          .normalSpeed = normalSpeed});
      mark(id);
      break;
    }
  }
  return {impacts_.begin() + static_cast<std::ptrdiff_t>(first), impacts_.end()};
}

void ImpactRecorder::resume(std::vector<Impact> earlier) {
  for (const Impact& e : earlier) mark(e.id);
  impacts_ = std::move(earlier);
}

void ImpactRecorder::rewindTo(double t) {
  while (!impacts_.empty() && impacts_.back().t > t) {
    done_[impacts_.back().id] = 0;
    impacts_.pop_back();
  }
}

std::vector<SpeedStats> impactStats(std::span<const Impact> impacts, std::size_t nSpecies,
                                    bool normal) {
  std::vector<std::vector<double>> speeds(nSpecies);
  for (const Impact& e : impacts)
    if (e.species < nSpecies) speeds[e.species].push_back(normal ? e.normalSpeed : e.speed);
  std::vector<SpeedStats> out(nSpecies);
  for (std::size_t sp = 0; sp < nSpecies; ++sp) {
    std::vector<double>& v = speeds[sp];
    if (v.empty()) continue;
    std::sort(v.begin(), v.end());
    auto quantile = [&](double p) {
      const double rank = p * static_cast<double>(v.size() - 1);
      const auto lo = static_cast<std::size_t>(std::floor(rank));
      const std::size_t hi = std::min(lo + 1, v.size() - 1);
      return v[lo] + (rank - static_cast<double>(lo)) * (v[hi] - v[lo]);
    };
    SpeedStats& st = out[sp];
    st.count = v.size();
    for (double x : v) st.mean += x;
    st.mean /= static_cast<double>(v.size());
    st.median = quantile(0.5);
    st.p10 = quantile(0.1);
    st.p90 = quantile(0.9);
    st.max = v.back();
  }
  return out;
}

} // namespace electrodem
