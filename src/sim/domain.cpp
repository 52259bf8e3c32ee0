#include "electrodem/sim/domain.hpp"

#include "electrodem/geometry/periodic_box.hpp"
#include "electrodem/state/particles.hpp"

namespace electrodem {

std::optional<std::size_t> firstOutside(const ParticleStore& particles, const DomainBox& box) {
  for (std::size_t i = 0; i < particles.size(); ++i)
    if (!box.contains(particles.position(i))) return i;
  return std::nullopt;
}

std::vector<std::size_t> allOutside(const ParticleStore& particles, const DomainBox& box) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < particles.size(); ++i)
    if (!box.contains(particles.position(i))) out.push_back(i);
  return out;
}

bool farFromAll(const Vec3& r, std::span<const Vec3> points, double distance,
                const PeriodicBox* box) {
  const double d2 = distance * distance;
  for (const Vec3& p : points) {
    const Vec3 q = box && box->any() ? p + box->shift(box->nearest(r, p)) : p;
    if (norm2(r - q) <= d2) return false;
  }
  return true;
}

std::vector<std::size_t> allFarFrom(const ParticleStore& particles, std::span<const Vec3> points,
                                    double distance, const PeriodicBox* box) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < particles.size(); ++i)
    if (farFromAll(particles.position(i), points, distance, box)) out.push_back(i);
  return out;
}

} // namespace electrodem
