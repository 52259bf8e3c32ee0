#include "electrodem/geometry/shapes.hpp"

#include "electrodem/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <string>

namespace electrodem {

TriangleClosest closestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  // Ericson §5.1.5: test the Voronoi regions in turn with dot products of the edges and the
  // vectors to p (no division until the region is known).
  const Vec3 ab = b - a, ac = c - a;
  const Vec3 ap = p - a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0.0 && d2 <= 0.0) return {a, TriangleRegion::VertexA};
  const Vec3 bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0.0 && d4 <= d3) return {b, TriangleRegion::VertexB};
  const double vc = d1 * d4 - d3 * d2; // barycentric weight of c (times the area), sign only
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0)
    return {a + (d1 / (d1 - d3)) * ab, TriangleRegion::EdgeAB};
  const Vec3 cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0.0 && d5 <= d6) return {c, TriangleRegion::VertexC};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0)
    return {a + (d2 / (d2 - d6)) * ac, TriangleRegion::EdgeCA};
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0)
    return {b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b), TriangleRegion::EdgeBC};
  const double inv = 1.0 / (va + vb + vc);
  return {a + (vb * inv) * ab + (vc * inv) * ac, TriangleRegion::Face};
}

BoxClosest closestPointOnBox(const Vec3& p, const Box& b) {
  BoxClosest out;
  double q[3] = {p.x, p.y, p.z};
  const double lo[3] = {b.lo.x, b.lo.y, b.lo.z}, hi[3] = {b.hi.x, b.hi.y, b.hi.z};
  int clamped = 0;
  for (int k = 0; k < 3; ++k) {
    if (q[k] < lo[k]) {
      q[k] = lo[k], out.axis = k, out.side = -1.0, ++clamped;
    } else if (q[k] > hi[k]) {
      q[k] = hi[k], out.axis = k, out.side = 1.0, ++clamped;
    }
  }
  if (clamped == 0) { // inside (or on the surface): out through the nearest face
    double best = INFINITY;
    for (int k = 0; k < 3; ++k) {
      if (q[k] - lo[k] < best) best = q[k] - lo[k], out.axis = k, out.side = -1.0;
      if (hi[k] - q[k] < best) best = hi[k] - q[k], out.axis = k, out.side = 1.0;
    }
    q[out.axis] = out.side > 0 ? hi[out.axis] : lo[out.axis];
  }
  out.point = {q[0], q[1], q[2]};
  out.region = clamped == 0   ? BoxRegion::Inside
               : clamped == 1 ? BoxRegion::Face
               : clamped == 2 ? BoxRegion::Edge
                              : BoxRegion::Vertex;
  return out;
}

ContactGeometry boxGeometry(const Vec3& r, double R, const Box& b) {
  const BoxClosest q = closestPointOnBox(r, b);
  if (q.region == BoxRegion::Inside || q.region == BoxRegion::Face) {
    Vec3 normal{};
    (q.axis == 0 ? normal.x : q.axis == 1 ? normal.y : normal.z) = q.side;
    return planeGeometry(r, R, Plane{.point = q.point, .normal = normal});
  }
  return pointGeometry(r, R, q.point); // outside in 2 or 3 axes: r != q
}

namespace {

struct UnionFind {
  std::vector<std::uint32_t> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  std::uint32_t find(std::uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void join(std::uint32_t a, std::uint32_t b) {
    a = find(a), b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

// Normals this close count as coplanar for facets (both unit: 1 - cos(angle) < 1e-12, an
// angle below ~1.4e-6 rad; vertices shared, so parallel means coplanar).
constexpr double kCoplanarDot = 1.0 - 1e-12;

} // namespace

TriangleMesh::TriangleMesh(std::vector<Triangle> triangles) : tris_(std::move(triangles)) {
  require(!tris_.empty(), "mesh triangle count", tris_.size(), "at least one triangle");
  require(tris_.size() < (std::size_t{1} << 23), "mesh triangle count", tris_.size(),
          "fewer than 2^23 (the contact history's sub-key, PairHistory::wallKey)");
  lo_ = hi_ = tris_[0][0];
  double extent = 0.0;
  normals_.reserve(tris_.size());
  for (std::size_t t = 0; t < tris_.size(); ++t) {
    const Triangle& tr = tris_[t];
    for (const Vec3& v : tr) {
      require(isFinite(v), ("mesh triangle " + std::to_string(t) + " vertex").c_str(), v.x,
              "finite coordinates");
      lo_ = {std::min(lo_.x, v.x), std::min(lo_.y, v.y), std::min(lo_.z, v.z)};
      hi_ = {std::max(hi_.x, v.x), std::max(hi_.y, v.y), std::max(hi_.z, v.z)};
    }
    const Vec3 n = cross(tr[1] - tr[0], tr[2] - tr[0]);
    const double len = norm(n);
    require(len > 0.0, ("mesh triangle " + std::to_string(t) + " area").c_str(), 0.5 * len,
            "> 0 (a zero-area triangle has no normal)");
    normals_.push_back(n / len);
    extent += std::max({norm(tr[1] - tr[0]), norm(tr[2] - tr[1]), norm(tr[0] - tr[2])});
  }
  // Facets: coplanar neighbours across shared edges (vertices matched exactly, as STL stores
  // each triangle's own copies of them).
  std::map<std::array<double, 3>, std::uint32_t> vertexIds;
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> edgeOwner;
  UnionFind uf(tris_.size());
  for (std::size_t t = 0; t < tris_.size(); ++t) {
    std::uint32_t id[3];
    for (int k = 0; k < 3; ++k) {
      const Vec3& v = tris_[t][static_cast<std::size_t>(k)];
      id[k] = vertexIds.try_emplace({v.x, v.y, v.z}, static_cast<std::uint32_t>(vertexIds.size()))
                  .first->second;
    }
    for (int k = 0; k < 3; ++k) {
      const auto e = std::minmax(id[k], id[(k + 1) % 3]);
      const auto [it, inserted] = edgeOwner.try_emplace(e, static_cast<std::uint32_t>(t));
      if (!inserted && std::abs(dot(normals_[it->second], normals_[t])) >= kCoplanarDot)
        uf.join(it->second, static_cast<std::uint32_t>(t));
    }
  }
  facet_.resize(tris_.size());
  std::vector<std::uint32_t> rootId(tris_.size(), UINT32_MAX);
  for (std::size_t t = 0; t < tris_.size(); ++t) {
    std::uint32_t& id = rootId[uf.find(static_cast<std::uint32_t>(t))];
    if (id == UINT32_MAX) id = facetCount_++;
    facet_[t] = id;
  }
  // Grid: cells of about the mean longest edge, at most ~8 per triangle.
  cell_ = extent / static_cast<double>(tris_.size());
  const Vec3 span = hi_ - lo_;
  const double maxSpan = std::max({span.x, span.y, span.z});
  if (!(cell_ > 0.0)) cell_ = maxSpan > 0.0 ? maxSpan : 1.0;
  for (;;) {
    std::int64_t cells = 1;
    for (int k = 0; k < 3; ++k) {
      dims_[static_cast<std::size_t>(k)] =
          std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(span[k] / cell_)));
      cells *= dims_[static_cast<std::size_t>(k)];
    }
    if (cells <= 8 * static_cast<std::int64_t>(tris_.size()) + 64) break;
    cell_ *= 2.0;
  }
  const auto cellOf = [&](double x, int k) {
    const auto c = static_cast<std::int64_t>(std::floor((x - lo_[k]) / cell_));
    return std::clamp<std::int64_t>(c, 0, dims_[static_cast<std::size_t>(k)] - 1);
  };
  const std::size_t nCells = static_cast<std::size_t>(dims_[0] * dims_[1] * dims_[2]);
  std::vector<std::vector<std::uint32_t>> lists(nCells);
  for (std::size_t t = 0; t < tris_.size(); ++t) {
    const Triangle& tr = tris_[t];
    std::int64_t c0[3], c1[3];
    for (int k = 0; k < 3; ++k) {
      const double a = std::min({tr[0][k], tr[1][k], tr[2][k]});
      const double b = std::max({tr[0][k], tr[1][k], tr[2][k]});
      c0[k] = cellOf(a, k), c1[k] = cellOf(b, k);
    }
    for (std::int64_t x = c0[0]; x <= c1[0]; ++x)
      for (std::int64_t y = c0[1]; y <= c1[1]; ++y)
        for (std::int64_t z = c0[2]; z <= c1[2]; ++z)
          lists[static_cast<std::size_t>((z * dims_[1] + y) * dims_[0] + x)].push_back(
              static_cast<std::uint32_t>(t));
  }
  cellStart_.assign(nCells + 1, 0);
  for (std::size_t c = 0; c < nCells; ++c)
    cellStart_[c + 1] = cellStart_[c] + static_cast<std::uint32_t>(lists[c].size());
  cellTris_.reserve(cellStart_.back());
  for (const auto& l : lists) cellTris_.insert(cellTris_.end(), l.begin(), l.end());
}

namespace {

struct Candidate {
  std::uint32_t t;
  Vec3 q;    // closest point
  double d;  // |r - q|
  bool face; // in the face region (or within tol of it)
};

} // namespace

void TriangleMesh::contacts(const Vec3& r, double R, WallContacts& out) const {
  out.n = 0;
  const Vec3 qlo = r - Vec3{R, R, R}, qhi = r + Vec3{R, R, R};
  for (int k = 0; k < 3; ++k)
    if (qhi[k] < lo_[k] || qlo[k] > hi_[k]) return;
  // Candidate triangles of the cells under the sphere's bounding box (no allocation once the
  // per-thread scratch has grown).
  thread_local std::vector<std::uint32_t> tris;
  thread_local std::vector<Candidate> cand;
  tris.clear();
  cand.clear();
  std::int64_t c0[3], c1[3];
  for (int k = 0; k < 3; ++k) {
    const auto cl = [&](double x) {
      return std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor((x - lo_[k]) / cell_)),
                                      0, dims_[static_cast<std::size_t>(k)] - 1);
    };
    c0[k] = cl(qlo[k]), c1[k] = cl(qhi[k]);
  }
  for (std::int64_t x = c0[0]; x <= c1[0]; ++x)
    for (std::int64_t y = c0[1]; y <= c1[1]; ++y)
      for (std::int64_t z = c0[2]; z <= c1[2]; ++z) {
        const auto c = static_cast<std::size_t>((z * dims_[1] + y) * dims_[0] + x);
        tris.insert(tris.end(), cellTris_.begin() + cellStart_[c],
                    cellTris_.begin() + cellStart_[c + 1]);
      }
  std::sort(tris.begin(), tris.end());
  tris.erase(std::unique(tris.begin(), tris.end()), tris.end());
  // Points closer than tol are one point: a few roundings of the coordinates, far below any
  // overlap that matters (1e-9 R).
  const double tol =
      1e-9 * R + 1e-14 * std::max({std::abs(r.x), std::abs(r.y), std::abs(r.z), 1e-300});
  for (const std::uint32_t t : tris) {
    const Triangle& tr = tris_[t];
    const TriangleClosest cp = closestPointOnTriangle(r, tr[0], tr[1], tr[2]);
    const double d = norm(r - cp.point);
    if (!(d < R)) continue;
    bool face = cp.region == TriangleRegion::Face;
    if (!face) { // the projection onto the plane within tol of the closest point: a face contact
      const Vec3 proj = r - dot(r - tr[0], normals_[t]) * normals_[t];
      face = norm(proj - cp.point) <= tol;
    }
    cand.push_back({t, cp.point, d, face});
  }
  // Face candidates first, then by triangle: of coinciding points the first is kept.
  std::sort(cand.begin(), cand.end(), [](const Candidate& a, const Candidate& b) {
    return a.face != b.face ? a.face : a.t < b.t;
  });
  for (std::size_t i = 0; i < cand.size(); ++i) {
    const Candidate& ci = cand[i];
    bool keep = true;
    for (std::size_t j = 0; j < i && keep; ++j) keep = norm(cand[j].q - ci.q) > tol;
    if (keep && !ci.face) {
      // An edge or vertex point that lies on another triangle whose own closest point is
      // elsewhere (closer): the sphere is over that triangle, not over this edge.
      for (std::size_t k = 0; k < cand.size() && keep; ++k) {
        if (k == i) continue;
        const Triangle& tk = tris_[cand[k].t];
        const bool onK =
            norm(closestPointOnTriangle(ci.q, tk[0], tk[1], tk[2]).point - ci.q) <= tol;
        keep = !(onK && norm(cand[k].q - ci.q) > tol);
      }
    }
    if (!keep) continue;
    WallContact wc;
    if (ci.face) {
      const Triangle& tr = tris_[ci.t];
      const Vec3& n = normals_[ci.t];
      // Two-sided: the face's normal towards the sphere's side.
      const Vec3 side = dot(r - tr[0], n) >= 0.0 ? n : -n;
      wc.g = planeGeometry(r, R, Plane{.point = tr[0], .normal = side});
      wc.feature = facet_[ci.t];
    } else {
      wc.g = pointGeometry(r, R, ci.q);
      wc.feature = facetCount_ + ci.t;
    }
    if (!wc.g.touching) continue;
    if (out.n < kMaxWallContacts) {
      out.c[out.n++] = wc;
    } else { // full: replace the shallowest if this one is deeper
      auto* shallow =
          std::min_element(out.c.begin(), out.c.end(),
                           [](const auto& a, const auto& b) { return a.g.delta < b.g.delta; });
      if (shallow->g.delta < wc.g.delta) *shallow = wc;
    }
  }
}

} // namespace electrodem
