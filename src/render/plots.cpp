#include "electrodem/render/plots.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/io/output.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <plstream.h>
#include <sstream>
#include <unistd.h>
#include <vector>

namespace electrodem::render {

namespace {

/// PLplot's fatal errors end the process unless a handler returns 0: the run goes on, and the
/// missing or empty file is reported as an output error below.
int keepGoing(const char* /*message*/) {
  return 0;
}

/// Draws with `draw` on a fresh PLplot stream (pngcairo, width x height pixels in `rows`
/// subpages, white
/// background, colour map 0 of the line plots) into a temporary file, then writes its bytes
/// atomically at `path`; OutputError when PLplot wrote nothing.
void drawPng(const std::filesystem::path& path, int width, int height, int rows,
             const std::function<void(plstream&)>& draw) {
  static std::atomic<unsigned> serial{0};
  const std::filesystem::path tmp =
      std::filesystem::temp_directory_path() /
      ("electrodem-plot-" + std::to_string(::getpid()) + "-" + std::to_string(serial++) + ".png");
  {
    plstream pls;
    pls.sexit(keepGoing);
    pls.sdev("pngcairo"); // always: without a device PLplot asks on stdin
    pls.sfnam(tmp.c_str());
    pls.spage(0.0, 0.0, width, height, 0, 0);
    // Colour map 0: white background, black axes, then the curves' colours.
    constexpr std::array<int, 6> r{255, 0, 31, 214, 44, 148}, g{255, 0, 119, 39, 160, 103},
        b{255, 0, 180, 40, 44, 189};
    pls.scmap0(r.data(), g.data(), b.data(), static_cast<int>(r.size()));
    if (rows > 1) pls.ssub(1, rows); // panels one above the other
    pls.init();
    draw(pls);
  } // ~plstream ends the stream and closes the file
  std::ifstream in(tmp, std::ios::binary);
  std::ostringstream bytes;
  if (in) bytes << in.rdbuf();
  in.close();
  std::error_code ec;
  std::filesystem::remove(tmp, ec);
  if (bytes.str().empty()) throw OutputError(path.string() + ": PLplot wrote no picture");
  writeFileAtomically(path, bytes.str());
}

/// Cell edges from increasing cell centres: midpoints between neighbours, the end cells as
/// wide as their neighbour's half gap on the inside (a single cell is one unit wide).
std::vector<double> cellEdges(const std::vector<double>& centre, const char* axis) {
  const std::size_t n = centre.size();
  for (std::size_t k = 0; k < n; ++k) {
    if (!std::isfinite(centre[k]) || (k > 0 && !(centre[k] > centre[k - 1])))
      throw InvalidArgument(std::string("heat map: the ") + axis +
                            " cell centres must be finite and increasing");
  }
  std::vector<double> edge(n + 1);
  if (n == 1) {
    edge = {centre[0] - 0.5, centre[0] + 0.5};
    return edge;
  }
  for (std::size_t k = 1; k < n; ++k) edge[k] = 0.5 * (centre[k - 1] + centre[k]);
  edge[0] = centre[0] - (edge[1] - centre[0]);
  edge[n] = centre[n - 1] + (centre[n - 1] - edge[n - 1]);
  return edge;
}

/// The cell edges of a heat map, for PLplot's image transform: index (ix, iy) -> (x, y), with
/// linear interpolation between integer indices (PLplot evaluates the corners only).
struct EdgeGrid {
  std::vector<double> x, y;
};

void edgeTransform(PLFLT ix, PLFLT iy, PLFLT* tx, PLFLT* ty, PLPointer data) {
  const auto* grid = static_cast<const EdgeGrid*>(data);
  auto at = [](const std::vector<double>& e, double k) {
    const double c = std::clamp(k, 0.0, static_cast<double>(e.size() - 1));
    const auto lo = std::min(static_cast<std::size_t>(c), e.size() - 2);
    return e[lo] + (c - static_cast<double>(lo)) * (e[lo + 1] - e[lo]);
  };
  *tx = at(grid->x, ix);
  *ty = at(grid->y, iy);
}

} // namespace

namespace {

/// The points of a line plot to draw per curve (finite; positive on a log axis, as log10) and
/// their ranges, padded; `any` is false when there is none.
struct LinePoints {
  std::vector<std::vector<double>> xs, ys;
  double xLo = 0.0, xHi = 0.0, yLo = 0.0, yHi = 0.0;
  bool any = false;
};

LinePoints linePoints(std::span<const double> x, std::span<const Curve> curves, bool logY) {
  LinePoints p;
  double xLo = std::numeric_limits<double>::infinity(), xHi = -xLo, yLo = xLo, yHi = -xLo;
  p.xs.resize(curves.size());
  p.ys.resize(curves.size());
  for (std::size_t c = 0; c < curves.size(); ++c)
    for (std::size_t k = 0; k < x.size() && k < curves[c].y.size(); ++k) {
      double y = curves[c].y[k];
      if (!std::isfinite(x[k]) || !std::isfinite(y) || (logY && !(y > 0.0))) continue;
      if (logY) y = std::log10(y);
      p.xs[c].push_back(x[k]);
      p.ys[c].push_back(y);
      xLo = std::min(xLo, x[k]);
      xHi = std::max(xHi, x[k]);
      yLo = std::min(yLo, y);
      yHi = std::max(yHi, y);
    }
  if (!(xLo <= xHi)) return p;
  p.any = true;
  // A flat range still needs a height (and a width) to draw.
  if (xHi - xLo <= 0.0) xHi = xLo + 1.0;
  const double pad = yHi - yLo > 0.0 ? 0.05 * (yHi - yLo) : (logY ? 0.5 : 1.0);
  p.xLo = xLo;
  p.xHi = xHi;
  p.yLo = yLo - pad;
  p.yHi = yHi + pad;
  return p;
}

/// Draws one line plot on the stream's next (sub)page: frame, labels, curves, legend.
void drawLines(plstream& pls, const LinePoints& p, std::span<const Curve> curves,
               const LinePlot& plot) {
  const double yLo = p.yLo, yHi = p.yHi;
  double xLo = p.xLo, xHi = p.xHi;
  if (plot.markers) { // room for the marks at the ends
    const double xPad = 0.04 * (xHi - xLo);
    xLo -= xPad;
    xHi += xPad;
  }
  pls.col0(1);
  pls.env(xLo, xHi, yLo, yHi, 0, plot.logY ? 20 : 2); // 20: log y with a box; 2: grid
  pls.lab(plot.xLabel.c_str(), plot.yLabel.c_str(), plot.title.c_str());
  for (std::size_t c = 0; c < curves.size(); ++c) {
    if (p.xs[c].empty()) continue;
    const int colour = 2 + static_cast<int>(c % 4);
    pls.col0(colour);
    pls.width(2.0);
    pls.line(static_cast<int>(p.xs[c].size()), p.xs[c].data(), p.ys[c].data());
    if (plot.markers) // Hershey symbol 4, an open circle
      pls.poin(static_cast<int>(p.xs[c].size()), p.xs[c].data(), p.ys[c].data(), 4);
    // Legend: a short line and the label at the left, one row per curve.
    const double row = (0.06 + 0.06 * static_cast<double>(c)) * (yHi - yLo);
    // At the bottom on a log axis (a time step sits near its top), else at the top.
    const double lx = xLo + 0.03 * (xHi - xLo), ly = plot.logY ? yLo + row : yHi - row;
    std::array<double, 2> sx{lx, lx + 0.06 * (xHi - xLo)}, sy{ly, ly};
    pls.line(2, sx.data(), sy.data());
    pls.col0(1);
    pls.ptex(sx[1] + 0.01 * (xHi - xLo), ly, 1.0, 0.0, 0.0, curves[c].label.c_str());
  }
}

} // namespace

void writeLinePlot(std::span<const double> x, std::span<const Curve> curves, const LinePlot& plot,
                   const std::filesystem::path& path) {
  const LinePoints p = linePoints(x, curves, plot.logY);
  if (!p.any) throw OutputError(path.string() + ": no point to plot");
  drawPng(path, 800, 560, 1, [&](plstream& pls) { drawLines(pls, p, curves, plot); });
}

void writeLinePanels(std::span<const double> x, std::span<const Panel> panels,
                     const std::filesystem::path& path) {
  std::vector<LinePoints> points;
  bool any = false;
  for (const Panel& panel : panels) {
    points.push_back(linePoints(x, panel.curves, panel.plot.logY));
    any = any || points.back().any;
  }
  if (!any) throw OutputError(path.string() + ": no point to plot");
  const int rows = static_cast<int>(panels.size());
  drawPng(path, 800, 300 * rows, rows, [&](plstream& pls) {
    for (std::size_t k = 0; k < panels.size(); ++k) {
      pls.width(1.0); // the frame's width, not the last panel's curves'
      if (points[k].any)
        drawLines(pls, points[k], panels[k].curves, panels[k].plot);
      else
        pls.adv(0); // a panel without a point stays blank
    }
  });
}

void writeHeatMap(const HeatMap& map, const std::filesystem::path& path,
                  std::span<const MapLine> lines) {
  const std::size_t nx = map.x.size(), ny = map.y.size();
  if (map.value.size() != nx * ny)
    throw InvalidArgument("heat map " + path.string() + ": " + std::to_string(map.value.size()) +
                          " values for a " + std::to_string(nx) + " x " + std::to_string(ny) +
                          " grid");
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : map.value)
    if (std::isfinite(v)) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  if (!(lo <= hi)) throw OutputError(path.string() + ": no value to draw");
  const EdgeGrid edges{cellEdges(map.x, "x"), cellEdges(map.y, "y")};
  if (hi - lo <= 0.0) hi = lo + (lo != 0.0 ? 1e-6 * std::abs(lo) : 1.0); // a flat map's bar
  // PLplot's image wants data[ix][iy]; a cell without data gets -inf, below zmin = lo, which
  // PLplot leaves undrawn (blank).
  std::vector<double> cells(nx * ny);
  std::vector<const double*> columns(nx);
  for (std::size_t ix = 0; ix < nx; ++ix) {
    for (std::size_t iy = 0; iy < ny; ++iy) {
      const double v = map.value[ix + nx * iy];
      cells[ix * ny + iy] = std::isfinite(v) ? v : -std::numeric_limits<double>::infinity();
    }
    columns[ix] = cells.data() + ix * ny;
  }

  drawPng(path, 800, 640, 1, [&](plstream& pls) {
    // Colour map 1: a perceptually ordered ramp, dark blue - teal - yellow (viridis' ends).
    constexpr std::array<double, 3> at{0.0, 0.5, 1.0}, r{0.267, 0.128, 0.993},
        g{0.005, 0.567, 0.906}, b{0.329, 0.551, 0.144};
    pls.scmap1l(true, static_cast<int>(at.size()), at.data(), r.data(), g.data(), b.data(),
                nullptr);
    pls.adv(0);
    pls.vpor(0.1, 0.78, 0.1, 0.9);
    pls.wind(edges.x.front(), edges.x.back(), edges.y.front(), edges.y.back());
    pls.imagefr(columns.data(), static_cast<int>(nx), static_cast<int>(ny), edges.x.front(),
                edges.x.back(), edges.y.front(), edges.y.back(), lo, hi, lo, hi, edgeTransform,
                const_cast<EdgeGrid*>(&edges));
    for (const MapLine& l : lines) {
      if (l.x.size() < 2 || l.y.size() != l.x.size()) continue;
      pls.col0(l.colour);
      pls.lsty(l.dashed ? 2 : 1);
      pls.width(2.0);
      pls.line(static_cast<int>(l.x.size()), l.x.data(), l.y.data());
    }
    pls.lsty(1);
    pls.width(1.0);
    pls.col0(1);
    pls.box("bcnst", 0.0, 0, "bcnstv", 0.0, 0);
    pls.lab(map.xLabel.c_str(), map.yLabel.c_str(), map.title.c_str());
    // The colour bar right of the frame, with the value's label.
    // Drawn as an image of 256 levels: PLplot's gradient bar leaks a cairo pattern per call
    // (pngcairo driver), which the sanitizer run reports.
    constexpr int kLevels = 256;
    std::array<PLINT, 1> labelOpts{PL_COLORBAR_LABEL_RIGHT}, subTicks{0}, nValues{kLevels};
    std::array<const char*, 1> labels{map.valueLabel.c_str()}, axisOpts{"bcvtm"};
    std::array<PLFLT, 1> ticks{0.0};
    std::array<double, kLevels> range{};
    for (int k = 0; k < kLevels; ++k) range[k] = lo + (hi - lo) * k / (kLevels - 1.0);
    std::array<const PLFLT*, 1> values{range.data()};
    PLFLT barWidth = 0.0, barHeight = 0.0;
    pls.colorbar(&barWidth, &barHeight, PL_COLORBAR_IMAGE, PL_POSITION_RIGHT, 0.02, 0.0, 0.04, 1.0,
                 0, 1, 1, 0.0, 0.0, 0, 0.0, 1, labelOpts.data(), labels.data(), 1, axisOpts.data(),
                 ticks.data(), subTicks.data(), nValues.data(), values.data());
  });
}

} // namespace electrodem::render
