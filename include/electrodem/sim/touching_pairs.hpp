#pragma once
// The touching pairs of a contact list, each once: what the analyses and the between-step
// processes (conductivity, charging) visit.
#include "electrodem/geometry/contact_geometry.hpp"
#include "electrodem/neighbor/neighbor_list.hpp"
#include "electrodem/state/particles.hpp"

#include <cstdint>

namespace electrodem {

/// Calls f(i, j, g) for every pair i < j of the list that touches (g: the pair's geometry
/// seen from i, the partner at its periodic image), in list order.
template <class F>
void forEachTouchingPair(const NeighborList& list, const ParticleStore& s, F&& f) {
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto partners = list.neighbors(i);
    for (std::size_t k = 0; k < partners.size(); ++k) {
      const std::uint32_t j = partners[k];
      if (j <= i) continue;
      const Vec3 rj = s.position(j) + list.partnerShift(list.entryBegin(i) + k);
      const ContactGeometry g = pairGeometry(s.position(i), s.radius(i), rj, s.radius(j));
      if (g.touching) f(i, static_cast<std::size_t>(j), g);
    }
  }
}

} // namespace electrodem
