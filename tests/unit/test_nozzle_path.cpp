// Nozzle paths: positions and velocities at chosen times, path lengths and
// durations, continuity at the corners, and the bad paths. The paths are chosen with unit
// directions and speeds that are exact in binary, so most values compare exactly.
#include "electrodem/core/error.hpp"
#include "electrodem/sim/nozzle_path.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace electrodem;

namespace {

void expectVec(const Vec3& a, const Vec3& b, double tol = 0.0) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

NozzlePath raster() {
  NozzlePath p;
  p.kind = NozzlePath::Kind::Raster;
  p.origin = {1.0, 0.0, 0.5};
  p.direction = {2.0, 0.0, 0.0}; // normalised on use
  p.step = {1.0, 1.0, 0.0};      // its part along u is removed: v = y
  p.width = 4.0;
  p.pitch = 1.0;
  p.passes = 3;
  p.speed = 2.0;
  return p;
}

NozzlePath polyline() {
  NozzlePath p;
  p.kind = NozzlePath::Kind::Polyline;
  p.points = {{0.0, 0.0, 0.0}, {3.0, 4.0, 0.0}, {3.0, 4.0, 2.0}};
  p.speeds = {5.0, 1.0};
  return p;
}

} // namespace

TEST(NozzlePath, FixedStaysPut) {
  NozzlePath p;
  p.origin = {1.0, 2.0, 3.0};
  p.validate();
  expectVec(p.position(0.0), p.origin);
  expectVec(p.position(17.0), p.origin);
  expectVec(p.velocity(3.0), {});
  EXPECT_EQ(p.length(), 0.0);
}

TEST(NozzlePath, LineMovesAtItsSpeed) {
  NozzlePath p;
  p.kind = NozzlePath::Kind::Line;
  p.origin = {1.0, 2.0, 3.0};
  p.direction = {0.0, 0.0, -4.0};
  p.speed = 0.25;
  p.validate();
  expectVec(p.position(0.0), p.origin);
  expectVec(p.position(2.0), {1.0, 2.0, 2.5});
  expectVec(p.position(-1.0), p.origin); // before t = 0: at the start
  expectVec(p.velocity(2.0), {0.0, 0.0, -0.25});
  EXPECT_TRUE(std::isinf(p.length()));
}

TEST(NozzlePath, RasterIsASerpentine) {
  const NozzlePath p = raster();
  p.validate();
  // Passes of 4 m at 2 m/s (2 s each) joined by steps of 1 m (0.5 s each).
  EXPECT_EQ(p.length(), 3 * 4.0 + 2 * 1.0);
  EXPECT_EQ(p.duration(), 7.0);
  expectVec(p.position(1.0), {3.0, 0.0, 0.5});  // first pass, +x
  expectVec(p.position(2.25), {5.0, 0.5, 0.5}); // first step, +y
  expectVec(p.position(3.5), {3.0, 1.0, 0.5});  // second pass, -x
  expectVec(p.velocity(3.5), {-2.0, 0.0, 0.0});
  expectVec(p.position(6.0), {3.0, 2.0, 0.5});   // third pass, +x again
  expectVec(p.position(100.0), {5.0, 2.0, 0.5}); // ended: at the last corner, at rest
  expectVec(p.velocity(100.0), {});
}

TEST(NozzlePath, PolylineSegmentsHaveTheirSpeeds) {
  const NozzlePath p = polyline();
  p.validate();
  EXPECT_EQ(p.length(), 7.0);
  EXPECT_EQ(p.duration(), 3.0); // 5 m at 5 m/s, 2 m at 1 m/s
  expectVec(p.position(0.5), {1.5, 2.0, 0.0}, 1e-15);
  expectVec(p.velocity(0.5), {3.0, 4.0, 0.0}, 1e-15);
  expectVec(p.position(2.0), {3.0, 4.0, 1.0}, 1e-15);
  expectVec(p.velocity(2.0), {0.0, 0.0, 1.0});
  expectVec(p.position(3.0), {3.0, 4.0, 2.0});
}

TEST(NozzlePath, ContinuousAtEveryCorner) {
  for (const NozzlePath& p : {raster(), polyline()}) {
    std::vector<Vec3> pts;
    std::vector<double> spd;
    p.corners(pts, spd);
    double t = 0.0;
    for (std::size_t k = 0; k + 1 < pts.size(); ++k) {
      t += norm(pts[k + 1] - pts[k]) / spd[k];
      // A jump would show as a gap of the order of the segment; 1e-9 s at <= 5 m/s moves
      // the nozzle 5e-9 m, so 1e-8 m bounds a continuous path.
      expectVec(p.position(t - 1e-9), pts[k + 1], 1e-8);
      expectVec(p.position(t + 1e-9), pts[k + 1], 1e-8);
    }
  }
}

TEST(NozzlePath, BadPathsAreRejected) {
  NozzlePath line;
  line.kind = NozzlePath::Kind::Line;
  line.speed = 0.0;
  EXPECT_THROW(line.validate(), InvalidArgument);
  NozzlePath r = raster();
  r.pitch = 0.0;
  EXPECT_THROW(r.validate(), InvalidArgument);
  r = raster();
  r.step = r.direction; // no step direction left
  EXPECT_THROW(r.validate(), InvalidArgument);
  NozzlePath q = polyline();
  q.speeds.pop_back();
  EXPECT_THROW(q.validate(), InvalidArgument);
  q = polyline();
  q.points[1] = q.points[0];
  EXPECT_THROW(q.validate(), InvalidArgument);
}
