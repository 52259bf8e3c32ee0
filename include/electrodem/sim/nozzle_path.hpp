#pragma once
// Where a feed's nozzle is at time t: fixed, a straight line at a speed, a
// serpentine raster of straight passes, or a polyline with a speed per segment. Pure
// functions of t (no state), so a resumed run finds the nozzle where the uninterrupted one
// had it. docs/printing.md.
#include "electrodem/core/vec3.hpp"

#include <cstddef>
#include <vector>

namespace electrodem {

struct NozzlePath {
  enum class Kind { Fixed, Line, Raster, Polyline };
  Kind kind = Kind::Fixed;
  /// Fixed: the position; Line: the position at t = 0; Raster: the first pass's start.
  Vec3 origin;
  /// Line: the direction of travel (normalised on use); Raster: the pass direction u.
  Vec3 direction{1.0, 0.0, 0.0};
  /// Raster: the step direction v from one pass to the next (normalised on use; its part
  /// along u is removed).
  Vec3 step{0.0, 1.0, 0.0};
  double speed = 0.0;         ///< Line, Raster: path speed [m/s]
  double width = 0.0;         ///< Raster: the length of one pass [m]
  double pitch = 0.0;         ///< Raster: the distance between passes [m]
  std::size_t passes = 1;     ///< Raster: the number of passes
  std::vector<Vec3> points;   ///< Polyline: the corners, in order (>= 2)
  std::vector<double> speeds; ///< Polyline: one speed per segment (points.size() - 1)

  /// Throws InvalidArgument naming the bad value (a speed <= 0 where one moves, a zero
  /// direction, a raster with width or pitch <= 0, a polyline with < 2 points, a zero-length
  /// segment or the wrong number of speeds).
  void validate() const;
  /// The nozzle's position at time t (t < 0 counts as 0). A raster or polyline stays at its
  /// last point once the path is run through.
  Vec3 position(double t) const;
  /// d position / dt at time t (zero for Fixed, before 0 and after the end; at a corner the
  /// velocity of the segment that starts there).
  Vec3 velocity(double t) const;
  /// The path's length [m] (Fixed: 0; Line: infinite).
  double length() const;
  /// The time the path ends [s] (Fixed: 0; Line: infinite).
  double duration() const;
  /// Raster and polyline as corners and speeds (a raster: 2 * passes corners, the passes
  /// along u joined by steps of `pitch` along v, all at `speed`).
  void corners(std::vector<Vec3>& pts, std::vector<double>& spd) const;
};

} // namespace electrodem
