#include "electrodem/force/models/field_map.hpp"

#include "electrodem/core/error.hpp"

#include <cmath>

namespace electrodem {

void FieldMap::validate() const {
  constexpr const char* axis[3] = {"x", "y", "z"};
  const double h[3] = {spacing.x, spacing.y, spacing.z};
  for (int d = 0; d < 3; ++d) {
    // Trilinear interpolation needs a cell: two points along every axis.
    require(dims[d] >= 2, detail::concat("field map points along ", axis[d]).c_str(), dims[d],
            ">= 2");
    require(std::isfinite(h[d]) && h[d] > 0.0,
            detail::concat("field map spacing along ", axis[d]).c_str(), h[d], "finite and > 0");
  }
  require(isFinite(origin), "field map origin", norm(origin), "finite");
  const std::size_t n = dims[0] * dims[1] * dims[2];
  require(values.size() == n, "field map value count", values.size(),
          detail::concat("nx ny nz = ", n).c_str());
  for (std::size_t k = 0; k < values.size(); ++k)
    require(isFinite(values[k]), detail::concat("field map value ", k).c_str(), norm(values[k]),
            "finite");
}

} // namespace electrodem
