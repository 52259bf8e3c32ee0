// Dielectrophoresis (docs/model.md §5, "Dielectrophoresis"): F = 2 pi eps0 eps_m a^3 K
// grad |E|^2 against the closed form for a field linear along x (which the trilinear map
// holds exactly: 1e-12 is round-off), the sign of K (towards strong field or away), no force
// without a map or outside it, and the map's gradient converging at first order (the
// trilinear interpolant's derivative is constant across a cell) for a Coulomb field.
#include "electrodem/force/models/dielectrophoresis.hpp"
#include "electrodem/system/system.hpp"

#include "support/random.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>

using namespace electrodem;

namespace {

constexpr double kPi = std::numbers::pi;

/// A map on [0, 1]^3 with n points per axis of the field f(r).
template <class F>
std::shared_ptr<FieldMap> sampled(std::size_t n, F f) {
  auto m = std::make_shared<FieldMap>();
  const double h = 1.0 / static_cast<double>(n - 1);
  m->spacing = {h, h, h};
  m->dims = {n, n, n};
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t j = 0; j < n; ++j)
      for (std::size_t i = 0; i < n; ++i)
        m->values.push_back(f(Vec3{static_cast<double>(i) * h, static_cast<double>(j) * h,
                                   static_cast<double>(k) * h}));
  m->validate();
  return m;
}

/// One particle of permittivity epsP at r in the uniform field e0 plus the map; the force.
Vec3 forceOn(const Vec3& r, double epsP, double epsM, const Vec3& e0,
             std::shared_ptr<const FieldMap> map) {
  SpeciesTable sp;
  Species s;
  s.relativePermittivity = epsP;
  sp.add(s);
  ParticleStore ps;
  ParticleSpec p;
  p.position = r;
  p.radius = 0.01;
  ps.add(p, sp); // neutral: q E adds nothing
  ForceModel m;
  m.gravity.g = {};
  m.drag.model = DragModel::None;
  m.lorentz.electric = e0;
  m.lorentz.electricMap = std::move(map);
  m.dielectrophoresis.enabled = true;
  m.dielectrophoresis.mediumPermittivity = epsM;
  System sys(std::move(ps), sp, m);
  std::vector<Vec3> f, mo;
  sys.computeForces(1e-6, EvalPoint::Trial, f, mo);
  return f[0];
}

} // namespace

TEST(Dielectrophoresis, ALinearFieldGivesTheClosedForm) {
  const double g = 3e5, e0 = 1e5, a = 0.01;
  const auto map = sampled(5, [&](const Vec3& r) { return Vec3{g * r.x, 0.0, 0.0}; });
  const Vec3 r{0.37, 0.52, 0.61};
  for (const auto& [epsP, epsM] : {std::pair{4.0, 1.0}, std::pair{1.5, 2.0}}) {
    const double k = (epsP - epsM) / (epsP + 2.0 * epsM);
    // |E|^2 = (e0 + g x)^2: grad = 2 g (e0 + g x) along x.
    const double expected =
        2.0 * kPi * kVacuumPermittivity * epsM * a * a * a * k * 2.0 * g * (e0 + g * r.x);
    const Vec3 f = forceOn(r, epsP, epsM, {e0, 0.0, 0.0}, map);
    EXPECT_NEAR(f.x, expected, 1e-12 * std::abs(expected));
    EXPECT_LE(std::hypot(f.y, f.z), 1e-12 * std::abs(expected));
    // K > 0 draws the particle towards the stronger field (+x here), K < 0 pushes it away.
    EXPECT_EQ(f.x > 0.0, k > 0.0);
  }
  // Outside the map (Outside::Zero) and without a map: no force.
  EXPECT_EQ(forceOn({1.5, 0.5, 0.5}, 4.0, 1.0, {e0, 0.0, 0.0}, map), Vec3{});
  EXPECT_EQ(forceOn(r, 4.0, 1.0, {e0, 0.0, 0.0}, nullptr), Vec3{});
}

// The field of a point charge outside the map, E = c (r - s) / |r - s|^3, has grad |E|^2 =
// -4 c^2 (r - s) / |r - s|^6. The map's gradient is the derivative of the trilinear
// interpolant, first order in the spacing (second order only at the cells' centres): its
// largest error over 200 points halves, to within 15%, each time the spacing does.
TEST(Dielectrophoresis, TheMapsGradientConvergesAtFirstOrder) {
  const Vec3 source{-0.5, 0.5, 0.5};
  const double c = 1e4;
  const auto field = [&](const Vec3& r) {
    const Vec3 d = r - source;
    return (c / std::pow(norm(d), 3)) * d;
  };
  test_support::Rng rng{5};
  std::vector<Vec3> points;
  for (int k = 0; k < 200; ++k)
    points.push_back({rng.uniform(0.2, 0.8), rng.uniform(0.2, 0.8), rng.uniform(0.2, 0.8)});
  double previous = 0.0;
  for (const std::size_t n : {17u, 33u, 65u}) {
    const auto map = sampled(n, field);
    double worst = 0.0;
    for (const Vec3& r : points) {
      const Vec3 d = r - source;
      const Vec3 exact = (-4.0 * c * c / std::pow(norm(d), 6)) * d;
      const FieldMap::Gradient g = map->gradientAt(r);
      const Vec3 grad = 2.0 * Vec3{dot(g.value, g.ddx), dot(g.value, g.ddy), dot(g.value, g.ddz)};
      worst = std::max(worst, norm(grad - exact) / norm(exact));
    }
    if (previous > 0.0) {
      EXPECT_GT(previous / worst, 1.7) << n << " points";
      EXPECT_LT(previous / worst, 2.3) << n << " points";
    }
    previous = worst;
  }
}
