// Physics tests: a triangle mesh of a plane acts as the flat wall, and a
// sphere in a V-groove settles at the analytic overlap of each face (docs/substrates.md).
#include "electrodem/integrate/implicit_staggered.hpp"
#include "electrodem/sim/run.hpp"
#include "support/meshes.hpp"
#include "support/solver_variant.hpp"
#include "support/substrate_equilibrium.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

using namespace electrodem;
using electrodem::test_support::testImplicitParams;

namespace {

constexpr double kR = 0.05;
constexpr double kG = 9.81;

// The square [-1, 1]^2 in z = 0 as 2 x 16 x 16 triangles (edge 0.125, about 2.5 R), so
// spheres sit over faces, shared edges and vertices of 4 to 8 triangles.
std::shared_ptr<const TriangleMesh> flatMesh() {
  return std::make_shared<const TriangleMesh>(test_support::flatSquareMesh(16));
}

std::shared_ptr<const TriangleMesh> groove(double a) {
  return std::make_shared<const TriangleMesh>(test_support::vGrooveMesh(a));
}

ParticleStore oneSphere(const SpeciesTable& sp, const Vec3& at, const Vec3& v) {
  ParticleStore ps;
  ParticleSpec p;
  p.radius = kR;
  p.position = at;
  p.velocity = v;
  ps.add(p, sp);
  return ps;
}

Wall flatWall() {
  return Wall{.plane = Plane{.point = {0, 0, 0}, .normal = {0, 0, 1}}};
}

Wall meshWall(std::shared_ptr<const TriangleMesh> mesh) {
  Wall w;
  w.shape = WallShape::Mesh;
  w.mesh = std::move(mesh);
  return w;
}

ForceModel model(Wall wall, FrictionLaw friction) {
  ForceModel m;
  m.gravity.g = {0.0, 0.0, -kG};
  m.drag.model = DragModel::None;
  m.friction = friction;
  m.walls.push_back(std::move(wall));
  return m;
}

// Spheres over a vertex (0, 0), a shared edge (0.0625, 0.25), a diagonal, a face, sliding
// and spinning so that friction springs build up and they cross triangle boundaries.
ParticleStore spheres(const SpeciesTable& sp, double z) {
  ParticleStore ps;
  const Vec3 at[] = {{0, 0, z}, {0.0625, 0.25, z}, {-0.3125, -0.3125, z}, {0.4, -0.55, z}};
  for (std::size_t k = 0; k < 4; ++k) {
    ParticleSpec p;
    p.radius = kR;
    p.position = at[k];
    p.velocity = {0.3 * static_cast<double>(k) - 0.4, 0.2, -0.5};
    p.angularVelocity = {1.0, -2.0 * static_cast<double>(k), 0.5};
    ps.add(p, sp);
  }
  return ps;
}

} // namespace

// Why exact equality: on the mesh every contact is a face contact (the projection of the
// centre lies in a triangle, or within 1e-9 R of it on a shared edge or vertex), evaluated by
// planeGeometry of the triangle's plane. Its normal is exactly (0, 0, +-1) (a cross product
// of edges in z = 0 normalised) and its point differs from the flat wall's only in x and y,
// which multiply exact zeros: d, delta, area and lever arm are the flat wall's bits, and the
// one facet keeps one history entry (feature 0, the flat wall's key). So forces, springs and
// trajectories are bitwise those of the flat wall; any difference is a bug, no tolerance.
TEST(MeshSubstrate, FlatMeshForcesEqualTheFlatWall) {
  SpeciesTable sp;
  sp.add(Species{});
  System flat(spheres(sp, 0.045), sp, model(flatWall(), CundallStrack{}));
  System mesh(spheres(sp, 0.045), sp, model(meshWall(flatMesh()), CundallStrack{}));
  std::vector<Vec3> ff, fm, mf, mm;
  flat.computeForces(1e-5, EvalPoint::Trial, ff, mf);
  mesh.computeForces(1e-5, EvalPoint::Trial, fm, mm);
  for (std::size_t i = 0; i < ff.size(); ++i) {
    EXPECT_EQ(ff[i], fm[i]) << i;
    EXPECT_EQ(mf[i], mm[i]) << i;
  }
}

TEST(MeshSubstrate, DropAndSettleFollowsTheFlatWall) {
  SpeciesTable sp;
  sp.add(Species{});
  // Cundall-Strack: a tangential spring per contact in the history (the regularized law
  // keeps none).
  System flat(spheres(sp, 0.08), sp, model(flatWall(), CundallStrack{}));
  System mesh(spheres(sp, 0.08), sp, model(meshWall(flatMesh()), CundallStrack{}));
  ImplicitStaggered a(testImplicitParams()), b(testImplicitParams());
  for (const double t : {0.02, 0.05, 0.1, 0.3}) { // impact, sliding, rolling, settling
    advanceTo(flat, a, t);
    advanceTo(mesh, b, t);
    ASSERT_EQ(flat.time(), mesh.time());
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_EQ(flat.particles().position(i), mesh.particles().position(i)) << i << " " << t;
      EXPECT_EQ(flat.particles().angularVelocity(i), mesh.particles().angularVelocity(i));
    }
    EXPECT_EQ(flat.history().wallCount(), mesh.history().wallCount());
  }
  EXPECT_GT(flat.history().wallCount(), 0u); // the springs were exercised
}

// A V-groove z = |x| tan(a), a = 30 deg, as a mesh; a sphere in it under gravity, no
// friction. By symmetry each face carries N along its normal, whose vertical components
// carry the weight: 2 N cos(a) = m g. The face contact is the plane's (§7) with overlap
// delta = R - z cos(a), so N = K eps^2 A(delta) gives delta* (zohdiEquilibrium for the load N).
TEST(MeshSubstrate, SphereInVGrooveReachesAnalyticOverlap) {
  const double a = std::numbers::pi / 6;
  SpeciesTable sp;
  sp.add(Species{});
  ForceModel m = model(meshWall(groove(a)), NoFriction{});
  m.bond.enabled = false; // adhesion would shift the equilibrium
  // Touching both faces, at rest.
  System sys(oneSphere(sp, {0.0, 0.1, kR / std::cos(a)}, {}), sp, m);
  ImplicitStaggered integ(testImplicitParams());
  const double kTEnd = 1.5;
  advanceTo(sys, integ, kTEnd);

  const auto& s = sys.particles();
  const double kp =
      0.5 * (sys.forceField().particleStiffness(0) + sys.forceField().wallStiffness(0));
  const double load = s.mass(0) * kG / (2.0 * std::cos(a));
  const double deltaStar = test_support::zohdiEquilibrium(kR, kp, load);
  const double delta = kR - s.position(0).z * std::cos(a);
  // Transient: the vertical mode is damped by both contacts, each (2.7) c A along its normal,
  // cos^2(a) of it vertical: lambda = 2 c A cos^2(a) / (2 m). As in test_resting_contact
  // (where lambda T > 30 leaves e^-30 ~ 1e-13 of delta*), demand lambda T > 30; round-off is
  // ~1e-15 of delta*. Accepted: 1e-9 relative, still sharp (a wrong load split, angle or area
  // moves delta* by percent).
  const double lambda = sp[0].damping * test_support::substrateArea(kR, deltaStar) * std::cos(a) *
                        std::cos(a) / s.mass(0);
  std::printf("V-groove: delta* %.15e  simulated %.15e  rel.err %.2e  lambda T %.1f\n", deltaStar,
              delta, std::abs(delta - deltaStar) / deltaStar, lambda * kTEnd);
  ASSERT_GT(lambda * kTEnd, 30.0);
  EXPECT_NEAR(delta, deltaStar, 1e-9 * deltaStar);
  EXPECT_NEAR(s.position(0).x, 0.0, 1e-12); // stays on the groove's axis
  EXPECT_LT(norm(s.velocity(0)), 1e-9);
}

// A sphere resting on a raised pad (a box wall) settles as on the plane of the pad's top.
TEST(MeshSubstrate, SphereOnBoxTopEqualsThePlane) {
  SpeciesTable sp;
  sp.add(Species{});
  Wall pad;
  pad.shape = WallShape::Box;
  pad.box = Box{{-0.9, -0.9, -0.2}, {0.9, 0.9, 0.0}};
  System flat(spheres(sp, 0.08), sp, model(flatWall(), RegularizedStickSlip{}));
  System box(spheres(sp, 0.08), sp, model(pad, RegularizedStickSlip{}));
  ImplicitStaggered a(testImplicitParams()), b(testImplicitParams());
  // Exact for the reason of the flat mesh: the top face's plane (normal exactly +z) through
  // planeGeometry. Short enough that no sphere reaches the pad's border (|x|, |y| < 0.9): the
  // spheres share the adaptive step, so one falling off would change them all.
  advanceTo(flat, a, 0.1);
  advanceTo(box, b, 0.1);
  for (std::size_t i = 0; i < 4; ++i) {
    ASSERT_LT(std::abs(box.particles().position(i).x), 0.9 - kR);
    ASSERT_LT(std::abs(box.particles().position(i).y), 0.9 - kR);
    EXPECT_EQ(flat.particles().position(i), box.particles().position(i)) << i;
  }
}

// The two faces of a V-groove keep separate friction springs: two history entries of wall 0,
// one per facet (PairHistory::wallKey's feature), both growing along the sliding direction.
TEST(MeshSubstrate, VGrooveFacesKeepSeparateSprings) {
  const double a = std::numbers::pi / 6;
  SpeciesTable sp;
  sp.add(Species{});
  // Pressed into both faces, sliding along the groove.
  System sys(oneSphere(sp, {0.0, 0.0, 0.99 * kR / std::cos(a)}, {0.0, 0.05, 0.0}), sp,
             model(meshWall(groove(a)), CundallStrack{}));
  ImplicitStaggered integ(testImplicitParams());
  advanceTo(sys, integ, 1e-3);
  ASSERT_EQ(sys.history().wallCount(), 2u);
  std::vector<std::uint32_t> features;
  for (const auto& [key, entry] : sys.history().walls()) {
    EXPECT_EQ(PairHistory::wallOfKey(key), 0u);
    EXPECT_EQ(key >> 32, 0u);
    EXPECT_GT(std::abs(entry.spring.y), 0.0);
    features.push_back(PairHistory::featureOfKey(key));
  }
  std::sort(features.begin(), features.end());
  EXPECT_EQ(features, (std::vector<std::uint32_t>{0, 1})); // the two facets
}
