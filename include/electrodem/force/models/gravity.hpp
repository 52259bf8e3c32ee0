#pragma once
// Gravity, m_i g (docs/model.md §1, (2.1)).
#include "electrodem/core/vec3.hpp"

namespace electrodem {

struct GravityLaw {
  Vec3 g{-9.81, 0.0, 0.0}; ///< [m/s^2]; the paper's examples' (the scenario default)
  Vec3 force(double mass) const { return mass * g; }
};

} // namespace electrodem
