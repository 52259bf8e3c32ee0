#include "electrodem/sim/domain.hpp"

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

} // namespace electrodem
