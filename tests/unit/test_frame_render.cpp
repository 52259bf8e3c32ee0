// Frame pictures and montages (Cairo): sizes, colours at projected centres, painter's order,
// atomic writes and errors.
#include "electrodem/core/error.hpp"
#include "electrodem/render/frame_render.hpp"
#include "electrodem/state/species.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <iterator>
#include <string>
#include <unistd.h>

using namespace electrodem;
using namespace electrodem::render;
namespace fs = std::filesystem;

namespace {

struct Scene {
  SpeciesTable species;
  ParticleStore store;
  std::vector<Wall> walls;
  Scene() {
    Species binder;
    binder.name = "binder";
    Species func;
    func.name = "functionalizing";
    species.add(binder);
    species.add(func);
    walls.push_back(Wall{.plane = Plane{.point = {-2.0, 0.0, 0.0}, .normal = {1.0, 0.0, 0.0}}});
  }
  void add(Vec3 r, double R, std::uint32_t sp) {
    ParticleSpec p;
    p.position = r;
    p.radius = R;
    p.species = sp;
    store.add(p, species);
  }
};

Scene threeParticles() {
  Scene s;
  s.add({0.0, 0.0, 0.0}, 0.3, 0);  // binder
  s.add({3.0, 0.5, 0.0}, 0.4, 1);  // functionalizing, top of the column
  s.add({1.5, -0.8, 0.5}, 0.2, 0); // binder
  return s;
}

class FrameRender : public ::testing::Test {
protected:
  void SetUp() override {
    dir = fs::temp_directory_path() /
          ("electrodem_render_" + std::to_string(::getpid()) + "_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir);
  }
  fs::path dir;
};

std::pair<int, int> pixel(const Camera& c, const Vec3& r) {
  const auto [u, v] = c.project(r);
  return {static_cast<int>(u), static_cast<int>(v)};
}

} // namespace

TEST_F(FrameRender, CameraFramesParticlesAndSubstrateWithDepositionDownward) {
  const Scene s = threeParticles();
  const Camera c = fitCamera(s.store, s.walls, 400);
  EXPECT_EQ(c.widthPx, 400);
  EXPECT_GT(c.heightPx, c.headerPx);
  EXPECT_LT(c.xMin, -2.0); // substrate plane and a band below it are in view
  EXPECT_GT(c.xMax, 3.4);  // top of the column
  for (std::size_t i = 0; i < s.store.size(); ++i) {
    const auto [u, v] = c.project(s.store.position(i));
    const double R = s.store.radius(i) * c.pxPerMetre;
    EXPECT_GE(u - R, 0.0);
    EXPECT_LE(u + R, c.widthPx);
    EXPECT_GE(v - R, c.headerPx);
    EXPECT_LE(v + R, c.heightPx);
  }
  // -x is down the page.
  EXPECT_GT(c.project({-1.0, 0.0, 0.0}).second, c.project({1.0, 0.0, 0.0}).second);
  // Without walls the substrate x = -2 is still framed.
  EXPECT_LT(fitCamera(s.store, {}, 400).xMin, -2.0);
  EXPECT_THROW(fitCamera(s.store, s.walls, 4), std::invalid_argument);
}

TEST_F(FrameRender, FrameHasCameraSizeAndSpeciesColoursAtCentres) {
  const Scene s = threeParticles();
  const Camera c = fitCamera(s.store, s.walls, 400);
  const fs::path png = dir / "frame_000.png";
  writeFramePng(s.store, s.walls, c, 0.125, "three particles", png);
  ASSERT_TRUE(fs::exists(png));
  // Nothing but the picture: the temporary file (a unique name) is renamed away.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  EXPECT_EQ(pngSize(png), std::make_pair(c.widthPx, c.heightPx));

  const auto [bu, bv] = pixel(c, s.store.position(0));
  const auto blue = pixelAt(png, bu, bv);
  EXPECT_GT(blue[2], blue[0] + 40) << "binder should be blue";
  const auto [ru, rv] = pixel(c, s.store.position(1));
  const auto red = pixelAt(png, ru, rv);
  EXPECT_GT(red[0], red[2] + 40) << "functionalizing should be red";

  // Far from every particle, above the substrate and below the header: white background.
  const auto [eu, ev] = pixel(c, {2.0, c.yMax - 0.02 * (c.yMax - c.yMin), 0.0});
  const auto bg = pixelAt(png, eu, ev);
  EXPECT_EQ(bg[0], 255);
  EXPECT_EQ(bg[1], 255);
  EXPECT_EQ(bg[2], 255);
  // Inside the substrate band: grey.
  const auto [gu, gv] = pixel(c, {-2.0 - 0.5 * (-2.0 - c.xMin), c.yMax - 0.1, 0.0});
  const auto grey = pixelAt(png, gu, gv);
  EXPECT_LT(grey[0], 220);
  EXPECT_EQ(grey[0], grey[2]);
  EXPECT_THROW(pixelAt(png, -1, 0), std::out_of_range);
}

TEST_F(FrameRender, NearerParticleIsDrawnLast) {
  // Same projected centre; the viewer is on the -z side, so smaller z is nearer.
  for (const bool redNear : {true, false}) {
    Scene s;
    s.add({0.0, 0.0, redNear ? 1.0 : -1.0}, 0.5, 0);
    s.add({0.0, 0.0, redNear ? -1.0 : 1.0}, 0.5, 1);
    const Camera c = fitCamera(s.store, s.walls, 300);
    const fs::path png = dir / "overlap.png";
    writeFramePng(s.store, s.walls, c, 0.0, "overlap", png);
    const auto [u, v] = pixel(c, {0.0, 0.0, 0.0});
    const auto p = pixelAt(png, u, v);
    if (redNear)
      EXPECT_GT(p[0], p[2]);
    else
      EXPECT_GT(p[2], p[0]);
  }
}

TEST_F(FrameRender, MontageOfEightFramesHasGridSize) {
  Scene s = threeParticles();
  const Camera c = fitCamera(s.store, s.walls, 160);
  std::vector<fs::path> frames;
  std::vector<double> times;
  for (int k = 0; k < 8; ++k) {
    times.push_back(k / 7.0);
    frames.push_back(dir / ("frame_" + std::to_string(k) + ".png"));
    s.store.position(0).x -= 0.2;
    writeFramePng(s.store, s.walls, c, times.back(), "montage", frames.back());
  }
  const fs::path out = dir / "montage.png";
  writeMontage(frames, times, out);
  const int pad = kMontagePadPx, label = kMontageLabelPx;
  EXPECT_EQ(pngSize(out),
            std::make_pair(4 * c.widthPx + 5 * pad, 2 * (c.heightPx + label) + 3 * pad));
  // Half size, three columns: 3 rows.
  writeMontage(frames, times, out, 3, 0.5);
  const int w = static_cast<int>(std::lround(c.widthPx * 0.5));
  const int h = static_cast<int>(std::lround(c.heightPx * 0.5));
  EXPECT_EQ(pngSize(out), std::make_pair(3 * w + 4 * pad, 3 * (h + label) + 4 * pad));
  EXPECT_THROW(writeMontage(frames, {0.0}, out), std::invalid_argument);
}

// One format for every frame and montage: four significant digits, fixed, no trailing zeros
// (a run's 0.30000000000000004 reads 0.3, not 3/10 beside 0.2571).
TEST(TimeLabel, OneFormatFourSignificantDigits) {
  EXPECT_EQ(timeLabel(0.0), "t = 0 s");
  EXPECT_EQ(timeLabel(1.0 / 7.0), "t = 0.1429 s");
  EXPECT_EQ(timeLabel(6.0 / 7.0), "t = 0.8571 s");
  EXPECT_EQ(timeLabel(7.0 / 7.0), "t = 1 s");
  EXPECT_EQ(timeLabel(0.5), "t = 0.5 s");
  EXPECT_EQ(timeLabel(0.1 + 0.2), "t = 0.3 s");
  EXPECT_EQ(timeLabel(0.123456), "t = 0.1235 s");
  EXPECT_EQ(timeLabel(12.5), "t = 12.5 s");
  EXPECT_EQ(timeLabel(5e-5), "t = 0.00005 s");
}

TEST(FrameDecor, ScaleBarIsOneTwoOrFiveTimesAPowerOfTenAtMostAQuarterOfTheView) {
  EXPECT_DOUBLE_EQ(scaleBarLength(4.0), 1.0);
  EXPECT_DOUBLE_EQ(scaleBarLength(2.1), 0.5);
  EXPECT_DOUBLE_EQ(scaleBarLength(1.0), 0.2);
  EXPECT_DOUBLE_EQ(scaleBarLength(3.9e-4), 5e-5);
  EXPECT_THROW(scaleBarLength(0.0), std::invalid_argument);
  EXPECT_EQ(lengthLabel(0.5), "0.5 m");
  EXPECT_EQ(lengthLabel(2.0), "2 m");
  EXPECT_EQ(lengthLabel(0.05), "50 mm");
  EXPECT_EQ(lengthLabel(2e-5), "20 µm");
  EXPECT_EQ(lengthLabel(2e3), "2 km");
  EXPECT_EQ(magnitudeLabel(100.0, "N/C"), "100 N/C");
  EXPECT_EQ(magnitudeLabel(2.5e6, "N/C"), "2.5 MN/C");
  EXPECT_EQ(magnitudeLabel(5e-3, "T"), "5 mT");
}

// The decorations where the layout puts them: the scale bar's bar (top right) dark, exactly
// its length long; a field's half-space tinted and the other side white; the legend's disc
// in the species' colour.
TEST_F(FrameRender, DecorShowsScaleFieldRegionAndLegend) {
  Scene s;
  s.add({-1.7, 0.0, 0.0}, 0.2, 0);
  const Camera c = fitCamera(s.store, s.walls, 600);
  FrameDecor decor;
  decor.speciesNames = {"binder", "functionalizing"};
  decor.fields.push_back(FieldOverlay{.symbol = "E",
                                      .unit = "N/C",
                                      .value = {-100.0, 0.0, 0.0},
                                      .where = FieldOverlay::Where::HalfSpace,
                                      .normal = {0.0, 1.0, 0.0},
                                      .offset = 0.0,
                                      .lo = {},
                                      .hi = {}}); // acts where y < 0
  const fs::path png = dir / "decor.png";
  writeFramePng(s.store, s.walls, c, 0.25, "decor", png, {}, decor);
  const fs::path plain = dir / "plain.png";
  FrameDecor none;
  none.scaleBar = none.axes = false;
  writeFramePng(s.store, s.walls, c, 0.25, "decor", plain, {}, none);

  // The bar: fs = clamp(W / 40, 9, 16) = 15 px, its centre line 0.5 fs + 1.6 fs below the
  // header, its right end pad + pad = fs px from the right edge.
  const double fs = 15.0, metres = scaleBarLength(c.yMax - c.yMin);
  const int barV = static_cast<int>(std::lround(c.headerPx + 0.5 * fs + 1.6 * fs));
  const int barRight = static_cast<int>(c.widthPx - fs);
  const int barLeft = static_cast<int>(std::lround(barRight - metres * c.pxPerMetre));
  EXPECT_LT(pixelAt(png, barRight - 3, barV)[0], 60);
  EXPECT_LT(pixelAt(png, barLeft + 3, barV)[0], 60);
  EXPECT_GT(pixelAt(png, barLeft - 6, barV)[0], 150) << "the bar is longer than its length";
  EXPECT_EQ(pixelAt(plain, barRight - 3, barV)[0], 255) << "no bar without decor";

  // y < 0 is the left half: tinted (less blue than white), the right half white.
  // Sampled just above the substrate line, beside the sphere.
  const int lowV = static_cast<int>(c.project({-2.0, 0.0, 0.0}).second) - 8;
  const auto left = pixelAt(png, 20, lowV);
  const auto right = pixelAt(png, c.widthPx - 20, lowV);
  EXPECT_LT(left[2], 245) << "the field's half-space is not tinted";
  EXPECT_EQ(right[2], 255);
  EXPECT_EQ(pixelAt(plain, 20, lowV)[2], 255);

  // The legend's first disc, below the axes glyph: binder blue.
  const int discU = static_cast<int>(std::lround(0.5 * fs + 0.5 * fs + 0.5 * fs));
  const int discV = static_cast<int>(std::lround(c.headerPx + fs + 2.6 * fs + 0.5 * 1.45 * fs));
  const auto disc = pixelAt(png, discU, discV);
  EXPECT_GT(disc[2], disc[0] + 60) << "the legend disc is not the binder's blue";
}

TEST_F(FrameRender, BadOutputPathThrowsNamingIt) {
  const Scene s = threeParticles();
  const Camera c = fitCamera(s.store, s.walls, 100);
  const fs::path bad = dir / "no_such_dir" / "frame.png";
  try {
    writeFramePng(s.store, s.walls, c, 0.0, "bad", bad);
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad.string()), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(bad));
  const fs::path missing = dir / "missing.png";
  try { // a picture that cannot be read back is an output error (exit 4 in the CLI)
    writeMontage({missing}, {0.0}, dir / "m.png");
    FAIL() << "expected electrodem::OutputError";
  } catch (const electrodem::OutputError& e) {
    EXPECT_NE(std::string(e.what()).find(missing.string()), std::string::npos) << e.what();
  }
  EXPECT_THROW(pngSize(missing), std::runtime_error);
}
