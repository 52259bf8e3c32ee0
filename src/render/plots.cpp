#include "electrodem/render/plots.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/io/output.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <fstream>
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

/// Draws a PNG with PLplot's pngcairo device into a temporary file (PLplot writes only to a
/// named file), then writes its bytes to path atomically. draw(pls) gets the initialised stream.
template <class Draw>
void drawPng(const std::filesystem::path& path, Draw&& draw) {
  static std::atomic<unsigned> serial{0};
  const std::filesystem::path tmp =
      std::filesystem::temp_directory_path() /
      ("electrodem-plot-" + std::to_string(::getpid()) + "-" + std::to_string(serial++) + ".png");
  {
    plstream pls;
    pls.sexit(keepGoing);
    pls.sdev("pngcairo"); // always: without a device PLplot asks on stdin
    pls.sfnam(tmp.c_str());
    pls.spage(0.0, 0.0, 800, 560, 0, 0);
    // Colour map 0: white background, black axes, then the curves' colours.
    constexpr std::array<int, 6> r{255, 0, 31, 214, 44, 148}, g{255, 0, 119, 39, 160, 103},
        b{255, 0, 180, 40, 44, 189};
    pls.scmap0(r.data(), g.data(), b.data(), static_cast<int>(r.size()));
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
} // namespace

void writeLinePlot(std::span<const double> x, std::span<const Curve> curves, const LinePlot& plot,
                   const std::filesystem::path& path) {
  // The points to draw per curve (finite; positive on a log axis), and the ranges.
  double xLo = std::numeric_limits<double>::infinity(), xHi = -xLo, yLo = xLo, yHi = -xLo;
  std::vector<std::vector<double>> xs(curves.size()), ys(curves.size());
  for (std::size_t c = 0; c < curves.size(); ++c)
    for (std::size_t k = 0; k < x.size() && k < curves[c].y.size(); ++k) {
      double y = curves[c].y[k];
      if (!std::isfinite(x[k]) || !std::isfinite(y) || (plot.logY && !(y > 0.0))) continue;
      if (plot.logY) y = std::log10(y);
      xs[c].push_back(x[k]);
      ys[c].push_back(y);
      xLo = std::min(xLo, x[k]);
      xHi = std::max(xHi, x[k]);
      yLo = std::min(yLo, y);
      yHi = std::max(yHi, y);
    }
  if (!(xLo <= xHi)) throw OutputError(path.string() + ": no point to plot");
  // A flat range still needs a height (and a width) to draw.
  if (xHi - xLo <= 0.0) xHi = xLo + 1.0;
  if (plot.markers) { // room for the marks at the ends
    const double xPad = 0.04 * (xHi - xLo);
    xLo -= xPad;
    xHi += xPad;
  }
  const double pad = yHi - yLo > 0.0 ? 0.05 * (yHi - yLo) : (plot.logY ? 0.5 : 1.0);
  yLo -= pad;
  yHi += pad;

  drawPng(path, [&](plstream& pls) {
    pls.col0(1);
    pls.env(xLo, xHi, yLo, yHi, 0, plot.logY ? 20 : 2); // 20: log y with a box; 2: grid
    pls.lab(plot.xLabel.c_str(), plot.yLabel.c_str(), plot.title.c_str());
    for (std::size_t c = 0; c < curves.size(); ++c) {
      if (xs[c].empty()) continue;
      const int colour = 2 + static_cast<int>(c % 4);
      pls.col0(colour);
      pls.width(2.0);
      pls.line(static_cast<int>(xs[c].size()), xs[c].data(), ys[c].data());
      if (plot.markers) // Hershey symbol 4, an open circle
        pls.poin(static_cast<int>(xs[c].size()), xs[c].data(), ys[c].data(), 4);
      // Legend: a short line and the label at the left, one row per curve.
      const double row = (0.06 + 0.06 * static_cast<double>(c)) * (yHi - yLo);
      // At the bottom on a log axis (a time step sits near its top), else at the top.
      const double lx = xLo + 0.03 * (xHi - xLo), ly = plot.logY ? yLo + row : yHi - row;
      std::array<double, 2> sx{lx, lx + 0.06 * (xHi - xLo)}, sy{ly, ly};
      pls.line(2, sx.data(), sy.data());
      pls.col0(1);
      pls.ptex(sx[1] + 0.01 * (xHi - xLo), ly, 1.0, 0.0, 0.0, curves[c].label.c_str());
    }
  });
}

namespace {

/// The edges of cells with these centres: midway between neighbours, the outer ones as far out
/// as the inner half-spacing (a single cell is one unit wide).
std::vector<double> cellEdges(const std::vector<double>& c) {
  std::vector<double> e(c.size() + 1);
  if (c.size() == 1) return {c[0] - 0.5, c[0] + 0.5};
  for (std::size_t k = 1; k < c.size(); ++k) e[k] = 0.5 * (c[k - 1] + c[k]);
  e.front() = c.front() - (e[1] - c.front());
  e.back() = c.back() + (c.back() - e[c.size() - 1]);
  return e;
}

} // namespace

void writeHeatMap(const HeatMap& map, const std::filesystem::path& path) {
  const std::size_t nx = map.x.size(), ny = map.y.size();
  if (nx == 0 || ny == 0 || map.value.size() != nx * ny)
    throw InvalidArgument("heat map " + path.string() + ": " + std::to_string(map.value.size()) +
                          " values for " + std::to_string(nx) + " x " + std::to_string(ny) +
                          " cells; accepted: one value per cell, at least one cell");
  for (const std::vector<double>* c : {&map.x, &map.y})
    for (std::size_t k = 0; k < c->size(); ++k)
      if (!std::isfinite((*c)[k]) || (k > 0 && !((*c)[k] > (*c)[k - 1])))
        throw InvalidArgument("heat map " + path.string() +
                              ": cell centres must be finite and increasing");
  double vLo = std::numeric_limits<double>::infinity(), vHi = -vLo;
  for (const double v : map.value)
    if (std::isfinite(v)) {
      vLo = std::min(vLo, v);
      vHi = std::max(vHi, v);
    }
  if (!(vLo <= vHi)) throw OutputError(path.string() + ": no value to draw");
  if (vHi - vLo <= 0.0) { // one value everywhere: a range around it, drawn mid-scale
    const double d = vLo != 0.0 ? 0.05 * std::abs(vLo) : 1.0;
    vLo -= d;
    vHi += d;
  }
  const std::vector<double> ex = cellEdges(map.x), ey = cellEdges(map.y);
  drawPng(path, [&](plstream& pls) {
    // Colour map 1: dark blue to yellow through green (a viridis-like ramp).
    std::array<double, 3> pos{0.0, 0.5, 1.0}, r{0.27, 0.13, 0.99}, g{0.0, 0.57, 0.91},
        b{0.33, 0.55, 0.14};
    pls.scmap1l(true, 3, pos.data(), r.data(), g.data(), b.data(), nullptr);
    pls.adv(0); // a page (plenv does it for the line plots)
    pls.col0(1);
    pls.vpor(0.1, 0.8, 0.12, 0.9);
    pls.wind(ex.front(), ex.back(), ey.front(), ey.back());
    for (std::size_t iy = 0; iy < ny; ++iy)
      for (std::size_t ix = 0; ix < nx; ++ix) {
        const double v = map.value[ix + nx * iy];
        if (!std::isfinite(v)) continue; // no data: left blank
        pls.col1((v - vLo) / (vHi - vLo));
        std::array<double, 4> cx{ex[ix], ex[ix + 1], ex[ix + 1], ex[ix]},
            cy{ey[iy], ey[iy], ey[iy + 1], ey[iy + 1]};
        pls.fill(4, cx.data(), cy.data());
      }
    pls.col0(1);
    pls.box("bcnst", 0.0, 0, "bcnstv", 0.0, 0);
    pls.lab(map.xLabel.c_str(), map.yLabel.c_str(), map.title.c_str());
    // The colour bar: 64 strips from vLo to vHi at the right, labelled with the value.
    pls.vpor(0.86, 0.89, 0.12, 0.9);
    pls.wind(0.0, 1.0, vLo, vHi);
    constexpr int kStrips = 64;
    for (int k = 0; k < kStrips; ++k) {
      const double a = vLo + (vHi - vLo) * k / kStrips, c = vLo + (vHi - vLo) * (k + 1) / kStrips;
      pls.col1((k + 0.5) / kStrips);
      std::array<double, 4> cx{0.0, 1.0, 1.0, 0.0}, cy{a, a, c, c};
      pls.fill(4, cx.data(), cy.data());
    }
    pls.col0(1);
    pls.box("bc", 0.0, 0, "bcmstv", 0.0, 0);
    pls.mtex("r", 5.0, 0.5, 0.5, map.valueLabel.c_str());
  });
}

} // namespace electrodem::render
