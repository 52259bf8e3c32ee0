// Unit tests of the time-series plots (issue 14, deliverable 3): a PNG comes out, and a plot
// with nothing to draw is an output error, not a crash or a prompt.
#include "electrodem/core/error.hpp"
#include "electrodem/render/plots.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>
#include <vector>

using namespace electrodem;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("electrodem_test_plots_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

} // namespace

TEST(Plots, LogPlotIsAPng) {
  const std::vector<double> t{0.0, 0.1, 0.2, 0.3}, dt{1e-5, 1e-4, 0.0, 2e-4}; // 0: left out
  const std::vector<render::Curve> curves{{.y = dt, .label = "dt"}};
  const fs::path png = scratch("timestep.png");
  render::writeLinePlot(
      t, curves, render::LinePlot{.title = "t", .xLabel = "t", .yLabel = "dt", .logY = true}, png);
  std::ifstream in(png, std::ios::binary);
  std::string magic(8, '\0');
  in.read(magic.data(), 8);
  EXPECT_EQ(magic, "\x89PNG\r\n\x1a\n");
  fs::remove_all(png.parent_path());
}

TEST(Plots, NothingToDrawIsAnOutputError) {
  const std::vector<double> t{0.0, 1.0}, y{-1.0, 0.0}; // no positive value on a log axis
  const std::vector<render::Curve> curves{{.y = y, .label = "y"}};
  const fs::path png = scratch("none.png");
  EXPECT_THROW(
      render::writeLinePlot(
          t, curves, render::LinePlot{.title = "", .xLabel = "", .yLabel = "", .logY = true}, png),
      OutputError);
  EXPECT_FALSE(fs::exists(png));
  fs::remove_all(png.parent_path());
}
