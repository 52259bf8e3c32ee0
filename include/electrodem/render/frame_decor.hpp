#pragma once
// What a frame picture shows besides the particles, so a reader can read it: a scale bar, the
// world axes, the species legend and the applied fields (an arrow with the magnitude, and a
// tint where a field acts only in part of space).
#include "electrodem/core/vec3.hpp"

#include <optional>
#include <string>
#include <vector>

namespace electrodem::render {

/// One applied field as the picture shows it: its uniform value and where it acts.
struct FieldOverlay {
  std::string symbol;   ///< "E", "B"
  std::string unit;     ///< "N/C", "T"
  Vec3 value;           ///< the uniform value (zero with a map alone)
  bool fromMap = false; ///< a field map adds to it (drawn as "+ map")
  enum class Where { Everywhere, HalfSpace, Box } where = Where::Everywhere;
  Vec3 normal{1.0, 0.0, 0.0}; ///< HalfSpace: acts where normal . r < offset
  double offset = 0.0;
  Vec3 lo, hi; ///< Box: acts inside [lo, hi]
};

/// The decorations of a frame. Defaults: a scale bar and the axes, no legend, no field.
struct FrameDecor {
  std::vector<std::string> speciesNames; ///< by species id ("" leaves one out); none: no legend
  std::vector<FieldOverlay> fields;
  bool scaleBar = true;
  bool axes = true;
};

/// The scale bar's length for a view `width` metres wide: the largest 1, 2 or 5 times a power
/// of ten that is at most a quarter of it. width must be positive and finite.
double scaleBarLength(double width);

/// A length with an SI prefix and at most 3 significant digits: "0.5 m" stays "0.5 m" below
/// 1 m down to 0.1 m; "20 mm", "20 µm", "3 nm"; "2 km".
std::string lengthLabel(double metres);

/// A field's magnitude with an SI prefix: "100 N/C", "2.5 kN/C", "5 mT".
std::string magnitudeLabel(double value, const std::string& unit);

} // namespace electrodem::render
