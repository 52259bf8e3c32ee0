#pragma once
// A plane wall or substrate: what the contact laws and the renderer need of it.
#include "electrodem/geometry/contact_geometry.hpp"

#include <cstdint>

namespace electrodem {

/// A plane wall or substrate (MODEL.md §7, §12.14): contact, dissipation, friction and
/// bonding only, with its own species (stiffness etc.) and temperature.
struct Wall {
  Plane plane;
  std::uint32_t species = 0;
  double temperature = 300.0;
};

} // namespace electrodem
