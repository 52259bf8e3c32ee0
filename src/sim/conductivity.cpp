// The deposit's contact network as a resistor network (docs/analysis.md, "Effective
// conductivity"; paper Sec. 5, Eq. (5.1)).
#include "electrodem/sim/conductivity.hpp"

#include "electrodem/sim/touching_pairs.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/geometry/contact_geometry.hpp"
#include "electrodem/sim/deposit.hpp"
#include "electrodem/system/system.hpp"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

namespace electrodem {

namespace {

/// A touching pair and its contact radius.
struct Contact {
  std::uint32_t i, j;
  double a;
};

/// The contact radius of a contact of area A = pi a^2 (docs/model.md §2, (A.1)).
double radiusOf(const ContactGeometry& g) {
  return std::sqrt(g.area / std::numbers::pi);
}

/// Every touching pair (overlap > 0, minimum image across periodic faces), from a private
/// contact list at the present positions (as analyze() does when the system's is stale).
std::vector<Contact> touchingPairs(const System& sys) {
  const ParticleStore& s = sys.particles();
  std::vector<Contact> out;
  if (s.size() == 0) return out;
  NeighborSettings st;
  st.periodic = sys.interactions().contacts().box();
  NeighborList list(CutoffRule{.radiusFactor = 1.0, .fixed = 0.0}, st);
  list.build(s);
  forEachTouchingPair(list, s, [&](std::size_t i, std::size_t j, const ContactGeometry& g) {
    out.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j), radiusOf(g)});
  });
  return out;
}

/// Connected components of the particles with keep[i] over the contacts between kept
/// particles (breadth-first over a CSR adjacency); unkept particles get kNone.
constexpr std::uint32_t kNone = static_cast<std::uint32_t>(-1);
std::vector<std::uint32_t> components(std::size_t n, const std::vector<Contact>& contacts,
                                      const std::vector<std::uint8_t>& keep) {
  std::vector<std::size_t> offset(n + 1, 0);
  for (const Contact& c : contacts)
    if (keep[c.i] && keep[c.j]) {
      ++offset[c.i + 1];
      ++offset[c.j + 1];
    }
  for (std::size_t i = 0; i < n; ++i) offset[i + 1] += offset[i];
  std::vector<std::uint32_t> adj(offset[n]);
  std::vector<std::size_t> fill(offset.begin(), offset.end() - 1);
  for (const Contact& c : contacts)
    if (keep[c.i] && keep[c.j]) {
      adj[fill[c.i]++] = c.j;
      adj[fill[c.j]++] = c.i;
    }
  std::vector<std::uint32_t> id(n, kNone);
  std::vector<std::uint32_t> queue;
  std::uint32_t next = 0;
  for (std::size_t s = 0; s < n; ++s) {
    if (!keep[s] || id[s] != kNone) continue;
    id[s] = next;
    queue.assign(1, static_cast<std::uint32_t>(s));
    for (std::size_t q = 0; q < queue.size(); ++q)
      for (std::size_t e = offset[queue[q]]; e < offset[queue[q] + 1]; ++e)
        if (id[adj[e]] == kNone) {
          id[adj[e]] = next;
          queue.push_back(adj[e]);
        }
    ++next;
  }
  return id;
}

/// The coordinate axis (0, 1, 2) that a unit vector lies along, or -1.
int coordinateAxis(const Vec3& e) {
  const double c[3] = {std::abs(e.x), std::abs(e.y), std::abs(e.z)};
  for (int k = 0; k < 3; ++k)
    if (std::abs(c[k] - 1.0) <= 1e-12) return k;
  return -1;
}

const char* axisName(ConductivityAxis a) {
  constexpr const char* kNames[] = {"\"normal\"", "\"x\"", "\"y\"", "\"z\""};
  return kNames[static_cast<int>(a)];
}

Vec3 unitAxis(int k) {
  return {k == 0 ? 1.0 : 0.0, k == 1 ? 1.0 : 0.0, k == 2 ? 1.0 : 0.0};
}

/// Refuses options the state does not fit; returns the axis e before the electrodes fix it.
Vec3 requestedAxis(const std::vector<Wall>& walls, const ConductivityOptions& o) {
  require(std::isfinite(o.cgTolerance) && o.cgTolerance > 0.0, "conductivity: cg_tolerance",
          o.cgTolerance, "finite and > 0");
  require(o.electrodeConductivity > 0.0, "conductivity: electrode conductivity",
          o.electrodeConductivity, "> 0 (inf: a perfect conductor)");
  require(std::isfinite(o.topDepth) && o.topDepth >= 0.0, "conductivity: top electrode depth",
          o.topDepth, "finite and >= 0 [m] (0: automatic)");
  const bool substrate = o.electrodes == ElectrodeLayout::SubstrateToTop;
  if (substrate || o.axis == ConductivityAxis::Normal)
    require(o.substrateWall < walls.size(), "conductivity: substrate wall index", o.substrateWall,
            walls.empty() ? "a wall index, but the model has no walls"
                          : "the index of a wall of the model");
  if (substrate || o.axis == ConductivityAxis::Normal) // its plane is the electrode / axis
    require(walls[o.substrateWall].shape == WallShape::Plane, "conductivity: substrate wall shape",
            static_cast<int>(walls[o.substrateWall].shape),
            "a plane (shape 0; docs/substrates.md)");
  return o.axis == ConductivityAxis::Normal
             ? walls[o.substrateWall].plane.normal / norm(walls[o.substrateWall].plane.normal)
             : unitAxis(static_cast<int>(o.axis) - 1);
}

/// The particles taken into the network and their electrode contact radii (0: none).
struct TakenParticles {
  std::vector<std::uint8_t> keep;
  std::vector<double> aLo, aHi;
  explicit TakenParticles(std::size_t n) : keep(n, 0), aLo(n, 0.0), aHi(n, 0.0) {}
};

/// The substrate (V = 1) and a plane parallel to it at the deposit's top (V = 0); the deposit
/// is taken (docs/analysis.md "Electrodes", substrate_to_top). Sets e to the substrate normal.
void takeSubstrateToTop(const System& sys, const ConductivityOptions& o,
                        const std::vector<Contact>& contacts, Vec3& e, TakenParticles& p,
                        ConductivityResult& r) {
  const ParticleStore& s = sys.particles();
  const std::size_t n = s.size();
  const Plane& base = sys.forceField().model().walls[o.substrateWall].plane;
  const Vec3 nrm = base.normal / norm(base.normal);
  require(std::abs(std::abs(dot(e, nrm)) - 1.0) <= 1e-12,
          "conductivity: axis (electrodes = substrate_to_top)", axisName(o.axis),
          "the substrate wall's normal (\"normal\", or the coordinate axis along it)");
  e = nrm;
  for (std::size_t i = 0; i < n; ++i) {
    const ContactGeometry g = planeGeometry(s.position(i), s.radius(i), base);
    if (g.touching) p.aLo[i] = radiusOf(g);
  }
  // The deposit: the particles joined by contacts to one touching the substrate.
  const std::vector<std::uint8_t> all(n, 1);
  const std::vector<std::uint32_t> comp = components(n, contacts, all);
  std::vector<std::uint8_t> rooted(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    if (p.aLo[i] > 0.0) rooted[comp[i]] = 1;
  double top = 0.0, rMin = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    if (!rooted[comp[i]]) continue;
    p.keep[i] = 1;
    top = std::max(top, dot(s.position(i) - base.point, e) + s.radius(i));
    rMin = std::min(rMin, s.radius(i));
  }
  const bool any = std::isfinite(rMin);
  const double depth = o.topDepth > 0.0 ? o.topDepth : any ? kTopDepthFraction * rMin : 0.0;
  r.lo = 0.0;
  r.hi = any ? std::max(top - depth, 0.0) : 0.0;
  // A particle whose surface reaches above the plane touches it: the contact of a sphere
  // with a plane (planeGeometry), the plane's normal pointing down into the deposit.
  const Plane lid{.point = base.point + r.hi * e, .normal = -e};
  for (std::size_t i = 0; i < n; ++i) {
    if (!p.keep[i]) continue;
    const ContactGeometry g = planeGeometry(s.position(i), s.radius(i), lid);
    if (g.touching) p.aHi[i] = radiusOf(g);
  }
  if (o.crossSection) {
    r.crossSection = *o.crossSection;
  } else if (any) {
    DepositOptions d;
    d.substrateWall = o.substrateWall;
    d.cellSize = o.cellSize;
    r.crossSection = computeDeposit(sys, d).footprintArea;
  }
}

/// The planes x_e = box_lo_e (V = 1) and x_e = box_hi_e (V = 0); the particles meeting the
/// slab within the box's other extents are taken (docs/analysis.md "Electrodes", box).
void takeBox(const System& sys, const ConductivityOptions& o, Vec3& e, TakenParticles& p,
             ConductivityResult& r) {
  const ParticleStore& s = sys.particles();
  const int k = coordinateAxis(e);
  require(k >= 0, "conductivity: axis (electrodes = box)", axisName(o.axis),
          "along a coordinate axis (\"x\", \"y\", \"z\", or a substrate normal along one)");
  require(!sys.interactions().contacts().box().axes[static_cast<std::size_t>(k)],
          "conductivity: axis (electrodes = box)", axisName(o.axis),
          "an axis that is not periodic");
  const double lo[3] = {o.boxLo.x, o.boxLo.y, o.boxLo.z};
  const double hi[3] = {o.boxHi.x, o.boxHi.y, o.boxHi.z};
  for (int d = 0; d < 3; ++d)
    require(lo[d] < hi[d], "conductivity: box_hi - box_lo", hi[d] - lo[d], "> 0 along every axis");
  e = unitAxis(k);
  r.lo = lo[k];
  r.hi = hi[k];
  r.crossSection = 1.0;
  for (int d = 0; d < 3; ++d)
    if (d != k) r.crossSection *= hi[d] - lo[d];
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Vec3 x = s.position(i);
    const double c[3] = {x.x, x.y, x.z};
    const double R = s.radius(i);
    bool in = c[k] > lo[k] - R && c[k] < hi[k] + R;
    for (int d = 0; d < 3; ++d)
      if (d != k) in = in && c[d] >= lo[d] && c[d] <= hi[d];
    if (!in) continue;
    p.keep[i] = 1;
    // A sphere crossing an electrode plane meets it in the circle a^2 = R^2 - d^2 (the
    // contact area planeGeometry gives a centre at distance d on the inner side).
    const double dLo = c[k] - lo[k], dHi = hi[k] - c[k];
    if (std::abs(dLo) < R) p.aLo[i] = std::sqrt(R * R - dLo * dLo);
    if (std::abs(dHi) < R) p.aHi[i] = std::sqrt(R * R - dHi * dHi);
  }
}

constexpr std::uint32_t kFloating = static_cast<std::uint32_t>(-1);

/// Components of the taken particles; those touching both electrodes percolate (docs/
/// analysis.md "Kirchhoff's equations"). Returns each particle's unknown (kFloating: none)
/// and counts the network into r.
std::vector<std::uint32_t> percolatingUnknowns(const std::vector<Contact>& contacts,
                                               const TakenParticles& p, ConductivityResult& r) {
  const std::size_t n = p.keep.size();
  const std::vector<std::uint32_t> comp = components(n, contacts, p.keep);
  std::uint32_t ncomp = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (p.keep[i]) {
      ++r.particles;
      ncomp = std::max(ncomp, comp[i] + 1);
      if (p.aLo[i] > 0.0) ++r.touchingLo;
      if (p.aHi[i] > 0.0) ++r.touchingHi;
    }
  std::vector<std::uint8_t> lo(ncomp, 0), hi(ncomp, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (!p.keep[i]) continue;
    if (p.aLo[i] > 0.0) lo[comp[i]] = 1;
    if (p.aHi[i] > 0.0) hi[comp[i]] = 1;
  }
  std::vector<std::uint32_t> unknown(n, kFloating);
  for (std::size_t i = 0; i < n; ++i)
    if (p.keep[i] && lo[comp[i]] && hi[comp[i]])
      unknown[i] = static_cast<std::uint32_t>(r.percolating++);
  for (const Contact& c : contacts)
    if (p.keep[c.i] && p.keep[c.j]) ++r.contacts;
  return unknown;
}

/// K V = b and the electrode conductances of every particle (0 where floating).
struct KirchhoffSystem {
  Eigen::SparseMatrix<double> K;
  Eigen::VectorXd b;
  std::vector<double> gLo, gHi;
};

/// Kirchhoff's current law at every percolating particle with V = 1 at lo and V = 0 at hi:
/// sum_j g_ij (V_i - V_j) + g_i,lo (V_i - 1) + g_i,hi V_i = 0, i.e. K V = b with K the
/// graph Laplacian plus the electrode conductances on the diagonal (symmetric positive
/// definite: every component holds a Dirichlet node), b_i = g_i,lo.
KirchhoffSystem kirchhoffSystem(const System& sys, const ConductivityOptions& o,
                                const std::vector<Contact>& contacts, const TakenParticles& p,
                                const std::vector<std::uint32_t>& unknown,
                                const ConductivityResult& r) {
  const ParticleStore& s = sys.particles();
  const std::size_t n = s.size();
  const SpeciesTable& species = sys.forceField().species();
  auto sigma = [&](std::size_t i) { return species[s.species(i)].conductivity; };
  const double sE = o.electrodeConductivity;
  KirchhoffSystem ks;
  ks.gLo.assign(n, 0.0);
  ks.gHi.assign(n, 0.0);
  using Triplet = Eigen::Triplet<double>;
  std::vector<Triplet> t;
  t.reserve(4 * r.contacts + r.percolating);
  ks.b = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(r.unknowns));
  for (const Contact& c : contacts) {
    if (unknown[c.i] == kFloating || unknown[c.j] == kFloating) continue;
    const double g = holmConductance(c.a, sigma(c.i), sigma(c.j));
    const auto ui = static_cast<Eigen::Index>(unknown[c.i]);
    const auto uj = static_cast<Eigen::Index>(unknown[c.j]);
    t.emplace_back(ui, ui, g);
    t.emplace_back(uj, uj, g);
    t.emplace_back(ui, uj, -g);
    t.emplace_back(uj, ui, -g);
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (unknown[i] == kFloating) continue;
    const auto u = static_cast<Eigen::Index>(unknown[i]);
    if (p.aLo[i] > 0.0) ks.gLo[i] = holmConductance(p.aLo[i], sigma(i), sE);
    if (p.aHi[i] > 0.0) ks.gHi[i] = holmConductance(p.aHi[i], sigma(i), sE);
    t.emplace_back(u, u, ks.gLo[i] + ks.gHi[i]);
    ks.b[u] = ks.gLo[i];
  }
  ks.K.resize(static_cast<Eigen::Index>(r.unknowns), static_cast<Eigen::Index>(r.unknowns));
  ks.K.setFromTriplets(t.begin(), t.end());
  return ks;
}

/// Jacobi-preconditioned CG (Eigen's default preconditioner: the conductances span orders of
/// magnitude with the contact radii). Eigen stops on its recursive residual; the true one is
/// checked and the solve continued from its result until it also meets the tolerance.
Eigen::VectorXd solvePotentials(const KirchhoffSystem& ks, const ConductivityOptions& o,
                                ConductivityResult& r) {
  Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> cg;
  cg.setTolerance(o.cgTolerance);
  cg.compute(ks.K);
  const std::size_t maxIterations =
      o.cgMaxIterations > 0 ? o.cgMaxIterations : 2 * r.unknowns + 100;
  Eigen::VectorXd v = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(r.unknowns));
  r.rhsNorm = ks.b.norm();
  r.residual = 1.0;
  while (r.iterations < maxIterations) {
    cg.setMaxIterations(static_cast<Eigen::Index>(maxIterations - r.iterations));
    v = cg.solveWithGuess(ks.b, v);
    r.iterations += static_cast<std::size_t>(cg.iterations());
    r.residual = (ks.b - ks.K * v).norm() / r.rhsNorm;
    if (r.residual <= o.cgTolerance || cg.iterations() == 0) break;
  }
  r.converged = r.residual <= o.cgTolerance;
  return v;
}

/// The potentials, the electrode currents and what follows from them (docs/analysis.md
/// "Results").
void setCurrents(const KirchhoffSystem& ks, const std::vector<std::uint32_t>& unknown,
                 const Eigen::VectorXd& v, ConductivityResult& r) {
  for (std::size_t i = 0; i < unknown.size(); ++i) {
    if (unknown[i] == kFloating) continue;
    const double V = v[static_cast<Eigen::Index>(unknown[i])];
    r.potential[i] = V;
    r.currentLo += ks.gLo[i] * (1.0 - V);
    r.currentHi += ks.gHi[i] * V;
  }
  r.current = 0.5 * (r.currentLo + r.currentHi);
  r.conductance = r.current; // at V = 1 V
  r.sigmaStar = r.crossSection > 0.0 && r.gap > 0.0 ? r.conductance * r.gap / r.crossSection : 0.0;
  r.currentImbalance = r.current > 0.0 ? std::abs(r.currentLo - r.currentHi) / r.current : 0.0;
}

} // namespace

double holmConductance(double a, double sigmaI, double sigmaJ) {
  // R = 1/(4 a sigma_i) + 1/(4 a sigma_j) (Holm, Electric Contacts, 4th ed., 1967, Sec. 4:
  // the constriction resistance of a circular spot of radius a on a half-space is 1/(4 a sigma)).
  return 4.0 * a / (1.0 / sigmaI + 1.0 / sigmaJ);
}

ConductivityResult computeConductivity(const System& sys, const ConductivityOptions& o) {
  const std::size_t n = sys.particles().size();
  Vec3 e = requestedAxis(sys.forceField().model().walls, o);
  ConductivityResult r;
  TakenParticles taken(n);
  const std::vector<Contact> contacts = touchingPairs(sys);
  if (o.electrodes == ElectrodeLayout::SubstrateToTop)
    takeSubstrateToTop(sys, o, contacts, e, taken, r);
  else
    takeBox(sys, o, e, taken, r);
  r.axis = e;
  r.gap = r.hi - r.lo;

  const std::vector<std::uint32_t> unknown = percolatingUnknowns(contacts, taken, r);
  r.connected = r.percolating > 0;
  r.percolatingFraction =
      r.particles > 0 ? static_cast<double>(r.percolating) / static_cast<double>(r.particles) : 0.0;
  r.potential.assign(n, std::numeric_limits<double>::quiet_NaN());
  r.unknowns = r.percolating;
  if (!r.connected) return r;

  const KirchhoffSystem ks = kirchhoffSystem(sys, o, contacts, taken, unknown, r);
  const Eigen::VectorXd v = solvePotentials(ks, o, r);
  setCurrents(ks, unknown, v, r);
  return r;
}

} // namespace electrodem
