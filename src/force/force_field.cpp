#include "electrodem/force/force_field.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/core/parallel.hpp"
#include "electrodem/core/parallel_exceptions.hpp"
#include "electrodem/force/contact_kernel.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <omp.h>

namespace electrodem {

// ---------------------------------------------------------------- force field

ForceField::ForceField(ForceModel model, SpeciesTable species)
    : model_(std::move(model)), species_(std::move(species)) {
  require(species_.size() > 0, "species table size", species_.size(), "at least one species");
  validate(model_, species_.size());
}

void ForceField::prepare(const ParticleStore& s) {
  const std::size_t n = s.size();
  kp_.resize(n);
  nfMeasure_.resize(n);
  everyIndex_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    // (4.1): per-particle stiffness from the particle's temperature.
    kp_[i] = model_.thermal.stiffness(species_[s.species(i)].kp0, s.temperature(i));
    // (2.15): alpha_ij = abar s_i s_j c_i c_j; store s_i c_i.
    nfMeasure_[i] = model_.nearField.measure(s.radius(i), s.mass(i), s.charge(i)) * s.sign(i);
    everyIndex_[i] = static_cast<std::uint32_t>(i);
  }
  kpWall_.resize(model_.walls.size());
  for (std::size_t w = 0; w < model_.walls.size(); ++w) {
    const Wall& wall = model_.walls[w];
    kpWall_[w] = model_.thermal.stiffness(species_[wall.species].kp0, wall.temperature);
  }
  prepared_ = n;
}

template <class Laws>
inline ContactInput ForceField::pairInput(const ParticleStore& s, std::size_t a, std::size_t b,
                                          double dt, EvalPoint at) const {
  const double ra = s.radius(a), rb = s.radius(b);
  ContactInput in{.vi = s.velocity(a),
                  .wi = s.angularVelocity(a),
                  .vj = s.velocity(b),
                  .wj = s.angularVelocity(b),
                  .kp = 0.5 * (kp_[a] + kp_[b]), // K_p,ij (4.2)
                  .dt = dt,
                  .at = at,
                  .ri = ra,
                  .rj = rb,
                  .wall = false};
  // Each a division: only when a chosen law reads it (ContactLaws).
  if constexpr (Laws::kReadsEffectiveRadius) in.rStar = ra * rb / (ra + rb);
  if constexpr (Laws::kReadsEffectiveMass)
    in.mEff = s.mass(a) * s.mass(b) / (s.mass(a) + s.mass(b));
  return in;
}

ContactInput ForceField::wallInput(const ParticleStore& s, std::size_t i, std::size_t w, double dt,
                                   EvalPoint at) const {
  // §7: the wall is a partner of infinite radius (R* = R_i) and zero velocity.
  return {.vi = s.velocity(i),
          .wi = s.angularVelocity(i),
          .vj = {},
          .wj = {},
          .kp = 0.5 * (kp_[i] + kpWall_[w]),
          .rStar = s.radius(i),
          .dt = dt,
          .at = at,
          .mEff = s.mass(i),
          .ri = s.radius(i),
          .rj = 0.0,
          .wall = true};
}

template <class F>
void ForceField::withContactLaws(const PairHistory& h, F&& f) const {
  visitContactLaws(model_, h.mayHoldBonds(), f);
}

template <class Laws>
inline bool ForceField::pairContact(const Laws& laws, const ParticleStore& s, std::size_t a,
                                    std::size_t b, const Vec3& rb, const ContactHistory* hist,
                                    double dt, EvalPoint at, ContactOutput& c) const {
  // Most list entries are within the skin only: reject them before pairGeometry's square
  // root and division. The margin keeps the decision pairGeometry's (d > R_a + R_b exactly
  // once d^2 exceeds (R_a + R_b)^2 by more than a few roundings).
  const double sumR = s.radius(a) + s.radius(b);
  if (norm2(rb - s.position(a)) > sumR * sumR * (1.0 + 1e-12)) return false;
  const ContactGeometry g = Laws::pairGeometry(s.position(a), s.radius(a), rb, s.radius(b));
  if (!g.touching) return false;
  const PairParams& p = species_.pair(s.species(a), s.species(b));
  c = contactForce(laws, g, p, hist, pairInput<Laws>(s, a, b, dt, at));
  return true;
}

template <class Laws>
bool ForceField::addWalls(std::size_t i, const Laws& laws, const ParticleStore& s,
                          const PairHistory& h, double dt, EvalPoint at, ParticleForce& out) const {
  // §7: walls as partners of infinite radius and zero velocity.
  const bool useHistory = !h.empty();
  bool touched = false;
  for (std::size_t w = 0; w < model_.walls.size(); ++w) {
    const Wall& wall = model_.walls[w];
    // Several contacts at once on a mesh (a V-groove), each with its own history entry; the
    // pair's parameters are looked up only on contact (most particles touch no wall).
    forEachWallContact(s.position(i), s.radius(i), wall, [&](const WallContact& wc) {
      const PairParams& p = species_.pair(s.species(i), wall.species);
      const ContactInput in = wallInput(s, i, w, dt, at);
      const ContactHistory* hist = useHistory ? h.findWall(i, w, wc.feature) : nullptr;
      const ContactOutput c = contactForce(laws, wc.g, p, hist, in);
      out.force += c.force;
      out.moment += c.momentI;
      touched = true;
    });
  }
  return touched;
}

template <class Laws>
void ForceField::addContacts(std::size_t i, const Laws& laws, const ParticleStore& s,
                             const Interactions& lists, const PairHistory& h, double dt,
                             EvalPoint at, ParticleForce& out) const {
  const bool useHistory = !h.empty();
  if (model_.contacts) {
    const NeighborList& list = lists.contacts();
    const auto neighbors = list.neighbors(i);
    const auto images = list.images(i); // empty unless periodic
    // i's history row (its partners above i, increasing) walked beside the list's row.
    const auto partners = h.partners(i);
    const auto entries = h.entries(i);
    std::size_t cursor = 0;
    for (std::size_t k = 0; k < neighbors.size(); ++k) {
      const std::uint32_t j = neighbors[k];
      // Evaluate every pair in canonical order (a < b) and negate for the other side, so the
      // force on j is bitwise the opposite of the force on i. Across a periodic face b is
      // seen at r_b + S_ab from a; j's entry of i holds the negated image, so both sides
      // compute the same S_ab exactly.
      const std::size_t a = i < j ? i : j, b = i < j ? j : i;
      Vec3 rb = s.position(b);
      if (!images.empty()) {
        const Vec3 shift = list.box().shift(images[k]);
        rb = a == i ? rb + shift : rb - shift;
      }
      const ContactHistory* hist = nullptr;
      if (useHistory) {
        if (a == i) {
          while (cursor < partners.size() && partners[cursor] < j) ++cursor;
          if (cursor < partners.size() && partners[cursor] == j) hist = &entries[cursor];
        } else {
          hist = h.findPair(a, b); // in the partner's row
        }
      }
      ContactOutput c;
      if (!pairContact(laws, s, a, b, rb, hist, dt, at, c)) continue;
      if (a == i) {
        out.force += c.force;
        out.moment += c.momentI;
      } else {
        out.force -= c.force;
        out.moment += c.momentJ;
      }
    }
  }
  addWalls(i, laws, s, h, dt, at, out);
}

namespace {

/// The (2.15) magnitude divided by d, from d and inv = 1 / d, for the paper's exponents
/// (beta1 = 1, beta2 = 2) in closed form: ss (abar1 - abar2 / d) / d^2. Without the general
/// law's branches and with one division per pair, the list loop below is straight-line code.
struct PaperExponents {
  double abar1, abar2;
  double operator()(double, double inv, double ss) const {
    return ss * (abar1 - abar2 * inv) * (inv * inv);
  }
#if defined(__SSE2__)
  __m128d operator()(__m128d, __m128d inv, __m128d ss) const {
    const __m128d bracket = _mm_sub_pd(_mm_set1_pd(abar1), _mm_mul_pd(_mm_set1_pd(abar2), inv));
    return _mm_mul_pd(_mm_mul_pd(ss, bracket), _mm_mul_pd(inv, inv));
  }
#endif
};
struct AnyExponents {
  const NearFieldLaw* law;
  double operator()(double d, double inv, double ss) const {
    return law->magnitude(d, ss, 1.0) * inv;
  }
#if defined(__SSE2__)
  __m128d operator()(__m128d d, __m128d inv, __m128d ss) const { // std::pow has no packed form
    double dd[2], ii[2], s2[2];
    _mm_storeu_pd(dd, d);
    _mm_storeu_pd(ii, inv);
    _mm_storeu_pd(s2, ss);
    return _mm_set_pd((*this)(dd[1], ii[1], s2[1]), (*this)(dd[0], ii[0], s2[0]));
  }
#endif
};

/// The pair force (2.15) of the near field divided by d, for one pair or two in SSE2 lanes:
/// the constants of the law and its taper, derived once per particle. The taper is
/// NearFieldLaw::smoothstep of u = (r_c - d) / (taper r_c), as ::switching (the SSE2 lanes
/// spell the same polynomial out). dr = r_j - r_i is exactly -(r_i - r_j) and s_i s_j =
/// s_j s_i, so the force on i from j is bitwise the opposite of the force on j from i.
template <class MagnitudeOverD>
struct NearFieldPair {
  NearFieldPair(const NearFieldLaw& nf, const MagnitudeOverD& m)
      : magnitudeOverD(m), cutoff(nf.cutoff), cutoff2(nf.cutoff * nf.cutoff),
        tapered(nf.taper > 0.0 && !nf.allPairs()), // all pairs: no cut-off to taper
        inner((1.0 - nf.taper) * nf.cutoff),
        invWidth(tapered ? 1.0 / (nf.taper * nf.cutoff) : 0.0) {}

  /// f with the force f dr on i (f > 0 attracts i towards j); false out of range or for
  /// coincident centres (no direction, no force).
  bool scalar(const Vec3& dr, double ss, double& f) const {
    const double d2 = norm2(dr);
    if (d2 >= cutoff2 || d2 == 0.0) return false;
    const double d = std::sqrt(d2), inv = 1.0 / d;
    f = magnitudeOverD(d, inv, ss);
    if (tapered && d > inner) f *= NearFieldLaw::smoothstep((cutoff - d) * invWidth);
    return true;
  }

#if defined(__SSE2__)
  /// Two pairs at a time in SSE2 lanes (baseline x86-64): the square root and the division
  /// dominate, and their packed forms cost about as much as one scalar (BENCHMARKS.md). Lanes
  /// out of range get d^2 = 1 and a zero force. False when both lanes are out of range.
  bool lanes(__m128d dx, __m128d dy, __m128d dz, __m128d ss, __m128d& f) const {
    const __m128d zero = _mm_setzero_pd(), one = _mm_set1_pd(1.0);
    const __m128d d2 =
        _mm_add_pd(_mm_add_pd(_mm_mul_pd(dx, dx), _mm_mul_pd(dy, dy)), _mm_mul_pd(dz, dz));
    const __m128d in = _mm_and_pd(_mm_cmplt_pd(d2, _mm_set1_pd(cutoff2)), _mm_cmpneq_pd(d2, zero));
    if (_mm_movemask_pd(in) == 0) return false;
    const __m128d d = _mm_sqrt_pd(_mm_or_pd(_mm_and_pd(in, d2), _mm_andnot_pd(in, one)));
    const __m128d inv = _mm_div_pd(one, d);
    f = magnitudeOverD(d, inv, ss);
    if (tapered) {
      const __m128d u = _mm_mul_pd(_mm_sub_pd(_mm_set1_pd(cutoff), d), _mm_set1_pd(invWidth));
      const __m128d sw = _mm_mul_pd(_mm_mul_pd(u, u),
                                    _mm_sub_pd(_mm_set1_pd(3.0), _mm_mul_pd(_mm_set1_pd(2.0), u)));
      const __m128d outer = _mm_cmpgt_pd(d, _mm_set1_pd(inner));
      f = _mm_mul_pd(f, _mm_or_pd(_mm_and_pd(outer, sw), _mm_andnot_pd(outer, one)));
    }
    f = _mm_and_pd(in, f);
    return true;
  }
#endif

  MagnitudeOverD magnitudeOverD;
  double cutoff, cutoff2;
  bool tapered;
  double inner, invWidth;
};

/// Sum over a neighbour list of the pair forces (2.15) on the particle at ri of signed
/// measure si, added to acc. No canonical pair order is needed (NearFieldPair).
template <class MagnitudeOverD>
Vec3 nearFieldListSum(const Vec3& ri, double si, std::span<const std::uint32_t> neighbors,
                      std::span<const Vec3> pos, std::span<const double> measure,
                      const NearFieldPair<MagnitudeOverD>& pair, Vec3 acc,
                      std::span<const PeriodicImage> images = {},
                      const PeriodicBox* box = nullptr) {
  std::size_t k = 0;
  const bool periodic = !images.empty(); // then the scalar loop alone, with the shifts
#if defined(__SSE2__)
  // Lane sums are added at the end (a fixed order: the result depends on the list alone).
  const __m128d xi = _mm_set1_pd(ri.x), yi = _mm_set1_pd(ri.y), zi = _mm_set1_pd(ri.z);
  const __m128d vsi = _mm_set1_pd(si);
  __m128d ax = _mm_setzero_pd(), ay = ax, az = ax;
  for (; !periodic && k + 2 <= neighbors.size(); k += 2) {
    const Vec3& p0 = pos[neighbors[k]];
    const Vec3& p1 = pos[neighbors[k + 1]];
    const __m128d dx = _mm_sub_pd(_mm_set_pd(p1.x, p0.x), xi);
    const __m128d dy = _mm_sub_pd(_mm_set_pd(p1.y, p0.y), yi);
    const __m128d dz = _mm_sub_pd(_mm_set_pd(p1.z, p0.z), zi);
    const __m128d ss =
        _mm_mul_pd(vsi, _mm_set_pd(measure[neighbors[k + 1]], measure[neighbors[k]]));
    __m128d f;
    if (!pair.lanes(dx, dy, dz, ss, f)) continue;
    ax = _mm_add_pd(ax, _mm_mul_pd(f, dx));
    ay = _mm_add_pd(ay, _mm_mul_pd(f, dy));
    az = _mm_add_pd(az, _mm_mul_pd(f, dz));
  }
  double lx[2], ly[2], lz[2];
  _mm_storeu_pd(lx, ax);
  _mm_storeu_pd(ly, ay);
  _mm_storeu_pd(lz, az);
  if (!periodic) acc += Vec3{lx[0] + lx[1], ly[0] + ly[1], lz[0] + lz[1]};
#endif
  for (; k < neighbors.size(); ++k) {
    const std::uint32_t j = neighbors[k];
    // Across a face dr = (r_j - r_i) + shift: still exactly minus j's view of i.
    const Vec3 dr = periodic ? (pos[j] - ri) + box->shift(images[k]) : pos[j] - ri;
    double f;
    if (pair.scalar(dr, si * measure[j], f)) acc += f * dr;
  }
  return acc;
}

/// The half list's first phase for particle i: at each entry k of i whose partner j is above
/// i, the force on i from j (zero out of range); the other entries are not written. The
/// pairs above i are taken two at a time into SSE2 lanes in list order, whatever the order.
template <class MagnitudeOverD>
void nearFieldHalfRow(std::size_t i, std::span<const std::uint32_t> neighbors,
                      std::span<const Vec3> pos, std::span<const double> measure,
                      const NearFieldPair<MagnitudeOverD>& pair, std::span<Vec3> out) {
  const Vec3& ri = pos[i];
  const double si = measure[i];
  std::size_t k = 0;
#if defined(__SSE2__)
  const __m128d xi = _mm_set1_pd(ri.x), yi = _mm_set1_pd(ri.y), zi = _mm_set1_pd(ri.z);
  const __m128d vsi = _mm_set1_pd(si);
  std::size_t next = 0; // the first entry not yet looked at
  for (;;) {
    std::size_t k0 = next;
    while (k0 < neighbors.size() && neighbors[k0] <= i) ++k0;
    std::size_t k1 = k0 + 1;
    while (k1 < neighbors.size() && neighbors[k1] <= i) ++k1;
    if (k1 >= neighbors.size()) {
      k = k0; // at most one pair left: the scalar loop below
      break;
    }
    next = k1 + 1;
    const Vec3& p0 = pos[neighbors[k0]];
    const Vec3& p1 = pos[neighbors[k1]];
    const __m128d dx = _mm_sub_pd(_mm_set_pd(p1.x, p0.x), xi);
    const __m128d dy = _mm_sub_pd(_mm_set_pd(p1.y, p0.y), yi);
    const __m128d dz = _mm_sub_pd(_mm_set_pd(p1.z, p0.z), zi);
    const __m128d ss = _mm_mul_pd(vsi, _mm_set_pd(measure[neighbors[k1]], measure[neighbors[k0]]));
    __m128d f;
    if (!pair.lanes(dx, dy, dz, ss, f)) f = _mm_setzero_pd();
    const __m128d fx = _mm_mul_pd(f, dx), fy = _mm_mul_pd(f, dy), fz = _mm_mul_pd(f, dz);
    double lx[2], ly[2], lz[2];
    _mm_storeu_pd(lx, fx);
    _mm_storeu_pd(ly, fy);
    _mm_storeu_pd(lz, fz);
    out[k0] = {lx[0], ly[0], lz[0]};
    out[k1] = {lx[1], ly[1], lz[1]};
  }
#endif
  for (; k < neighbors.size(); ++k) {
    const std::uint32_t j = neighbors[k];
    if (j <= i) continue;
    const Vec3 dr = pos[j] - ri;
    double f;
    out[k] = pair.scalar(dr, si * measure[j], f) ? f * dr : Vec3{};
  }
}

} // namespace

void ForceField::addNearField(std::size_t i, std::span<const Vec3> pos, const Interactions& lists,
                              ParticleForce& out) const {
  const NearFieldLaw& nf = model_.nearField;
  // The pair sum over a set of partners (j == i among them adds nothing: zero distance).
  auto sumOver = [&](std::span<const std::uint32_t> partners,
                     std::span<const PeriodicImage> images = {}) {
    const PeriodicBox* box = &lists.nearField().box();
    if (nf.beta1 == 1.0 && nf.beta2 == 2.0)
      out.force = nearFieldListSum(pos[i], nfMeasure_[i], partners, pos, nfMeasure_,
                                   NearFieldPair(nf, PaperExponents{nf.abar1, nf.abar2}), out.force,
                                   images, box);
    else
      out.force = nearFieldListSum(pos[i], nfMeasure_[i], partners, pos, nfMeasure_,
                                   NearFieldPair(nf, AnyExponents{&nf}), out.force, images, box);
  };
  if (const MultipoleTree* tree = lists.nearFieldTree()) {
    // Leaves near i are summed pair by pair; a distant group acts through its moments.
    const Vec3& ri = pos[i];
    tree->visit(i, ri, sumOver, [&](const MultipoleTree::Node& node) {
      const Vec3 x = node.centre - ri;
      if (norm2(x) == 0.0) return;
      out.force += nf.groupForce(x, nfMeasure_[i], node.measure, node.dipole, node.quad);
    });
  } else if (lists.nearFieldAllPairs()) { // every other particle: the indices below i, above i
    const std::span<const std::uint32_t> every(everyIndex_);
    sumOver(every.first(i));
    sumOver(every.subspan(i + 1));
  } else {
    sumOver(lists.nearField().neighbors(i), lists.nearField().images(i));
  }
}

void ForceField::updateCoulombTree(const ParticleStore& s, const PeriodicBox& box) {
  const CoulombLaw& law = model_.coulomb;
  if (!law.enabled || law.sum == CoulombSum::Direct) return;
  const std::size_t n = s.size();
  coulombParticle_.clear();
  coulombSlot_.assign(n, -1);
  for (std::size_t i = 0; i < n; ++i)
    if (s.charge(i) != 0.0) {
      coulombSlot_[i] = static_cast<std::int64_t>(coulombParticle_.size());
      coulombParticle_.push_back(static_cast<std::uint32_t>(i));
    }
  const std::size_t m = coulombParticle_.size(), images = law.groundedPlane ? m : 0;
  coulombSources_.resize(m + images);
  coulombCharges_.resize(m + images);
  for (std::size_t t = 0; t < m; ++t) {
    const std::size_t i = coulombParticle_[t];
    coulombSources_[t] = s.position(i);
    coulombCharges_[t] = s.charge(i);
    if (images > 0) {
      coulombSources_[m + t] = law.image(s.position(i));
      coulombCharges_[m + t] = -s.charge(i);
    }
  }
  if (law.sum == CoulombSum::EwaldSlab) {
    ewald_.prepare(box, coulombSources_, coulombCharges_, law.ewaldAccuracy, law.slabFactor);
    return;
  }
  if (coulombTree_.theta() != law.theta || coulombTree_.opening() != MultipoleTree::Opening::Reach)
    coulombTree_ = MultipoleTree(law.theta, 8, MultipoleTree::Opening::Reach);
  coulombTree_.build(coulombSources_, coulombCharges_);
}

Vec3 ForceField::coulombForce(std::size_t i, const ParticleStore& s) const {
  const CoulombLaw& law = model_.coulomb;
  if (law.sum == CoulombSum::Direct) return law.force(i, s.positions(), s.charges());
  const double qi = s.charge(i);
  if (qi == 0.0) return {};
  require(coulombSlot_.size() == s.size() && coulombSlot_[i] >= 0, "Coulomb tree slot of particle",
          i, "a tree built at the current particles (ForceField::updateCoulombTree)");
  const Vec3& ri = s.position(i);
  if (law.sum == CoulombSum::EwaldSlab) return (law.k() * qi) * ewald_.field(ri, coulombSlot_[i]);
  const std::size_t m = coulombParticle_.size();
  // Leaves are summed pair by pair at the latest positions (an image at the latest mirror
  // point); a source at r_i itself (i) adds nothing.
  Vec3 near, far;
  const auto leaf = [&](std::span<const std::uint32_t> sources) {
    for (const std::uint32_t t : sources) {
      const Vec3 rj =
          t < m ? s.position(coulombParticle_[t]) : law.image(s.position(coulombParticle_[t - m]));
      const Vec3 d = ri - rj;
      const double d2 = dot(d, d);
      if (d2 > 0.0) near += (coulombCharges_[t] / (d2 * std::sqrt(d2))) * d;
    }
  };
  coulombTree_.visit(
      static_cast<std::size_t>(coulombSlot_[i]), ri, leaf, [&](const MultipoleTree::Node& node) {
        far += law.groupForce(node.centre - ri, qi, node.measure, node.dipole, node.quad);
      });
  return (law.k() * qi) * near + far;
}

double ForceField::coulombErrorBound(std::size_t i, const ParticleStore& s) const {
  const CoulombLaw& law = model_.coulomb;
  if (!law.enabled || law.sum != CoulombSum::Tree || s.charge(i) == 0.0) return 0.0;
  require(coulombSlot_.size() == s.size() && coulombSlot_[i] >= 0, "Coulomb tree slot of particle",
          i, "a tree built at the current particles (ForceField::updateCoulombTree)");
  const Vec3& ri = s.position(i);
  double bound = 0.0;
  coulombTree_.visit(
      static_cast<std::size_t>(coulombSlot_[i]), ri, [](std::span<const std::uint32_t>) {},
      [&](const MultipoleTree::Node& node) {
        bound +=
            law.groupErrorBound(norm(node.centre - ri), s.charge(i), node.absMeasure, node.reach);
      });
  return bound;
}

Vec3 ForceField::dielectrophoreticForce(std::size_t i, const ParticleStore& s) const {
  const LorentzLaw& law = model_.lorentz;
  const Vec3& r = s.position(i);
  if (!law.electricMap || !law.electricRegion.contains(r)) return {};
  const FieldMap::Gradient g = law.electricMap->gradientAt(r);
  return model_.dielectrophoresis.force(s.radius(i), species_[s.species(i)].relativePermittivity,
                                        law.electric + g.value, g.ddx, g.ddy, g.ddz);
}

Vec3 ForceField::bodyForce(std::size_t i, const ParticleStore& s) const {
  const Vec3& r = s.position(i);
  const Vec3& v = s.velocity(i);
  Vec3 f = model_.gravity.force(s.mass(i));
  f += model_.lorentz.force(s.charge(i), r, v); // (2.14), external part
  if (model_.coulomb.enabled) f += coulombForce(i, s);
  if (model_.dielectrophoresis.enabled) f += dielectrophoreticForce(i, s);
  f += model_.drag.force(s.radius(i), v); // (2.16)
  return f;
}

ParticleForce ForceField::forceOn(std::size_t i, const ParticleStore& s, const Interactions& lists,
                                  const PairHistory& h, double dt, EvalPoint at,
                                  std::span<const Vec3> nearFieldPositions) const {
  ParticleForce out;
  out.force = bodyForce(i, s);
  withContactLaws(h, [&](const auto& laws) { addContacts(i, laws, s, lists, h, dt, at, out); });
  if (model_.nearField.enabled)
    addNearField(i, nearFieldPositions.empty() ? s.positions() : nearFieldPositions, lists, out);
  return out;
}

void ForceField::nearFieldHalfPairs(std::size_t i, std::span<const Vec3> pos,
                                    const NeighborList& list) {
  const NearFieldLaw& nf = model_.nearField;
  const std::span<Vec3> out(nearPairs_.data() + list.entryBegin(i), list.neighbors(i).size());
  if (nf.beta1 == 1.0 && nf.beta2 == 2.0)
    nearFieldHalfRow(i, list.neighbors(i), pos, nfMeasure_,
                     NearFieldPair(nf, PaperExponents{nf.abar1, nf.abar2}), out);
  else
    nearFieldHalfRow(i, list.neighbors(i), pos, nfMeasure_, NearFieldPair(nf, AnyExponents{&nf}),
                     out);
}

template <class Laws>
void ForceField::forcesOnAllWith(const Laws& laws, const ParticleStore& s,
                                 const Interactions& lists, const PairHistory& h, double dt,
                                 EvalPoint at, std::vector<Vec3>& force, std::vector<Vec3>& moment,
                                 std::span<const std::uint8_t> active) {
  const bool everyone = active.empty();
  const std::size_t n = s.size();
  const bool halfContacts = model_.contacts && model_.contactPairs == PairEvaluation::Half;
  // (The half near-field rows have no periodic images: a periodic list sums in full.)
  const bool halfNear = model_.nearField.enabled && lists.usesNearFieldList() &&
                        !lists.nearField().periodic() &&
                        model_.nearFieldPairs == PairEvaluation::Half;
  const NeighborList& cl = lists.contacts();
  const NeighborList& nl = lists.nearField();
  // The per-entry buffers and mirrors change size only with a list build.
  if (halfContacts) {
    if (!contactMirror_.current(cl, n)) {
      contactMirror_.build(cl, n);
      // The pair results are kept for the upper entries only (partner above the row's
      // particle: half the list). A row is sorted, its lower entries first, so upper entry e
      // of row i is pair result e - lowerThrough[i], the lower entries of rows 0 ... i.
      contactLowerThrough_.resize(n);
      std::uint32_t lower = 0;
      for (std::size_t i = 0; i < n; ++i) {
        const auto row = cl.neighbors(i);
        lower += static_cast<std::uint32_t>(
            std::lower_bound(row.begin(), row.end(), static_cast<std::uint32_t>(i)) - row.begin());
        contactLowerThrough_[i] = lower;
      }
      const std::size_t half = cl.entryBegin(n) - (n > 0 ? lower : 0);
      contactPairs_.resize(half);
      contactTouching_.resize(half);
    }
    wallTouching_.resize(n);
  }
  if (halfNear) {
    nearPairs_.resize(nl.entryCount());
    if (!nearMirror_.current(nl, n)) nearMirror_.build(nl, n);
  }
  const bool useHistory = !h.empty();
  const std::span<const Vec3> pos = s.positions();
  pairResultsKey_ = {cl.stats().stamp, h.version(), dt, halfContacts && at == EvalPoint::Trial};
  // Each thread takes one block of particles in both phases, split where the work (the
  // lists' entries plus a constant per particle) reaches its share: after an impact the
  // contacts gather in part of the index range (equal halves gave 2 threads 1.2x), and the
  // same block in both phases and every step keeps each thread's entries in its own cache
  // (dynamic chunks cost a settled bed 19%).
  auto work = [&](std::size_t i) {
    return static_cast<double>((halfContacts ? cl.entryBegin(i) : 0) +
                               (halfNear ? nl.entryBegin(i) : 0)) +
           2.0 * static_cast<double>(i);
  };
  // Every entry is written by the one particle that owns it and read after the barrier
  // between the phases; each particle's sum runs in a fixed order over its own lists, so the
  // result does not depend on the thread count.
#pragma omp parallel if (worthThreads(n))
  {
    const int t = omp_get_thread_num(), threads = omp_get_num_threads();
    const std::size_t first = blockStart(n, t, threads, work),
                      last = blockStart(n, t + 1, threads, work);
    // Phase 1: each pair once, at the entry of its lower particle (a = i < b = j).
    for (std::size_t i = first; i < last; ++i) {
      if (halfContacts) {
        const auto neighbors = cl.neighbors(i);
        // i's history row, a sorted subsequence of the row's upper entries: walked beside it.
        const auto partners = h.partners(i);
        const auto entries = h.entries(i);
        std::size_t cursor = 0;
        // Indexed by the row's entry k: only its upper entries (j > i) are written.
        const std::size_t first = cl.entryBegin(i) - contactLowerThrough_[i];
        PairResult* row = contactPairs_.data() + first;
        std::uint8_t* touch = contactTouching_.data() + first;
        const bool wanted = everyone || active[i]; // then every pair of the row is
        for (std::size_t k = 0; k < neighbors.size(); ++k) {
          const std::uint32_t j = neighbors[k];
          if (j <= i) continue;
          if (!wanted && !active[j]) { // a pair nobody asked for
            touch[k] = 0;
            continue;
          }
          const ContactHistory* hist = nullptr;
          if (useHistory) {
            while (cursor < partners.size() && partners[cursor] < j) ++cursor;
            if (cursor < partners.size() && partners[cursor] == j) hist = &entries[cursor];
          }
          ContactOutput c;
          const Vec3 rj =
              cl.periodic() ? s.position(j) + cl.partnerShift(cl.entryBegin(i) + k) : s.position(j);
          touch[k] = pairContact(laws, s, i, j, rj, hist, dt, at, c);
          if (touch[k]) {
            row[k].force = c.force;
            row[k].momentI = c.momentI;
            row[k].momentJ = c.momentJ;
            row[k].spring = c.spring;
          }
        }
      }
      if (halfNear) nearFieldHalfPairs(i, pos, nl);
    }
#pragma omp barrier
    // Phase 2: every particle's sum in forceOn's order, the pairs read from their entries.
    for (std::size_t i = first; i < last; ++i) {
      if (!everyone && !active[i]) {
        force[i] = moment[i] = Vec3{};
        if (halfContacts) wallTouching_[i] = 0;
        continue;
      }
      ParticleForce out;
      out.force = bodyForce(i, s);
      if (halfContacts) {
        const auto neighbors = cl.neighbors(i);
        const auto mirror = contactMirror_.of(cl, i);
        // The touching flags are bytes apart, so the entries in skin range only cost a byte.
        const std::size_t begin = cl.entryBegin(i) - contactLowerThrough_[i];
        for (std::size_t k = 0; k < neighbors.size(); ++k) {
          if (neighbors[k] > i) {
            if (!contactTouching_[begin + k]) continue;
            const PairResult& c = contactPairs_[begin + k];
            out.force += c.force;
            out.moment += c.momentI;
          } else {
            // The mirror is an upper entry of the partner's row.
            const std::size_t m = mirror[k] - contactLowerThrough_[neighbors[k]];
            if (!contactTouching_[m]) continue;
            const PairResult& c = contactPairs_[m];
            out.force -= c.force;
            out.moment += c.momentJ;
          }
        }
        wallTouching_[i] = addWalls(i, laws, s, h, dt, at, out) ? 1 : 0;
      } else {
        addContacts(i, laws, s, lists, h, dt, at, out);
      }
      if (halfNear) {
        const auto neighbors = nl.neighbors(i);
        const auto mirror = nearMirror_.of(nl, i);
        const Vec3* row = nearPairs_.data() + nl.entryBegin(i);
        for (std::size_t k = 0; k < neighbors.size(); ++k) {
          if (neighbors[k] > i)
            out.force += row[k];
          else
            out.force -= nearPairs_[mirror[k]];
        }
      } else if (model_.nearField.enabled) {
        addNearField(i, pos, lists, out);
      }
      force[i] = out.force;
      moment[i] = out.moment;
    }
  }
}

void ForceField::forcesOnAll(const ParticleStore& s, const Interactions& lists,
                             const PairHistory& history, double dt, EvalPoint at,
                             std::vector<Vec3>& force, std::vector<Vec3>& moment,
                             std::span<const std::uint8_t> active) {
  require(active.empty() || active.size() == s.size(), "active particle flags", active.size(),
          "none or one per particle");
  force.resize(s.size());
  moment.resize(s.size());
  withContactLaws(history, [&](const auto& laws) {
    forcesOnAllWith(laws, s, lists, history, dt, at, force, moment, active);
  });
}

template <class Laws>
void ForceField::commitWith(const Laws& laws, const ParticleStore& s, const Interactions& lists,
                            PairHistory& history, double dt, bool afterForces) const {
  const bool springs = Laws::kNeedsHistory;
  const bool bonds = model_.bond.enabled;
  if (!springs && !bonds) return;
  const std::size_t n = s.size();
  const NeighborList& list = lists.contacts();
  // The last half-list evaluation was of this very state (the caller says nothing moved;
  // the list, the history and dt say it was this build, these springs and this step): its
  // pair results hold the springs the evaluation below would compute again.
  const PairResultsKey& key = pairResultsKey_;
  const bool reuse =
      afterForces && springs && !bonds && key.valid && key.listStamp == list.stats().stamp &&
      key.historyVersion == history.version() && key.dt == dt && contactMirror_.current(list, n);
  const bool reuseWalls = reuse && wallTouching_.size() == n;
  const PeriodicBox& box = list.box();
  // Forget the wall contacts that have separated (a bond breaks when delta <= 0, §4).
  history.eraseWallsIf([&](std::uint64_t key, const ContactHistory&) {
    const auto i = static_cast<std::size_t>(key >> 32);
    const std::size_t w = PairHistory::wallOfKey(key);
    if (i >= n || w >= model_.walls.size()) return true;
    const std::uint32_t feature = PairHistory::featureOfKey(key);
    bool touching = false; // the entry's own feature still touches
    forEachWallContact(s.position(i), s.radius(i), model_.walls[w],
                       [&](const WallContact& c) { touching = touching || c.feature == feature; });
    return !touching;
  });
  // The new pair rows are written row by row from the old rows and the list's upper entries,
  // walked together (both sorted by partner): a touching pair gets its new entry (a bond made
  // or kept when eps > eps_crit, the spring advanced, §12.4), a separated one none, and an
  // entry the list does not hold (a list that is not this state's) is kept unchanged while its
  // pair touches. Threads write their rows into their own buffers, copied into place after;
  // each entry depends on its contact alone, so the result does not depend on the thread
  // count.
  // A touching contact's entry after this step (§12.4): a bond made (eps > eps_crit) or kept,
  // the spring advanced from the entry before; none when it needs no entry (no springs, no
  // bond), and an entry it had then stays as it was.
  auto advanced = [&](const ContactHistory* existing, const ContactGeometry& g,
                      const PairParams& pp, auto input) -> std::optional<ContactHistory> {
    const bool bondNow = model_.bond.activates(g.eps) || (existing && existing->bonded);
    if (!springs && !bondNow) return std::nullopt;
    ContactHistory slot = existing ? *existing : ContactHistory{};
    slot.bonded = bondNow;
    if (springs) slot.spring = contactForce(laws, g, pp, &slot, input()).spring;
    return slot;
  };
  const int threads = omp_get_max_threads();
  commitBuffers_.resize(static_cast<std::size_t>(threads));
  commitRowBuffers_.resize(static_cast<std::size_t>(threads));
  commitFirstRow_.assign(static_cast<std::size_t>(threads), n);
  PairRows& rows = commitRows_;
  rows.offsets.assign(n + 1, 0);
  std::uint8_t anyBonded = 0;
  const auto count = static_cast<std::ptrdiff_t>(n);
  ParallelExceptions guard; // a failed allocation in a thread is rethrown below
#pragma omp parallel num_threads(threads) if (worthThreads(n)) reduction(| : anyBonded)
  {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    std::vector<HistoryUpdate>& out = commitBuffers_[t];
    RowBuffer& mine = commitRowBuffers_[t];
    out.clear();
    mine.partners.clear();
    mine.entries.clear();
#pragma omp for schedule(static)
    for (std::ptrdiff_t ai = 0; ai < count; ++ai) {
      const auto a = static_cast<std::size_t>(ai);
      guard.run([&] {
        if (commitFirstRow_[t] == n) commitFirstRow_[t] = a; // static: one chunk per thread
        const std::size_t before = mine.partners.size();
        auto emit = [&](std::uint32_t b, const ContactHistory& h) {
          mine.partners.push_back(b);
          mine.entries.push_back(h);
          anyBonded |= h.bonded ? 1 : 0;
        };
        const auto oldPartners = history.partners(a);
        const auto oldEntries = history.entries(a);
        std::size_t p = 0;
        auto keepIfTouching = [&](std::size_t q) {
          const std::uint32_t b = oldPartners[q];
          if (b >= n) return;
          Vec3 rb = s.position(b);
          if (box.any()) rb += box.shift(box.nearest(s.position(a), rb)); // minimum image
          if (pairGeometryOf<false, false>(s.position(a), s.radius(a), rb, s.radius(b)).touching)
            emit(b, oldEntries[q]);
        };
        if (model_.contacts) {
          const auto partners = list.neighbors(a);
          for (std::size_t k = 0; k < partners.size(); ++k) {
            const std::uint32_t b = partners[k];
            if (b <= a) continue;
            for (; p < oldPartners.size() && oldPartners[p] < b; ++p) keepIfTouching(p);
            const ContactHistory* existing = nullptr;
            if (p < oldPartners.size() && oldPartners[p] == b) existing = &oldEntries[p++];
            if (reuse) {
              const std::size_t e = list.entryBegin(a) + k - contactLowerThrough_[a];
              if (!contactTouching_[e]) continue;
              ContactHistory slot = existing ? *existing : ContactHistory{};
              slot.spring = contactPairs_[e].spring;
              emit(b, slot);
              continue;
            }
            const ContactGeometry g = Laws::pairGeometry(
                s.position(a), s.radius(a),
                s.position(b) + list.partnerShift(list.entryBegin(a) + k), s.radius(b));
            if (!g.touching) continue;
            const auto next = advanced(existing, g, species_.pair(s.species(a), s.species(b)), [&] {
              return pairInput<Laws>(s, a, b, dt, EvalPoint::Trial);
            });
            if (next)
              emit(b, *next);
            else if (existing)
              emit(b, *existing);
          }
        }
        for (; p < oldPartners.size(); ++p) keepIfTouching(p);
        rows.offsets[a + 1] = static_cast<std::uint32_t>(mine.partners.size() - before);
        // The evaluation reused above found no wall contact of a at this very state.
        if (reuseWalls && !wallTouching_[a]) return;
        for (std::size_t w = 0; w < model_.walls.size(); ++w) {
          const Wall& wall = model_.walls[w];
          const PairParams& pp = species_.pair(s.species(a), wall.species);
          forEachWallContact(s.position(a), s.radius(a), wall, [&](const WallContact& wc) {
            const auto next = advanced(history.findWall(a, w, wc.feature), wc.g, pp,
                                       [&] { return wallInput(s, a, w, dt, EvalPoint::Trial); });
            if (next)
              out.push_back({.key = PairHistory::wallKey(a, w, wc.feature), .entry = *next});
          });
        }
      });
    }
    // The rows' offsets, then every thread's rows copied to where its first row starts.
#pragma omp single
    guard.run([&] {
      for (std::size_t r = 0; r < n; ++r) rows.offsets[r + 1] += rows.offsets[r];
      rows.partners.resize(rows.offsets[n]);
      rows.entries.resize(rows.offsets[n]);
    });
    if (!guard.failed() && !mine.partners.empty()) {
      const std::size_t at = rows.offsets[commitFirstRow_[t]];
      std::copy(mine.partners.begin(), mine.partners.end(), rows.partners.begin() + at);
      std::copy(mine.entries.begin(), mine.entries.end(), rows.entries.begin() + at);
    }
  }
  guard.rethrow();
  history.swapPairs(rows, anyBonded != 0);
  for (const auto& buf : commitBuffers_)
    for (const HistoryUpdate& u : buf) history.store(true, u.key, u.entry);
}

void ForceField::bondInitialOverlaps(const ParticleStore& s, const Interactions& lists,
                                     PairHistory& history) const {
  if (!model_.bond.enabled) return;
  ContactHistory bonded;
  bonded.bonded = true;
  std::vector<std::pair<std::uint64_t, ContactHistory>> pairs; // in key order
  for (std::size_t a = 0; a < s.size(); ++a) {
    if (model_.contacts)
      for (std::size_t k = 0; k < lists.contacts().neighbors(a).size(); ++k) {
        const std::uint32_t b = lists.contacts().neighbors(a)[k];
        if (b <= a) continue;
        const Vec3 rb =
            s.position(b) + lists.contacts().partnerShift(lists.contacts().entryBegin(a) + k);
        const ContactGeometry g =
            pairGeometryOf<false, false>(s.position(a), s.radius(a), rb, s.radius(b)); // eps only
        if (g.touching && model_.bond.activates(g.eps))
          pairs.emplace_back(PairHistory::pairKey(a, b), bonded);
      }
    for (std::size_t w = 0; w < model_.walls.size(); ++w) {
      forEachWallContact(s.position(a), s.radius(a), model_.walls[w], [&](const WallContact& wc) {
        if (model_.bond.activates(wc.g.eps))
          history.store(true, PairHistory::wallKey(a, w, wc.feature), bonded);
      });
    }
  }
  history.storePairs(pairs);
}

void ForceField::commitHistory(const ParticleStore& s, const Interactions& lists,
                               PairHistory& history, double dt, bool afterForces) const {
  // The springs alone: no rolling law (a moment only) and no bond forces (they do not enter
  // the spring), whatever the model; the dissipation enters only a spring that reads the
  // normal damping (Mindlin), so the others are compiled for one mode. Fewer kernels, the
  // same springs.
  const ContactLawsOf<NormalLaw, FrictionLaw, DissipationLaw, NoRolling, BondLaw> springLaws{
      .normal = model_.normal,
      .friction = model_.friction,
      .dissipation = model_.dissipation,
      .rolling = {},
      .bond = model_.bond};
  visitContactLaws(springLaws, std::false_type{}, [&](const auto& laws) {
    using Laws = std::decay_t<decltype(laws)>;
    if constexpr (Laws::kNormalDamping || Laws::kDissipation == DissipationMode::None)
      commitWith(laws, s, lists, history, dt, afterForces);
    else
      commitWith(contactLawsOf(laws.normal, laws.friction,
                               FixedDissipation<DissipationMode::None>{}, laws.rolling, laws.bond),
                 s, lists, history, dt, afterForces);
  });
}

} // namespace electrodem
