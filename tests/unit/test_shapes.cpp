// Unit tests: closest points on boxes and triangles for every region, and
// the mesh's one-contact-per-feature rule against the flat wall (docs/substrates.md).
#include "electrodem/core/error.hpp"
#include "electrodem/geometry/wall.hpp"
#include "support/meshes.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using namespace electrodem;

namespace {

void expectVec(const Vec3& a, const Vec3& b, double tol = 1e-15) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

// Exactly equal (== on doubles: -0 equals 0, which a flipped mesh normal may give).
void expectSameGeometry(const ContactGeometry& a, const ContactGeometry& b) {
  EXPECT_EQ(a.n.x, b.n.x);
  EXPECT_EQ(a.n.y, b.n.y);
  EXPECT_EQ(a.n.z, b.n.z);
  EXPECT_EQ(a.d, b.d);
  EXPECT_EQ(a.delta, b.delta);
  EXPECT_EQ(a.eps, b.eps);
  EXPECT_EQ(a.area, b.area);
  EXPECT_EQ(a.li, b.li);
  EXPECT_EQ(a.touching, b.touching);
}

const Vec3 kA{0, 0, 0}, kB{1, 0, 0}, kC{0, 1, 0};

} // namespace

TEST(TriangleClosest, EveryRegion) {
  struct Case {
    Vec3 p, q;
    TriangleRegion region;
  };
  // Hand-computed: the triangle lies in z = 0, so the closest point of the face region is
  // the projection; outside it the nearest edge point or vertex.
  const Case cases[] = {
      {{0.25, 0.25, 1.0}, {0.25, 0.25, 0.0}, TriangleRegion::Face},
      {{-1.0, -1.0, 0.5}, kA, TriangleRegion::VertexA},
      {{2.0, -0.5, 0.0}, kB, TriangleRegion::VertexB},
      {{-0.5, 2.0, 0.3}, kC, TriangleRegion::VertexC},
      {{0.5, -1.0, 0.2}, {0.5, 0.0, 0.0}, TriangleRegion::EdgeAB},
      {{1.0, 1.0, 0.5}, {0.5, 0.5, 0.0}, TriangleRegion::EdgeBC},
      {{-1.0, 0.5, -0.7}, {0.0, 0.5, 0.0}, TriangleRegion::EdgeCA},
  };
  for (const Case& c : cases) {
    const TriangleClosest r = closestPointOnTriangle(c.p, kA, kB, kC);
    EXPECT_EQ(r.region, c.region) << c.p.x << " " << c.p.y << " " << c.p.z;
    expectVec(r.point, c.q);
  }
}

TEST(BoxClosest, EveryRegionAndInside) {
  const Box b{{0, 0, 0}, {1, 1, 1}};
  BoxClosest q = closestPointOnBox({0.5, 0.5, 2.0}, b);
  EXPECT_EQ(q.region, BoxRegion::Face);
  EXPECT_EQ(q.axis, 2);
  EXPECT_EQ(q.side, 1.0);
  expectVec(q.point, {0.5, 0.5, 1.0});
  q = closestPointOnBox({2.0, 0.5, 2.0}, b);
  EXPECT_EQ(q.region, BoxRegion::Edge);
  expectVec(q.point, {1.0, 0.5, 1.0});
  q = closestPointOnBox({-1.0, -1.0, -1.0}, b);
  EXPECT_EQ(q.region, BoxRegion::Vertex);
  expectVec(q.point, {0.0, 0.0, 0.0});
  // Inside: out through the nearest face (z = 1 at 0.1; x = 0 at 0.1 for the second).
  q = closestPointOnBox({0.5, 0.4, 0.9}, b);
  EXPECT_EQ(q.region, BoxRegion::Inside);
  EXPECT_EQ(q.axis, 2);
  EXPECT_EQ(q.side, 1.0);
  expectVec(q.point, {0.5, 0.4, 1.0});
  q = closestPointOnBox({0.1, 0.5, 0.45}, b);
  EXPECT_EQ(q.axis, 0);
  EXPECT_EQ(q.side, -1.0);
  expectVec(q.point, {0.0, 0.5, 0.45});
}

TEST(BoxClosest, AllSixFacesTwelveEdgesEightVertices) {
  // From outside along each of the 26 directions s in {-1, 0, 1}^3 \ {0}: the closest point is
  // the centre moved to the box's surface along the non-zero axes (a face for one, an edge
  // for two, a vertex for three).
  const Box b{{-1, -2, -3}, {1, 2, 3}};
  const double half[3] = {1, 2, 3};
  int faces = 0, edges = 0, vertices = 0;
  for (int sx = -1; sx <= 1; ++sx)
    for (int sy = -1; sy <= 1; ++sy)
      for (int sz = -1; sz <= 1; ++sz) {
        const int s[3] = {sx, sy, sz};
        const int nonZero = (sx != 0) + (sy != 0) + (sz != 0);
        if (nonZero == 0) continue;
        Vec3 p{0.1, -0.2, 0.3}, q = p;
        for (int k = 0; k < 3; ++k) {
          if (s[k] == 0) continue;
          (k == 0 ? p.x : k == 1 ? p.y : p.z) = s[k] * (half[k] + 0.5);
          (k == 0 ? q.x : k == 1 ? q.y : q.z) = s[k] * half[k];
        }
        const BoxClosest c = closestPointOnBox(p, b);
        EXPECT_EQ(c.region, nonZero == 1   ? BoxRegion::Face
                            : nonZero == 2 ? BoxRegion::Edge
                                           : BoxRegion::Vertex);
        EXPECT_EQ(c.point, q) << sx << sy << sz;
        (nonZero == 1 ? faces : nonZero == 2 ? edges : vertices) += 1;
      }
  EXPECT_EQ(faces, 6);
  EXPECT_EQ(edges, 12);
  EXPECT_EQ(vertices, 8);
}

TEST(BoxGeometry, TopIsThePlaneAndEdgeHasEdgeNormal) {
  const Box pad{{-1, -1, -0.5}, {1, 1, 0.2}};
  const Vec3 r{0.3, -0.4, 0.27};
  const double R = 0.1;
  // A sphere on the pad's top: the contact of the plane z = 0.2 (same formulas, same bits).
  expectSameGeometry(boxGeometry(r, R, pad),
                     planeGeometry(r, R, Plane{.point = {0, 0, 0.2}, .normal = {0, 0, 1}}));
  // At the edge x = 1, z = 0.2: centre 0.05 out along both axes, d = 0.05 sqrt(2), normal
  // from the centre to the edge at 45 degrees.
  const Vec3 re{1.05, 0.0, 0.25};
  const ContactGeometry g = boxGeometry(re, R, pad);
  const double d = 0.05 * std::sqrt(2.0);
  ASSERT_TRUE(g.touching);
  EXPECT_NEAR(g.d, d, 1e-15);
  EXPECT_NEAR(g.delta, R - d, 1e-15);
  expectVec(g.n, {-std::sqrt(0.5), 0.0, -std::sqrt(0.5)});
  EXPECT_NEAR(g.area, std::acos(-1.0) * (R * R - d * d), 1e-15);
  EXPECT_NEAR(g.li, d, 1e-15);
  // Centre inside the pad, nearest to the top: pushed out through the top with d < 0.
  const ContactGeometry in = boxGeometry({0.0, 0.0, 0.15}, R, pad);
  EXPECT_NEAR(in.d, -0.05, 1e-15);
  expectVec(in.n, {0, 0, -1});
}

namespace {

// The square as 2 x 8 x 8 triangles (edge 0.25).
TriangleMesh flatMesh() {
  return test_support::flatSquareMesh(8);
}

} // namespace

TEST(MeshContacts, FlatMeshGivesTheFlatWallsOneContact) {
  const TriangleMesh mesh = flatMesh();
  EXPECT_EQ(mesh.facetCount(), 1u); // one coplanar facet
  const Plane flat{.point = {0, 0, 0}, .normal = {0, 0, 1}};
  const double R = 0.1;
  // Over a vertex shared by 8 triangles (0, 0) and by 4 (0.25, 0.25 corner pattern), over a
  // shared edge (0.125, 0), over a diagonal (0.125, 0.125), near an edge (0.01 off it, so a
  // neighbour's edge point is within R), in a face, at the mesh's border, and from below.
  const Vec3 centres[] = {{0, 0, 0.09},         {0.25, 0.25, 0.05}, {0.125, 0, 0.08},
                          {0.125, 0.125, 0.07}, {0.26, 0.1, 0.095}, {0.3, 0.61, 0.02},
                          {-0.99, -0.99, 0.09}, {0.5, 0.0, -0.06}};
  for (const Vec3& r : centres) {
    WallContacts c;
    mesh.contacts(r, R, c);
    ASSERT_EQ(c.n, 1u) << r.x << " " << r.y << " " << r.z;
    const Plane side = r.z >= 0 ? flat : Plane{.point = {0, 0, 0}, .normal = {0, 0, -1}};
    expectSameGeometry(c.c[0].g, planeGeometry(r, R, side));
    EXPECT_EQ(c.c[0].feature, 0u);
  }
  WallContacts none;
  mesh.contacts({0.0, 0.0, 0.11}, R, none);
  EXPECT_EQ(none.n, 0u);
  mesh.contacts({1.2, 0.0, 0.0}, R, none); // beyond the border by more than R
  EXPECT_EQ(none.n, 0u);
}

TEST(MeshContacts, BorderEdgeAndVGrooveAndRidge) {
  // Beyond the border edge x = 1 of the flat mesh: an edge contact, normal towards the edge.
  const TriangleMesh flat = flatMesh();
  WallContacts c;
  flat.contacts({1.06, 0.1, 0.0}, 0.1, c);
  ASSERT_EQ(c.n, 1u);
  expectVec(c.c[0].g.n, {-1, 0, 0}, 1e-12);
  EXPECT_NEAR(c.c[0].g.delta, 0.04, 1e-12);
  EXPECT_GE(c.c[0].feature, flat.facetCount()); // an edge feature

  // A V-groove: z = |x| tan(a) for a = 30 deg, two facets of two triangles each.
  const TriangleMesh groove = test_support::vGrooveMesh(std::acos(-1.0) / 6);
  EXPECT_EQ(groove.facetCount(), 2u);
  const double R = 0.1, z = 0.11; // distance to each face z cos(a) = 0.0953 < R
  groove.contacts({0, 0.3, z}, R, c);
  ASSERT_EQ(c.n, 2u);
  EXPECT_NE(c.c[0].feature, c.c[1].feature);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_NEAR(c.c[k].g.d, z * std::cos(std::acos(-1.0) / 6), 1e-15);
    EXPECT_NEAR(std::abs(c.c[k].g.n.x), 0.5, 1e-15); // sin 30 deg
  }
  // The same mesh seen from below is a ridge: one contact at the shared edge (x = 0),
  // the two triangles' edge points merged into one.
  groove.contacts({0, 0.3, -0.05}, R, c);
  ASSERT_EQ(c.n, 1u);
  // The edge point is interpolated along the edge of length 2: rounding ~ 2 ulp(2) there,
  // over d = 0.05 in the normal: ~1e-14.
  expectVec(c.c[0].g.n, {0, 0, 1}, 1e-13);
  EXPECT_NEAR(c.c[0].g.d, 0.05, 1e-15);
}

TEST(MeshContacts, RejectsZeroAreaTriangles) {
  EXPECT_THROW(TriangleMesh({{Vec3{0, 0, 0}, Vec3{1, 0, 0}, Vec3{2, 0, 0}}}), InvalidArgument);
  EXPECT_THROW(TriangleMesh(std::vector<TriangleMesh::Triangle>{}), InvalidArgument);
}

TEST(WallContacts, EveryShapeThroughOneFunction) {
  Wall plane;
  plane.plane = Plane{.point = {0, 0, 0}, .normal = {0, 0, 1}};
  Wall box;
  box.shape = WallShape::Box;
  box.box = Box{{-1, -1, -1}, {1, 1, 0}};
  Wall mesh;
  mesh.shape = WallShape::Mesh;
  mesh.mesh = std::make_shared<const TriangleMesh>(flatMesh());
  const Vec3 r{0.1, 0.2, 0.05};
  const ContactGeometry want = planeGeometry(r, 0.1, plane.plane);
  for (const Wall* w : {&plane, &box, &mesh}) {
    int n = 0;
    forEachWallContact(r, 0.1, *w, [&](const WallContact& c) {
      expectSameGeometry(c.g, want);
      ++n;
    });
    EXPECT_EQ(n, 1);
    EXPECT_TRUE(touchesWall(r, 0.1, *w));
    EXPECT_FALSE(touchesWall({0, 0, 0.2}, 0.1, *w));
  }
}
