// Pictures of a run (Cairo). See include/electrodem/render/frame_render.hpp.
#include "electrodem/render/frame_render.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/io/files.hpp"

#include "frame_decor_draw.hpp"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <numbers>
#include <numeric>
#include <stdexcept>

namespace electrodem::render {
namespace {

constexpr double kAxisTol = 0.999; // |n.x| above this: the wall is seen edge-on as a line
constexpr const char* kFont = "DejaVu Sans";

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDeleter {
  void operator()(cairo_t* c) const { cairo_destroy(c); }
};
using SurfacePtr = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;
using ContextPtr = std::unique_ptr<cairo_t, ContextDeleter>;

/// A picture that cairo cannot make (no memory for its image, say) is an output error (exit
/// 4: the run's other files are kept), not a numerical failure.
[[noreturn]] void fail(const std::string& what, const std::filesystem::path& p, cairo_status_t st) {
  throw OutputError(what + " '" + p.string() + "': " + cairo_status_to_string(st));
}

void check(cairo_status_t st, const std::string& what, const std::filesystem::path& p) {
  if (st != CAIRO_STATUS_SUCCESS) fail(what, p, st);
}

/// A PNG read back (for the montage). A file that is missing or unreadable is an output
/// folder problem (OutputError, exit 4), not a numerical one.
SurfacePtr loadPng(const std::filesystem::path& p) {
  SurfacePtr s(cairo_image_surface_create_from_png(p.c_str()));
  const cairo_status_t st = cairo_surface_status(s.get());
  if (st != CAIRO_STATUS_SUCCESS)
    throw OutputError("cannot read PNG '" + p.string() + "' back: " + cairo_status_to_string(st));
  return s;
}

/// Encodes the surface as PNG in memory and writes it with writeFileAtomically: a unique
/// temporary name beside `out` (two writers never share one), fsync, rename; nothing partial
/// is left when a write fails (ENOSPC, EFBIG).
void writeAtomically(cairo_surface_t* surface, const std::filesystem::path& out) {
  std::string bytes;
  auto append = [](void* closure, const unsigned char* data, unsigned int length) {
    static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
    return CAIRO_STATUS_SUCCESS;
  };
  const cairo_status_t st = cairo_surface_write_to_png_stream(surface, append, &bytes);
  if (st != CAIRO_STATUS_SUCCESS)
    throw OutputError("cannot encode PNG '" + out.string() + "': " + cairo_status_to_string(st));
  writeFileAtomically(out, bytes);
}

std::array<double, 3> mix(const std::array<double, 3>& a, const std::array<double, 3>& b,
                          double f) {
  return {a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f, a[2] + (b[2] - a[2]) * f};
}

void addStop(cairo_pattern_t* p, double offset, const std::array<double, 3>& c) {
  cairo_pattern_add_color_stop_rgb(p, offset, c[0], c[1], c[2]);
}

void drawSphere(cairo_t* cr, double u, double v, double r, const std::array<double, 3>& c) {
  if (r < 1.5) { // too small for shading: a flat disc of at least a pixel
    cairo_set_source_rgb(cr, c[0], c[1], c[2]);
    cairo_arc(cr, u, v, std::max(r, 0.6), 0.0, 2.0 * std::numbers::pi);
    cairo_fill(cr);
    return;
  }
  cairo_pattern_t* g = cairo_pattern_create_radial(u - 0.35 * r, v - 0.35 * r, 0.05 * r, u, v, r);
  addStop(g, 0.0, mix(c, {1.0, 1.0, 1.0}, 0.7));
  addStop(g, 0.55, c);
  addStop(g, 1.0, mix(c, {0.0, 0.0, 0.0}, 0.55));
  cairo_set_source(cr, g);
  cairo_arc(cr, u, v, r, 0.0, 2.0 * std::numbers::pi);
  cairo_fill(cr);
  cairo_pattern_destroy(g);
}

void showText(cairo_t* cr, const std::string& s, double u, double v, double size, bool bold,
              double align) { // align: 0 left, 0.5 centre, 1 right of u
  cairo_select_font_face(cr, kFont, CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  cairo_move_to(cr, u - align * e.x_advance, v);
  cairo_show_text(cr, s.c_str());
}

bool finite(const Vec3& r) {
  return std::isfinite(r.x) && std::isfinite(r.y) && std::isfinite(r.z);
}

} // namespace

Camera fitCamera(const ParticleStore& s, const std::vector<Wall>& walls, int widthPx) {
  if (widthPx < 32)
    throw std::invalid_argument("fitCamera: widthPx must be >= 32, got " + std::to_string(widthPx));
  constexpr double inf = std::numeric_limits<double>::infinity();
  double x0 = inf, x1 = -inf, y0 = inf, y1 = -inf; // particles
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Vec3& r = s.position(i);
    if (!finite(r)) continue;
    const double R = s.radius(i);
    x0 = std::min(x0, r.x - R), x1 = std::max(x1, r.x + R);
    y0 = std::min(y0, r.y - R), y1 = std::max(y1, r.y + R);
  }
  if (!(x0 <= x1)) x0 = -2.0, x1 = 1.0, y0 = -1.0, y1 = 1.0; // no particles
  double wx0 = x0, wx1 = x1, wy0 = y0, wy1 = y1;             // with walls
  bool xWall = false;
  double lowestWall = inf;
  for (const Wall& w : walls) {
    if (w.shape != WallShape::Plane) { // a box or a mesh: its bounds in view
      const Vec3 lo = w.shape == WallShape::Box ? w.box.lo : w.mesh->lo();
      const Vec3 hi = w.shape == WallShape::Box ? w.box.hi : w.mesh->hi();
      wx0 = std::min(wx0, lo.x), wx1 = std::max(wx1, hi.x);
      wy0 = std::min(wy0, lo.y), wy1 = std::max(wy1, hi.y);
      continue;
    }
    const Vec3& n = w.plane.normal;
    if (std::abs(n.x) > kAxisTol && std::isfinite(w.plane.point.x)) {
      xWall = true;
      wx0 = std::min(wx0, w.plane.point.x), wx1 = std::max(wx1, w.plane.point.x);
      lowestWall = std::min(lowestWall, w.plane.point.x);
    } else if (std::abs(n.y) > kAxisTol && std::isfinite(w.plane.point.y)) {
      wy0 = std::min(wy0, w.plane.point.y), wy1 = std::max(wy1, w.plane.point.y);
    }
  }
  if (!xWall) wx0 = std::min(wx0, -2.0), wx1 = std::max(wx1, -2.0), lowestWall = -2.0;
  double span = std::max(wx1 - wx0, 1e-9);
  const double margin = 0.05 * span;
  Camera c;
  c.xMax = wx1 + margin;
  // Room below the lowest wall for the substrate band.
  c.xMin = std::min(wx0 - margin, lowestWall - 0.06 * span);
  span = c.xMax - c.xMin;
  const double mid = 0.5 * (y0 + y1);
  const double half =
      std::max({0.5 * (wy1 - wy0) + margin, mid - wy0 + margin, wy1 - mid + margin, 0.4 * span});
  c.yMin = mid - half, c.yMax = mid + half;
  c.widthPx = widthPx;
  c.pxPerMetre = widthPx / (c.yMax - c.yMin);
  c.headerPx = std::max(40, widthPx / 12);
  c.heightPx = c.headerPx + static_cast<int>(std::lround(span * c.pxPerMetre));
  return c;
}

std::array<double, 3> speciesColour(std::uint32_t species) {
  static constexpr std::array<std::array<double, 3>, 8> palette{{
      {0.16, 0.35, 0.85}, // binder blue
      {0.84, 0.14, 0.13}, // functionalizing red
      {0.15, 0.62, 0.25}, // green
      {0.95, 0.60, 0.10}, // orange
      {0.55, 0.30, 0.75}, // purple
      {0.10, 0.65, 0.70}, // teal
      {0.85, 0.40, 0.65}, // pink
      {0.55, 0.45, 0.30}, // brown
  }};
  return palette[species % palette.size()];
}

void writeFramePng(const ParticleStore& s, const std::vector<Wall>& walls, const Camera& cam,
                   double t, const std::string& title, const std::filesystem::path& png,
                   std::span<const Vec3> nozzles, const FrameDecor& decor) {
  if (cam.widthPx <= 0 || cam.heightPx <= 0)
    throw std::invalid_argument("writeFramePng: camera has no pixels");
  SurfacePtr surface(cairo_image_surface_create(CAIRO_FORMAT_RGB24, cam.widthPx, cam.heightPx));
  check(cairo_surface_status(surface.get()), "cannot create image for", png);
  ContextPtr ctx(cairo_create(surface.get()));
  cairo_t* cr = ctx.get();
  const double W = cam.widthPx, H = cam.heightPx, top = cam.headerPx;

  cairo_set_source_rgb(cr, 1.0, 1.0, 1.0);
  cairo_paint(cr);

  // View area: clip so nothing spills into the header.
  cairo_save(cr);
  cairo_rectangle(cr, 0.0, top, W, H - top);
  cairo_clip(cr);

  detail::drawFieldRegions(cr, cam, decor);

  // Walls seen edge-on: the solid side shaded, then the plane as a line.
  const double lw = std::max(2.0, W / 250.0);
  for (const Wall& w : walls) {
    if (w.shape != WallShape::Plane) continue; // drawn below
    const Vec3& n = w.plane.normal;
    const auto [u, v] = cam.project(w.plane.point);
    if (std::abs(n.x) > kAxisTol) { // horizontal line; solid side is -n
      cairo_set_source_rgb(cr, 0.74, 0.74, 0.74);
      if (n.x > 0)
        cairo_rectangle(cr, 0.0, v, W, H - v);
      else
        cairo_rectangle(cr, 0.0, top, W, v - top);
      cairo_fill(cr);
      cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
      cairo_set_line_width(cr, lw);
      cairo_move_to(cr, 0.0, v), cairo_line_to(cr, W, v);
      cairo_stroke(cr);
      // Sized with the picture, so that it stays readable in a montage's scaled cells.
      const double band = n.x > 0 ? H - v : v - top,
                   fs = std::min(0.45 * band, std::max(12.0, W / 32.0));
      if (fs >= 8.0) { // name the plane inside its band
        char buf[64];
        std::snprintf(buf, sizeof buf, "%s x = %g m", n.x > 0 ? "substrate" : "wall",
                      w.plane.point.x);
        cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
        showText(cr, buf, 0.02 * W,
                 n.x > 0 ? v + 0.5 * band + 0.35 * fs : v - 0.5 * band + 0.35 * fs, fs, false, 0.0);
      }
    } else if (std::abs(n.y) > kAxisTol) { // vertical line
      cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
      if (n.y > 0)
        cairo_rectangle(cr, 0.0, top, u, H - top);
      else
        cairo_rectangle(cr, u, top, W - u, H - top);
      cairo_fill(cr);
      cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
      cairo_set_line_width(cr, lw * 0.6);
      cairo_move_to(cr, u, top), cairo_line_to(cr, u, H);
      cairo_stroke(cr);
    }
  }

  // Boxes as their projected rectangle, meshes as their projected triangles (outlines).
  for (const Wall& w : walls) {
    if (w.shape == WallShape::Box) {
      const auto [u0, v0] = cam.project(w.box.lo);
      const auto [u1, v1] = cam.project(w.box.hi);
      cairo_rectangle(cr, std::min(u0, u1), std::min(v0, v1), std::abs(u1 - u0), std::abs(v1 - v0));
      cairo_set_source_rgb(cr, 0.74, 0.74, 0.74);
      cairo_fill_preserve(cr);
      cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
      cairo_set_line_width(cr, lw * 0.6);
      cairo_stroke(cr);
    } else if (w.shape == WallShape::Mesh) {
      cairo_set_source_rgb(cr, 0.35, 0.35, 0.35);
      cairo_set_line_width(cr, 1.0);
      for (std::size_t t = 0; t < w.mesh->size(); ++t) {
        const auto& tr = w.mesh->triangle(t);
        for (int k = 0; k < 3; ++k) {
          const auto [u, v] = cam.project(tr[static_cast<std::size_t>(k)]);
          k == 0 ? cairo_move_to(cr, u, v) : cairo_line_to(cr, u, v);
        }
        cairo_close_path(cr);
      }
      cairo_stroke(cr);
    }
  }

  // Painter's order: farthest (largest z) first.
  // Ties in id order, so the picture does not depend on the store's order.
  std::vector<std::size_t> order = s.idOrder();
  std::erase_if(order, [&](std::size_t i) { return !finite(s.position(i)); });
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return s.position(a).z > s.position(b).z; });
  for (std::size_t i : order) {
    const auto [u, v] = cam.project(s.position(i));
    const double r = s.radius(i) * cam.pxPerMetre;
    if (u + r < 0 || u - r > W || v + r < top || v - r > H) continue;
    drawSphere(cr, u, v, r, speciesColour(s.species(i)));
  }
  // Nozzles: a triangle whose tip is at the nozzle, pointing down the page (the feed's -x).
  const double nz = std::max(6.0, W / 60.0);
  for (const Vec3& p : nozzles) {
    if (!finite(p)) continue;
    const auto [u, v] = cam.project(p);
    cairo_move_to(cr, u, v);
    cairo_line_to(cr, u - 0.6 * nz, v - nz);
    cairo_line_to(cr, u + 0.6 * nz, v - nz);
    cairo_close_path(cr);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 1.0, 0.85, 0.2);
    cairo_set_line_width(cr, 1.0);
    cairo_stroke(cr);
  }
  detail::drawOverlays(cr, cam, decor);
  cairo_restore(cr);

  // Header: title left, time right, a rule below.
  cairo_set_source_rgb(cr, 0.0, 0.0, 0.0);
  const double fs = std::clamp(top * 0.38, 10.0, 28.0);
  const double baseline = top * 0.5 + fs * 0.35;
  const std::string time = timeLabel(t);
  showText(cr, time, W - 0.03 * W, baseline, fs, false, 1.0);
  cairo_text_extents_t e;
  cairo_text_extents(cr, time.c_str(), &e);
  // Title in the space left of the time (shrunk to fit).
  double tfs = fs;
  cairo_select_font_face(cr, kFont, CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
  cairo_set_font_size(cr, tfs);
  cairo_text_extents_t te;
  cairo_text_extents(cr, title.c_str(), &te);
  const double room = W * 0.91 - e.x_advance;
  if (te.x_advance > room && te.x_advance > 0) tfs = std::max(6.0, tfs * room / te.x_advance);
  showText(cr, title, 0.03 * W, baseline, tfs, true, 0.0);
  cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
  cairo_set_line_width(cr, 1.0);
  cairo_move_to(cr, 0.0, top - 0.5), cairo_line_to(cr, W, top - 0.5);
  cairo_stroke(cr);

  check(cairo_status(cr), "cannot draw", png);
  cairo_surface_flush(surface.get());
  writeAtomically(surface.get(), png);
}

std::string timeLabel(double t) {
  char buf[64];
  if (!std::isfinite(t) || t == 0.0) {
    std::snprintf(buf, sizeof buf, "t = %g s", t);
    return buf;
  }
  // Four significant digits, fixed: decimals = 3 - floor(log10 |t|), at least 0.
  const int decimals = std::clamp(3 - static_cast<int>(std::floor(std::log10(std::abs(t)))), 0, 15);
  std::snprintf(buf, sizeof buf, "%.*f", decimals, t);
  std::string s = buf;
  if (s.find('.') != std::string::npos) {
    s.erase(s.find_last_not_of('0') + 1);
    if (s.back() == '.') s.pop_back();
  }
  return "t = " + s + " s";
}

void writeMontage(const std::vector<std::filesystem::path>& framePngs,
                  const std::vector<double>& times, const std::filesystem::path& out, int columns,
                  double scale) {
  if (framePngs.empty() || framePngs.size() != times.size())
    throw std::invalid_argument("writeMontage: need as many times as frames, and at least one");
  if (columns < 1 || !(scale > 0))
    throw std::invalid_argument("writeMontage: columns must be >= 1 and scale > 0");
  std::vector<SurfacePtr> frames;
  int w = 0, h = 0;
  for (const auto& p : framePngs) {
    frames.push_back(loadPng(p));
    w = std::max(w, static_cast<int>(
                        std::lround(cairo_image_surface_get_width(frames.back().get()) * scale)));
    h = std::max(h, static_cast<int>(
                        std::lround(cairo_image_surface_get_height(frames.back().get()) * scale)));
  }
  const int n = static_cast<int>(frames.size());
  const int cols = std::min(columns, n), rows = (n + cols - 1) / cols;
  const int pad = kMontagePadPx, label = kMontageLabelPx;
  const int W = cols * w + (cols + 1) * pad, H = rows * (h + label) + (rows + 1) * pad;
  SurfacePtr surface(cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H));
  check(cairo_surface_status(surface.get()), "cannot create image for", out);
  ContextPtr ctx(cairo_create(surface.get()));
  cairo_t* cr = ctx.get();
  cairo_set_source_rgb(cr, 1.0, 1.0, 1.0);
  cairo_paint(cr);
  for (int k = 0; k < n; ++k) {
    const int col = k % cols, row = k / cols;
    const double x = pad + col * (w + pad), y = pad + row * (h + label + pad);
    cairo_save(cr);
    cairo_translate(cr, x, y);
    cairo_scale(cr, scale, scale);
    cairo_set_source_surface(cr, frames[k].get(), 0.0, 0.0);
    cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_GOOD);
    cairo_paint(cr);
    cairo_restore(cr);
    cairo_set_source_rgb(cr, 0.55, 0.55, 0.55);
    cairo_set_line_width(cr, 1.0);
    cairo_rectangle(cr, x - 0.5, y - 0.5, w + 1.0, h + 1.0);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.0, 0.0, 0.0);
    showText(cr, timeLabel(times[k]), x + 0.5 * w, y + h + label * 0.72, label * 0.55, false, 0.5);
  }
  check(cairo_status(cr), "cannot draw", out);
  cairo_surface_flush(surface.get());
  writeAtomically(surface.get(), out);
}

std::pair<int, int> pngSize(const std::filesystem::path& png) {
  const SurfacePtr s = loadPng(png);
  return {cairo_image_surface_get_width(s.get()), cairo_image_surface_get_height(s.get())};
}

std::array<std::uint8_t, 4> pixelAt(const std::filesystem::path& png, int x, int y) {
  const SurfacePtr s = loadPng(png);
  cairo_surface_flush(s.get());
  const int w = cairo_image_surface_get_width(s.get());
  const int h = cairo_image_surface_get_height(s.get());
  if (x < 0 || y < 0 || x >= w || y >= h)
    throw std::out_of_range("pixelAt: (" + std::to_string(x) + ", " + std::to_string(y) +
                            ") outside " + png.string());
  const cairo_format_t fmt = cairo_image_surface_get_format(s.get());
  if (fmt != CAIRO_FORMAT_ARGB32 && fmt != CAIRO_FORMAT_RGB24)
    throw std::runtime_error("pixelAt: unexpected pixel format in '" + png.string() + "'");
  const unsigned char* data = cairo_image_surface_get_data(s.get());
  const int stride = cairo_image_surface_get_stride(s.get());
  std::uint32_t px = 0;
  std::memcpy(&px, data + static_cast<std::size_t>(y) * stride + 4 * static_cast<std::size_t>(x),
              4);
  std::uint32_t a = fmt == CAIRO_FORMAT_RGB24 ? 255u : (px >> 24) & 0xffu;
  auto un = [a](std::uint32_t c) -> std::uint8_t {
    if (a == 0) return 0;
    return static_cast<std::uint8_t>(std::min<std::uint32_t>(255u, (c * 255u + a / 2) / a));
  };
  return {un((px >> 16) & 0xffu), un((px >> 8) & 0xffu), un(px & 0xffu),
          static_cast<std::uint8_t>(a)};
}

} // namespace electrodem::render
