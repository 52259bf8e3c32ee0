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
  const double pad = yHi - yLo > 0.0 ? 0.05 * (yHi - yLo) : (plot.logY ? 0.5 : 1.0);
  yLo -= pad;
  yHi += pad;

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
    pls.col0(1);
    pls.env(xLo, xHi, yLo, yHi, 0, plot.logY ? 20 : 2); // 20: log y with a box; 2: grid
    pls.lab(plot.xLabel.c_str(), plot.yLabel.c_str(), plot.title.c_str());
    for (std::size_t c = 0; c < curves.size(); ++c) {
      if (xs[c].empty()) continue;
      const int colour = 2 + static_cast<int>(c % 4);
      pls.col0(colour);
      pls.width(2.0);
      pls.line(static_cast<int>(xs[c].size()), xs[c].data(), ys[c].data());
      // Legend: a short line and the label at the left, one row per curve.
      const double row = (0.06 + 0.06 * static_cast<double>(c)) * (yHi - yLo);
      // At the bottom on a log axis (a time step sits near its top), else at the top.
      const double lx = xLo + 0.03 * (xHi - xLo), ly = plot.logY ? yLo + row : yHi - row;
      std::array<double, 2> sx{lx, lx + 0.06 * (xHi - xLo)}, sy{ly, ly};
      pls.line(2, sx.data(), sy.data());
      pls.col0(1);
      pls.ptex(sx[1] + 0.01 * (xHi - xLo), ly, 1.0, 0.0, 0.0, curves[c].label.c_str());
    }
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

} // namespace electrodem::render
