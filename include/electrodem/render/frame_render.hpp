#pragma once
// Pictures of a run (Cairo): one PNG per frame (shaded spheres seen from the side, the
// substrate drawn) and a montage of frames with time labels, like the paper's Figs. 7-12
// (docs/model.md §10).
#include "electrodem/core/vec3.hpp"
#include "electrodem/geometry/wall.hpp"
#include "electrodem/render/frame_decor.hpp"
#include "electrodem/state/particles.hpp"

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace electrodem::render {

/// A fixed orthographic side view, chosen once for a whole run. The deposition direction
/// (-x) points down the page, y runs to the right, and the view is along +z from the -z side
/// (so y right, x up is right-handed): larger z is farther away.
/// Pixel coordinates: u to the right, v downward; the view starts below a header band of
/// headerPx rows that holds the title and the time.
struct Camera {
  double yMin = -1.0, yMax = 1.0; ///< horizontal world range [m]
  double xMin = -2.5, xMax = 1.0; ///< vertical world range [m]; xMax is at the top
  double pxPerMetre = 100.0;
  int widthPx = 200;
  int heightPx = 400; ///< whole image, header included
  int headerPx = 48;

  /// Pixel position (u, v) of a world point (its z is ignored).
  std::pair<double, double> project(const Vec3& r) const {
    return {(r.y - yMin) * pxPerMetre, headerPx + (xMax - r.x) * pxPerMetre};
  }
};

/// A camera that frames the particles (with radii) and the walls whose normal lies along x
/// or y, with a margin; when no wall has its normal along x the substrate plane x = -2 is
/// framed instead. The horizontal range is centred on the particles and at least 0.8 times
/// the vertical one, so powder spreading on the substrate stays in view. Throws
/// std::invalid_argument when widthPx < 32.
Camera fitCamera(const ParticleStore& s, const std::vector<Wall>& walls, int widthPx = 600);

/// RGB colour (0..1) of a species: 0 binder blue, 1 functionalizing red, then others.
std::array<double, 3> speciesColour(std::uint32_t species);

/// One frame as a PNG of the camera's size: shaded spheres in painter's order (far first),
/// walls perpendicular to the view as lines with the solid side shaded grey, the title and
/// timeLabel(t) in the header, and decor's scale bar, axes, legend and fields. Written
/// atomically (a temporary file in the same directory, then renamed). Throws
/// std::runtime_error naming the path and Cairo's status on failure.
/// nozzles: positions drawn as small triangles pointing down the page ([[feed]]).
void writeFramePng(const ParticleStore& s, const std::vector<Wall>& walls, const Camera& cam,
                   double t, const std::string& title, const std::filesystem::path& png,
                   std::span<const Vec3> nozzles = {}, const FrameDecor& decor = {});

/// Layout of a montage: cells of the largest frame's size (scaled) plus a label strip of
/// kMontageLabelPx rows, separated and surrounded by kMontagePadPx pixels.
inline constexpr int kMontagePadPx = 8;
inline constexpr int kMontageLabelPx = 30;

/// Tiles the frame PNGs in a grid of `columns` columns (fewer if there are fewer frames),
/// row by row, with timeLabel(t) under each; `scale` resizes the frames. The image is
/// cols*w + (cols+1)*pad wide and rows*(h+label) + (rows+1)*pad high, w and h being the
/// largest frame's scaled size (rounded). Written atomically. Throws std::invalid_argument
/// when the lists differ in length, are empty, columns < 1 or scale <= 0, and
/// std::runtime_error naming the path when a frame cannot be read or `out` cannot be written.
void writeMontage(const std::vector<std::filesystem::path>& framePngs,
                  const std::vector<double>& times, const std::filesystem::path& out,
                  int columns = 4, double scale = 1.0);

/// "t = 0.1429 s": four significant digits in fixed notation, trailing zeros dropped
/// ("t = 0.3 s", "t = 0.00005 s", "t = 0 s"), the one time format of frames and montages.
std::string timeLabel(double t);

/// Width and height of a PNG file. Throws std::runtime_error naming the path on failure.
std::pair<int, int> pngSize(const std::filesystem::path& png);

/// Un-premultiplied {r, g, b, a} at pixel (x, y) of a PNG file. Throws std::runtime_error
/// naming the path when it cannot be read, std::out_of_range when (x, y) is outside.
std::array<std::uint8_t, 4> pixelAt(const std::filesystem::path& png, int x, int y);

} // namespace electrodem::render
