#pragma once
// Printed-line metrics: the width, thickness profiles across and
// along, overspray and line-edge roughness of a printed track, from the deposit's height map
// (sim/deposit.hpp) in track coordinates (s along, w across). Pure computation, no I/O;
// definitions and formulas in docs/printing.md "Printed-line metrics".
#include "electrodem/core/vec3.hpp"

#include <cstddef>
#include <optional>
#include <utility>
#include <vector>

namespace electrodem {

struct DepositMetrics;
struct NozzlePath;
class ParticleStore;

/// The track: a direction and a point of its centre line (both projected onto the substrate
/// plane), and where the nozzle passed.
struct LineTrack {
  Vec3 direction{0.0, 1.0, 0.0}; ///< the direction of travel (normalised on use)
  Vec3 point;                    ///< a point of the intended centre line [m]
  /// Two points the nozzle passed between (their projections give the along-track range,
  /// cut to the height map's extent); unset: the extent of the map's covered cells.
  std::optional<std::pair<Vec3, Vec3>> passed;
};

/// The track of a `line` nozzle path that emits over [start, stop], at time t: its
/// direction and origin, passed from position(start) to position(min(t, stop)); nullopt for
/// another path kind, or when t < start (nothing emitted yet: an empty range is given).
std::optional<LineTrack> lineTrackOf(const NozzlePath& path, double start, double stop, double t);

struct LineOptions {
  /// The width is the full width at fraction x the peak height, in (0, 1).
  double fraction = 0.5;
  /// Length of an along-track slice [m]; 0: four height-map cells; at least one cell.
  double sliceLength = 0.0;
  /// Dropped at each end of the along-track range (start and stop transients) [m], >= 0.
  double trim = 0.0;
  /// Width of a cross-track bin [m]; below the map's cell (0 included): the cell.
  double binWidth = 0.0;
};

/// The metrics (docs/printing.md); NaN where undefined (no deposit in the range, fewer than
/// two slices with edges for the roughness).
struct LineMetrics {
  bool valid = false; ///< something deposited in the along-track range
  // The frame: unit vectors in the substrate plane and the centre line's point, in 3D and
  // as plane coordinates (u, v) of DepositMetrics' frame: (u, v) = c + s t + w wdir.
  Vec3 along, across, origin;
  double originU = 0.0, originV = 0.0, alongU = 0.0, alongV = 0.0, acrossU = 0.0, acrossV = 0.0;
  double sLo = 0.0, sHi = 0.0; ///< the along-track range used (after the trim) [m]
  double binWidth = 0.0, sliceLength = 0.0, fraction = 0.5;
  /// The cross-track profile h(w): bin centres [m] and mean heights over the range [m].
  std::vector<double> profileW, profileH;
  double peak = 0.0, peakW = 0.0; ///< the largest h(w) and where [m]
  /// The band around the peak where h(w) >= fraction x peak: its edges (linear interpolation
  /// between bin centres), its width and centre (the centre line's offset from `point`) [m].
  double leftEdge = 0.0, rightEdge = 0.0, width = 0.0, centreOffset = 0.0;
  double meanThickness = 0.0; ///< mean of h(w) over the bins inside the band [m]
  /// Their population standard deviation / their mean: the cross-track non-uniformity (a
  /// raster patch's pass ripple; a line's dome); NaN with fewer than two bins.
  double thicknessCv = 0.0;
  double crossSection = 0.0; ///< sum of h(w) dw over the whole profile [m^2]
  /// Per slice of the range: its centre s, the mean height inside the band, its edges and
  /// centre (NaN where the slice's profile does not reach the level) [m].
  std::vector<double> sliceS, sliceH, sliceLeft, sliceRight;
  std::size_t slices = 0, slicesUsed = 0;
  /// Line-edge roughness: the standard deviations (1 sigma, over the slices with edges) of
  /// the left and right edges, their mean, 3 x the mean, and the centre line's [m].
  double lerLeft = 0.0, lerRight = 0.0, ler = 0.0, ler3Sigma = 0.0, centreWander = 0.0;
  /// Deposited mass, and the part whose centre projects outside the band [kg]; their ratio.
  double depositedMass = 0.0, outsideMass = 0.0, oversprayFraction = 0.0;

  /// Plane coordinates (u, v) of the track point (s, w).
  std::pair<double, double> uvOf(double s, double w) const {
    return {originU + s * alongU + w * acrossU, originV + s * alongV + w * acrossV};
  }
};

/// The metrics of the deposit m (its height map, plane frame and deposited flags) of the
/// particles; throws InvalidArgument for a zero direction, a direction normal to the
/// substrate, or options out of range.
LineMetrics computeLine(const DepositMetrics& m, const ParticleStore& particles,
                        const LineTrack& track, const LineOptions& options = {});

} // namespace electrodem
