// Nozzle paths (docs/printing.md).
#include "electrodem/sim/nozzle_path.hpp"

#include "electrodem/core/error.hpp"

#include <cmath>
#include <limits>
#include <utility>

namespace electrodem {

namespace {

Vec3 unit(const Vec3& v) {
  return (1.0 / norm(v)) * v;
}

bool positiveFinite(double x) {
  return std::isfinite(x) && x > 0.0;
}

/// Where on the corners' polyline the nozzle is at t: segment k and the time into it.
struct Along {
  std::size_t k;
  double tau;
  bool ended;
};

Along locate(const std::vector<Vec3>& pts, const std::vector<double>& spd, double t) {
  double t0 = 0.0;
  for (std::size_t k = 0; k + 1 < pts.size(); ++k) {
    const double len = norm(pts[k + 1] - pts[k]);
    const double t1 = t0 + len / spd[k];
    if (t < t1) return {k, t - t0, false};
    t0 = t1;
  }
  return {pts.size() - 2, 0.0, true};
}

} // namespace

void NozzlePath::validate() const {
  switch (kind) {
  case Kind::Fixed:
    require(isFinite(origin), "nozzle position", origin.x, "finite");
    return;
  case Kind::Line:
    require(isFinite(origin), "line start", origin.x, "finite");
    require(isFinite(direction) && norm(direction) > 0.0, "line direction length", norm(direction),
            "finite and > 0");
    require(positiveFinite(speed), "line speed", speed, "finite and > 0 [m/s]");
    return;
  case Kind::Raster: {
    require(isFinite(origin), "raster origin", origin.x, "finite");
    require(isFinite(direction) && norm(direction) > 0.0, "raster pass direction length",
            norm(direction), "finite and > 0");
    require(isFinite(step), "raster step direction", step.x, "finite");
    const Vec3 u = unit(direction);
    require(norm(step - dot(step, u) * u) > 1e-12 * norm(step), "raster step direction",
            norm(step - dot(step, u) * u), "not parallel to the pass direction");
    require(positiveFinite(speed), "raster speed", speed, "finite and > 0 [m/s]");
    require(positiveFinite(width), "raster width", width, "finite and > 0 [m]");
    require(positiveFinite(pitch), "raster pitch", pitch, "finite and > 0 [m]");
    require(passes >= 1, "raster passes", passes, ">= 1");
    return;
  }
  case Kind::Polyline:
    require(points.size() >= 2, "polyline point count", points.size(), ">= 2");
    require(speeds.size() + 1 == points.size(), "polyline speed count", speeds.size(),
            detail::concat("one per segment, ", points.size() - 1).c_str());
    for (std::size_t k = 0; k < points.size(); ++k) {
      require(isFinite(points[k]), detail::concat("polyline point ", k).c_str(), points[k].x,
              "finite");
      if (k == 0) continue;
      require(norm(points[k] - points[k - 1]) > 0.0,
              detail::concat("polyline segment ", k - 1, " length").c_str(),
              norm(points[k] - points[k - 1]), "> 0 (two equal points in a row)");
      require(positiveFinite(speeds[k - 1]), detail::concat("polyline speed ", k - 1).c_str(),
              speeds[k - 1], "finite and > 0 [m/s]");
    }
    return;
  }
}

void NozzlePath::corners(std::vector<Vec3>& pts, std::vector<double>& spd) const {
  if (kind == Kind::Polyline) {
    pts = points;
    spd = speeds;
    return;
  }
  pts.clear();
  spd.clear();
  if (kind != Kind::Raster) return;
  // A serpentine: pass k runs along +u (k even) or -u (k odd), then steps by pitch along v.
  const Vec3 u = unit(direction);
  const Vec3 v = unit(step - dot(step, u) * u);
  Vec3 p = origin;
  for (std::size_t k = 0; k < passes; ++k) {
    pts.push_back(p);
    p = p + ((k % 2 == 0) ? width : -width) * u;
    pts.push_back(p);
    p = p + pitch * v;
  }
  spd.assign(pts.size() - 1, speed);
}

namespace {

/// Position and velocity on a raster's or polyline's corners at t >= 0 (at rest at the
/// last corner once it is reached).
std::pair<Vec3, Vec3> onCorners(const NozzlePath& p, double t) {
  std::vector<Vec3> pts;
  std::vector<double> spd;
  p.corners(pts, spd);
  const Along a = locate(pts, spd, t);
  if (a.ended) return {pts.back(), {}};
  const Vec3 dir = unit(pts[a.k + 1] - pts[a.k]);
  return {pts[a.k] + (spd[a.k] * a.tau) * dir, spd[a.k] * dir};
}

} // namespace

Vec3 NozzlePath::position(double t) const {
  t = std::max(t, 0.0);
  switch (kind) {
  case Kind::Fixed:
    return origin;
  case Kind::Line:
    return origin + (speed * t) * unit(direction);
  case Kind::Raster:
  case Kind::Polyline:
    return onCorners(*this, t).first;
  }
  return origin;
}

Vec3 NozzlePath::velocity(double t) const {
  if (t < 0.0 || kind == Kind::Fixed) return {};
  if (kind == Kind::Line) return speed * unit(direction);
  return onCorners(*this, t).second;
}

namespace {

/// The summed length [m] and travel time [s] of a raster's or polyline's segments.
std::pair<double, double> totals(const NozzlePath& p) {
  std::vector<Vec3> pts;
  std::vector<double> spd;
  p.corners(pts, spd);
  double l = 0.0, t = 0.0;
  for (std::size_t k = 0; k + 1 < pts.size(); ++k) {
    const double seg = norm(pts[k + 1] - pts[k]);
    l += seg;
    t += seg / spd[k];
  }
  return {l, t};
}

} // namespace

double NozzlePath::length() const {
  if (kind == Kind::Fixed) return 0.0;
  if (kind == Kind::Line) return std::numeric_limits<double>::infinity();
  return totals(*this).first;
}

double NozzlePath::duration() const {
  if (kind == Kind::Fixed) return 0.0;
  if (kind == Kind::Line) return std::numeric_limits<double>::infinity();
  return totals(*this).second;
}

} // namespace electrodem
