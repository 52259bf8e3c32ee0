// A frame's decorations (render/frame_decor.hpp): the field regions under the particles; the
// scale bar, the axes, the legend and the field arrows over them, each on a pale backing so
// it stays readable over spheres.
#include "frame_decor_draw.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>

namespace electrodem::render {

namespace {

constexpr const char* kFont = "DejaVu Sans";

/// "%.3g" of value / 10^e with a prefix, for the powers of ten in prefixes.
std::string prefixed(double value, const std::string& unit) {
  static constexpr std::array<std::pair<int, const char*>, 9> kPrefixes{{{12, "T"},
                                                                         {9, "G"},
                                                                         {6, "M"},
                                                                         {3, "k"},
                                                                         {0, ""},
                                                                         {-3, "m"},
                                                                         {-6, "µ"},
                                                                         {-9, "n"},
                                                                         {-12, "p"}}};
  char buf[64];
  if (value == 0.0 || !std::isfinite(value)) {
    std::snprintf(buf, sizeof buf, "%g %s", value, unit.c_str());
    return buf;
  }
  for (const auto& [e, p] : kPrefixes) {
    const double scaled = value / std::pow(10.0, e);
    if (std::abs(scaled) >= 0.9995 || e == -12) {
      std::snprintf(buf, sizeof buf, "%.3g %s%s", scaled, p, unit.c_str());
      return buf;
    }
  }
  return {};
}

void textExtents(cairo_t* cr, const std::string& s, double size, bool bold,
                 cairo_text_extents_t& e) {
  cairo_select_font_face(cr, kFont, CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents(cr, s.c_str(), &e);
}

void text(cairo_t* cr, const std::string& s, double u, double v, double size, double align = 0.0) {
  cairo_text_extents_t e;
  textExtents(cr, s, size, false, e);
  cairo_move_to(cr, u - align * e.x_advance, v);
  cairo_show_text(cr, s.c_str());
}

double textWidth(cairo_t* cr, const std::string& s, double size) {
  cairo_text_extents_t e;
  textExtents(cr, s, size, false, e);
  return e.x_advance;
}

/// A pale backing behind a block of text or symbols.
void backing(cairo_t* cr, double u, double v, double w, double h) {
  cairo_set_source_rgba(cr, 1.0, 1.0, 1.0, 0.78);
  cairo_rectangle(cr, u, v, w, h);
  cairo_fill(cr);
}

/// An arrow from (u, v) along the unit pixel direction (du, dv), `length` pixels long.
void arrow(cairo_t* cr, double u, double v, double du, double dv, double length, double width) {
  const double tipU = u + du * length, tipV = v + dv * length, head = 0.35 * length;
  cairo_set_line_width(cr, width);
  cairo_move_to(cr, u, v);
  cairo_line_to(cr, tipU - du * 0.6 * head, tipV - dv * 0.6 * head);
  cairo_stroke(cr);
  cairo_move_to(cr, tipU, tipV);
  cairo_line_to(cr, tipU - du * head - dv * 0.45 * head, tipV - dv * head + du * 0.45 * head);
  cairo_line_to(cr, tipU - du * head + dv * 0.45 * head, tipV - dv * head - du * 0.45 * head);
  cairo_close_path(cr);
  cairo_fill(cr);
}

std::array<double, 3> tintOf(const FieldOverlay& f) {
  return f.symbol == "B" ? std::array<double, 3>{0.15, 0.65, 0.30}
                         : std::array<double, 3>{1.0, 0.72, 0.0};
}

/// The view rectangle (world y right, x up) cut by the half-plane n.y y + n.x x < offset:
/// one Sutherland-Hodgman step. z is not in the view: a plane normal along z is not cut.
std::vector<std::pair<double, double>> halfPlaneInView(const Camera& cam, const Vec3& n,
                                                       double offset) {
  const std::vector<std::pair<double, double>> rect{
      {cam.yMin, cam.xMin}, {cam.yMax, cam.xMin}, {cam.yMax, cam.xMax}, {cam.yMin, cam.xMax}};
  const auto side = [&](const std::pair<double, double>& p) {
    return n.y * p.first + n.x * p.second - offset;
  };
  std::vector<std::pair<double, double>> out;
  for (std::size_t k = 0; k < rect.size(); ++k) {
    const auto& a = rect[k];
    const auto& b = rect[(k + 1) % rect.size()];
    const double sa = side(a), sb = side(b);
    if (sa < 0.0) out.push_back(a);
    if ((sa < 0.0) != (sb < 0.0)) {
      const double f = sa / (sa - sb);
      out.push_back({a.first + f * (b.first - a.first), a.second + f * (b.second - a.second)});
    }
  }
  return out;
}

} // namespace

double scaleBarLength(double width) {
  if (!(width > 0.0) || !std::isfinite(width))
    throw std::invalid_argument("scaleBarLength: the view width must be positive and finite");
  const double target = 0.25 * width;
  double best = std::pow(10.0, std::floor(std::log10(target)));
  for (double m : {2.0, 5.0})
    if (m * std::pow(10.0, std::floor(std::log10(target))) <= target * (1.0 + 1e-12))
      best = m * std::pow(10.0, std::floor(std::log10(target)));
  return best;
}

std::string lengthLabel(double metres) {
  char buf[64];
  if (metres >= 0.1 || metres == 0.0) {
    if (metres >= 1e3) return prefixed(metres, "m");
    std::snprintf(buf, sizeof buf, "%.3g m", metres);
    return buf;
  }
  return prefixed(metres, "m");
}

std::string magnitudeLabel(double value, const std::string& unit) {
  return prefixed(value, unit);
}

namespace detail {

void drawFieldRegions(cairo_t* cr, const Camera& cam, const FrameDecor& decor) {
  // A view that overflows (particles 1e308 apart) has no finite corners to cut.
  if (!std::isfinite(cam.yMax - cam.yMin) || !std::isfinite(cam.xMax - cam.xMin) ||
      !std::isfinite(cam.pxPerMetre))
    return;
  for (const FieldOverlay& f : decor.fields) {
    if (f.where == FieldOverlay::Where::Everywhere) continue;
    std::vector<std::pair<double, double>> poly; // world (y, x)
    if (f.where == FieldOverlay::Where::Box) {
      poly = {{f.lo.y, f.lo.x}, {f.hi.y, f.lo.x}, {f.hi.y, f.hi.x}, {f.lo.y, f.hi.x}};
    } else {
      if (std::abs(f.normal.z) > 0.999) continue; // the boundary is parallel to the page
      poly = halfPlaneInView(cam, f.normal, f.offset);
    }
    if (poly.size() < 3) continue;
    const auto c = tintOf(f);
    for (std::size_t k = 0; k < poly.size(); ++k) {
      const auto [u, v] = cam.project({poly[k].second, poly[k].first, 0.0});
      k == 0 ? cairo_move_to(cr, u, v) : cairo_line_to(cr, u, v);
    }
    cairo_close_path(cr);
    cairo_set_source_rgba(cr, c[0], c[1], c[2], 0.12);
    cairo_fill_preserve(cr);
    const double dash[] = {6.0, 4.0};
    cairo_set_dash(cr, dash, 2, 0.0);
    cairo_set_source_rgba(cr, c[0] * 0.7, c[1] * 0.7, c[2] * 0.7, 0.8);
    cairo_set_line_width(cr, 1.2);
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0.0);
  }
}

void drawOverlays(cairo_t* cr, const Camera& cam, const FrameDecor& decor) {
  const double W = cam.widthPx, top = cam.headerPx;
  const double fs = std::clamp(W / 40.0, 9.0, 16.0), pad = 0.5 * fs, row = 1.45 * fs;

  // Top left: the axes, then the species legend.
  double blockW = 0.0;
  std::size_t nSpecies = 0; // those named: an empty name is a species not shown
  for (const std::string& name : decor.speciesNames) {
    if (name.empty()) continue;
    ++nSpecies;
    blockW = std::max(blockW, 1.6 * fs + textWidth(cr, name, fs));
  }
  if (decor.axes) blockW = std::max(blockW, 4.2 * fs);
  const double blockH = (decor.axes ? 2.6 * fs : 0.0) + row * static_cast<double>(nSpecies);
  if (blockH > 0.0) {
    const double u0 = pad, v0 = top + pad;
    backing(cr, u0, v0, blockW + 2.0 * pad, blockH + pad);
    double v = v0 + pad;
    if (decor.axes) { // x up the page, y to the right (Camera)
      const double ou = u0 + pad + 0.3 * fs, ov = v + 2.0 * fs;
      cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
      arrow(cr, ou, ov, 0.0, -1.0, 1.8 * fs, 1.2);
      arrow(cr, ou, ov, 1.0, 0.0, 1.8 * fs, 1.2);
      text(cr, "x", ou + 0.35 * fs, ov - 1.35 * fs, 0.9 * fs);
      text(cr, "y", ou + 2.0 * fs, ov + 0.3 * fs, 0.9 * fs);
      v += 2.6 * fs;
    }
    for (std::size_t k = 0; k < decor.speciesNames.size(); ++k) {
      if (decor.speciesNames[k].empty()) continue;
      const auto c = speciesColour(static_cast<std::uint32_t>(k));
      cairo_set_source_rgb(cr, c[0], c[1], c[2]);
      cairo_arc(cr, u0 + pad + 0.5 * fs, v + 0.5 * row, 0.42 * fs, 0.0, 2.0 * std::numbers::pi);
      cairo_fill(cr);
      cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
      text(cr, decor.speciesNames[k], u0 + pad + 1.3 * fs, v + 0.5 * row + 0.35 * fs, fs);
      v += row;
    }
  }

  // Top right: the scale bar, then one row per field.
  double v = top + pad;
  const double right = W - pad;
  // No bar for a view whose width overflows (particles 1e308 apart): nothing to measure.
  const double viewWidth = cam.yMax - cam.yMin;
  if (decor.scaleBar && viewWidth > 0.0 && std::isfinite(viewWidth) &&
      std::isfinite(cam.pxPerMetre)) {
    const double metres = scaleBarLength(viewWidth);
    const double px = metres * cam.pxPerMetre;
    const std::string label = lengthLabel(metres);
    const double w = std::max(px, textWidth(cr, label, fs)) + 2.0 * pad;
    backing(cr, right - w, v, w, 2.2 * fs);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    text(cr, label, right - 0.5 * w, v + 1.05 * fs, fs, 0.5);
    const double bv = v + 1.6 * fs, bu = right - pad - px;
    cairo_rectangle(cr, bu, bv - 0.15 * fs, px, 0.3 * fs);
    cairo_fill(cr);
    cairo_set_line_width(cr, 1.0);
    for (double u : {bu, bu + px}) {
      cairo_move_to(cr, u, bv - 0.45 * fs);
      cairo_line_to(cr, u, bv + 0.45 * fs);
    }
    cairo_stroke(cr);
    v += 2.2 * fs + 0.3 * fs;
  }
  for (const FieldOverlay& f : decor.fields) {
    const double mag = norm(f.value);
    std::string label = f.symbol + " " + magnitudeLabel(mag, f.unit);
    if (f.fromMap) label = mag > 0.0 ? label + " + map" : f.symbol + " from a field map";
    if (f.where != FieldOverlay::Where::Everywhere) label += " (tinted)";
    const double aw = 2.2 * fs, w = aw + textWidth(cr, label, fs) + 3.0 * pad;
    backing(cr, right - w, v, w, row + 0.3 * fs);
    const auto c = tintOf(f);
    cairo_set_source_rgb(cr, c[0] * 0.6, c[1] * 0.6, c[2] * 0.6);
    const double cu = right - w + pad + 0.5 * aw, cv = v + 0.5 * (row + 0.3 * fs);
    const double inPlane = std::hypot(f.value.x, f.value.y);
    if (mag > 0.0 && inPlane >= 0.1 * mag) { // the page's (u, v) is (y, -x)
      const double du = f.value.y / inPlane, dv = -f.value.x / inPlane;
      arrow(cr, cu - 0.5 * aw * du, cv - 0.5 * aw * dv, du, dv, aw, 1.6);
    } else if (mag > 0.0) { // along the line of sight: the view looks along +z
      cairo_set_line_width(cr, 1.4);
      cairo_arc(cr, cu, cv, 0.45 * fs, 0.0, 2.0 * std::numbers::pi);
      cairo_stroke(cr);
      if (f.value.z < 0.0) { // out of the page, towards the reader: a dot
        cairo_arc(cr, cu, cv, 0.12 * fs, 0.0, 2.0 * std::numbers::pi);
        cairo_fill(cr);
      } else { // into the page: a cross
        const double a = 0.3 * fs;
        cairo_move_to(cr, cu - a, cv - a), cairo_line_to(cr, cu + a, cv + a);
        cairo_move_to(cr, cu - a, cv + a), cairo_line_to(cr, cu + a, cv - a);
        cairo_stroke(cr);
      }
    }
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    text(cr, label, right - w + aw + 2.0 * pad, cv + 0.35 * fs, fs);
    v += row + 0.6 * fs;
  }
}

} // namespace detail

} // namespace electrodem::render
