#include "electrodem/sim/diagnose.hpp"

#include "electrodem/integrate/step_controller.hpp"
#include "electrodem/system/system.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <unordered_map>
#include <utility>

namespace electrodem {

namespace {

/// Six significant digits: a report is read, not parsed (final.csv has the exact values).
std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string vec(const Vec3& v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.6g, %.6g, %.6g)", v.x, v.y, v.z);
  return buf;
}

std::string percent(double fraction) {
  const double p = 100.0 * fraction;
  char buf[32];
  std::snprintf(buf, sizeof buf, p >= 10.0 ? "%.0f%%" : "%.2g%%", p);
  return buf;
}

// Messages name particles by their persistent ids (ParticleStore::id), the Diagnosis fields
// hold indices.
std::string describe(const Overlap& o, const ParticleStore& s) {
  if (o.isWall())
    return detail::concat("particle ", s.id(o.i), " penetrates wall ", o.wall, " by ",
                          percent(o.fraction), " of its radius");
  return detail::concat("particles ", s.id(o.i), " and ", s.id(o.j), " overlap by ",
                        percent(o.fraction), " of the smaller radius");
}

/// Keeps the k deepest overlaps, deepest first.
void keepDeepest(std::vector<Overlap>& top, const Overlap& o, std::size_t k = 3) {
  if (top.size() == k && o.fraction <= top.back().fraction) return;
  const auto at = std::find_if(top.begin(), top.end(),
                               [&](const Overlap& t) { return o.fraction > t.fraction; });
  top.insert(at, o);
  if (top.size() > k) top.pop_back();
}

struct CellKey {
  std::int64_t x, y, z;
  bool operator==(const CellKey&) const = default;
};
struct CellHash {
  std::size_t operator()(const CellKey& c) const {
    std::uint64_t h = 1469598103934665603ull;
    for (const std::int64_t v : {c.x, c.y, c.z})
      h = (h ^ static_cast<std::uint64_t>(v)) * 1099511628211ull;
    return static_cast<std::size_t>(h);
  }
};

void keepSoonest(std::optional<Approach>& best, const Approach& a) {
  if (std::isfinite(a.timeToContact) && (!best || a.timeToContact < best->timeToContact)) best = a;
}

/// Closing pair: gap > 0 between surfaces, closing speed -(dv . n) > 0 along the centre line.
void approach(std::optional<Approach>& best, std::size_t i, std::size_t j, double gap,
              double closing) {
  if (gap > 0.0 && closing > 0.0) keepSoonest(best, {i, j, 0, gap / closing, closing});
}

std::string describe(const Approach& a, const ParticleStore& s) {
  const std::string who = a.isWall() ? detail::concat("particle ", s.id(a.i), " and wall ", a.wall)
                                     : detail::concat("particles ", s.id(a.i), " and ", s.id(a.j));
  return who + " would touch in " + num(a.timeToContact) + " s, closing at " + num(a.closingSpeed) +
         " m/s";
}

/// Calls f(i, j, dr, d) (i < j, dr = r_j - r_i, d = |dr|) for every pair of particles in
/// neighbouring cells of side 2 R_max (so for every touching pair, and more): O(N), and
/// independent of the interaction lists, which a failed step may have left built at trial
/// positions.
template <class F>
void forEachClosePair(const ParticleStore& s, F&& f) {
  const std::size_t n = s.size();
  double rmax = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    if (std::isfinite(s.radius(i))) rmax = std::max(rmax, s.radius(i));
  if (!(rmax > 0.0)) return;
  const double h = 2.0 * rmax;
  constexpr double kFar = 1e15; // cell indices beyond this do not fit an int64 comfortably
  std::unordered_map<CellKey, std::vector<std::size_t>, CellHash> cells;
  std::vector<std::optional<CellKey>> keyOf(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 c = s.position(i) / h;
    if (!isFinite(c) || std::abs(c.x) > kFar || std::abs(c.y) > kFar || std::abs(c.z) > kFar)
      continue;
    const CellKey k{static_cast<std::int64_t>(std::floor(c.x)),
                    static_cast<std::int64_t>(std::floor(c.y)),
                    static_cast<std::int64_t>(std::floor(c.z))};
    keyOf[i] = k;
    cells[k].push_back(i);
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!keyOf[i]) continue;
    const CellKey k = *keyOf[i];
    for (std::int64_t dx = -1; dx <= 1; ++dx)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          const auto it = cells.find({k.x + dx, k.y + dy, k.z + dz});
          if (it == cells.end()) continue;
          for (const std::size_t j : it->second) {
            if (j <= i) continue;
            const Vec3 dr = s.position(j) - s.position(i);
            f(i, j, dr, norm(dr));
          }
        }
  }
}

/// Particle-particle overlaps and the next contact to form, from the close pairs.
void particleOverlaps(const ParticleStore& s, std::vector<Overlap>& top,
                      std::optional<Approach>& next) {
  forEachClosePair(s, [&](std::size_t i, std::size_t j, const Vec3& dr, double d) {
    const double overlap = s.radius(i) + s.radius(j) - d;
    if (overlap > 0.0)
      keepDeepest(top, {i, j, 0, overlap / std::min(s.radius(i), s.radius(j))});
    else if (d > 0.0)
      approach(next, i, j, -overlap, -dot(s.velocity(j) - s.velocity(i), dr) / d);
  });
}

/// |v| without overflow or underflow in the squares (|(1e300, 0, 0)| is 1e300, not inf).
double safeNorm(const Vec3& v) {
  const double big = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
  if (!(big > 0.0) || !std::isfinite(big)) return big; // 0, inf or NaN
  return big * norm(Vec3{v.x / big, v.y / big, v.z / big});
}

/// The largest |E| a particle can meet where the electric field acts: the uniform part plus
/// the largest value of the map (a bound: both at their largest at one point).
double strongestElectricField(const LorentzLaw& l) {
  double e = safeNorm(l.electric);
  if (l.electricMap) {
    double m = 0.0;
    for (const Vec3& v : l.electricMap->values) m = std::max(m, safeNorm(v));
    e += m;
  }
  return e;
}

/// The body force or field that gives a particle the most acceleration beyond what a step
/// of `step` can carry (a step^2 > the smallest radius), non-finite ones first; none when
/// every one is within it. Particles whose state is already non-finite are left out (the
/// findings name them).
///
/// The forces that depend on the speed (gas drag, q v x B) are named only when no force
/// independent of it is excessive: an absurd speed is the consequence of an absurd force,
/// and a particle driven to its terminal speed by a charge of 1e30 C feels as much drag as
/// field. When no force independent of the speed acts now, the electric field where it acts
/// is tried on the particles outside its region: a failed step's trial positions are undone,
/// so a particle that failed on entering the region is found just outside it, and one the
/// field flung out of it is found beyond it.
std::optional<BodyForce> excessiveBodyForce(const System& sys, double step) {
  const ParticleStore& s = sys.particles();
  const ForceModel& m = sys.forceField().model();
  double rmin = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < s.size(); ++i)
    if (std::isfinite(s.radius(i)) && s.radius(i) > 0.0) rmin = std::min(rmin, s.radius(i));
  if (!std::isfinite(rmin)) return std::nullopt;
  const double limit = rmin / (step * step);
  auto usable = [&](std::size_t i) {
    return isFinite(s.position(i)) && isFinite(s.velocity(i)) && s.mass(i) > 0.0 &&
           std::isfinite(s.mass(i));
  };
  std::optional<BodyForce> worst, worstOfSpeed; // independent of the speed, and of it
  auto consider = [&](std::size_t i, std::size_t j, BodyForce::Source src, double force,
                      bool whereItActs = false) {
    const double a = force / s.mass(i);
    const bool finite = std::isfinite(force) && std::isfinite(a);
    if (finite && !(a > limit)) return;
    const bool ofSpeed = src == BodyForce::Source::Drag || src == BodyForce::Source::Magnetic;
    std::optional<BodyForce>& w = ofSpeed ? worstOfSpeed : worst;
    if (w && !std::isfinite(w->acceleration)) return; // the first non-finite stays
    if (!w || !finite || a > w->acceleration)
      w = BodyForce{.i = i,
                    .j = j,
                    .source = src,
                    .force = force,
                    .acceleration = a,
                    .whereItActs = whereItActs};
  };
  using Source = BodyForce::Source;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!usable(i)) continue;
    const Vec3& r = s.position(i);
    const Vec3& v = s.velocity(i);
    consider(i, i, Source::Gravity, safeNorm(m.gravity.force(s.mass(i))));
    if (s.charge(i) != 0.0) { // each field in its own region, with its map (lorentz.hpp)
      if (m.lorentz.electricRegion.contains(r))
        consider(i, i, Source::Electric, safeNorm(s.charge(i) * m.lorentz.electricAt(r)));
      if (m.lorentz.magneticRegion.contains(r))
        consider(i, i, Source::Magnetic, safeNorm(s.charge(i) * cross(v, m.lorentz.magneticAt(r))));
    }
    consider(i, i, Source::Drag, safeNorm(m.drag.force(s.radius(i), v)));
  }
  // The Coulomb sum where every particle is usable (a non-finite one is named elsewhere).
  if (m.coulomb.enabled) {
    bool all = true;
    for (std::size_t i = 0; i < s.size() && all; ++i) all = usable(i);
    for (std::size_t i = 0; all && i < s.size(); ++i)
      consider(i, i, Source::Coulomb, safeNorm(m.coulomb.force(i, s.positions(), s.charges())));
  }
  const auto& nf = m.nearField;
  const auto measures = sys.forceField().nearFieldMeasures();
  if (nf.enabled && measures.size() == s.size())
    forEachClosePair(s, [&](std::size_t i, std::size_t j, const Vec3&, double d) {
      if (!(d > 0.0) || !usable(i) || !usable(j) || nf.switching(d) == 0.0) return;
      const double f = std::abs(nf.magnitude(d, measures[i], measures[j]) * nf.switching(d));
      consider(i, j, Source::NearField, f);
      consider(j, i, Source::NearField, f);
    });
  if (!worst) {
    const double e = strongestElectricField(m.lorentz);
    for (std::size_t i = 0; i < s.size(); ++i)
      if (usable(i) && s.charge(i) != 0.0 && e > 0.0 &&
          !m.lorentz.electricRegion.contains(s.position(i)))
        consider(i, i, Source::Electric, std::abs(s.charge(i)) * e, true);
  }
  return worst ? worst : worstOfSpeed;
}

/// What gives particle b.i its acceleration, with the numbers, and what to change.
std::pair<std::string, std::string> describe(const BodyForce& b, const System& sys) {
  const ParticleStore& s = sys.particles();
  const ForceModel& m = sys.forceField().model();
  const std::string on = detail::concat("particle ", s.id(b.i), " (mass ", num(s.mass(b.i)), " kg");
  const std::string charge = detail::concat(", charge ", num(s.charge(b.i)), " C");
  switch (b.source) {
  case BodyForce::Source::Gravity:
    return {"gravity g = " + vec(m.gravity.g) + " m/s^2 on " + on + ")",
            "gravity.g or the density of the species is extreme for this scenario"};
  case BodyForce::Source::Electric:
    if (b.whereItActs) // the particle is outside the region: the field it is about to meet
      return {"the electric field where it acts (|E| up to " +
                  num(strongestElectricField(m.lorentz)) + " N/C" +
                  (m.lorentz.electricMap ? ": electric.E plus its map" : "") + ") on " + on +
                  charge + ", outside the field's region at " + vec(s.position(b.i)) + " m)",
              "electric.E, its map or the charges (charge.qbar, charge.rule) are extreme for "
              "this scenario"};
    // The field where the particle is: the uniform E plus the map's value (docs/fields.md).
    return {"the electric field E = " + vec(m.lorentz.electricAt(s.position(b.i))) + " N/C on " +
                on + charge + ")",
            "electric.E, its map or the charges (charge.qbar, charge.rule) are extreme for this "
            "scenario"};
  case BodyForce::Source::Magnetic:
    return {"the magnetic field B = " + vec(m.lorentz.magneticAt(s.position(b.i))) + " T on " + on +
                charge + ", speed " + num(norm(s.velocity(b.i))) + " m/s)",
            "electric.B or the charges (charge.qbar, charge.rule) are extreme for this scenario"};
  case BodyForce::Source::Drag:
    return {"the gas drag on " + on + ", radius " + num(s.radius(b.i)) + " m, speed " +
                num(norm(s.velocity(b.i))) + " m/s)",
            "the gas (drag.rho_gas, drag.mu_gas, drag.gas_velocity) or the density of the "
            "species is extreme for this scenario"};
  case BodyForce::Source::Coulomb:
    return {
        "the Coulomb forces of the other charges" +
            std::string(m.coulomb.groundedPlane ? " and of the grounded substrate's images" : "") +
            " (relative permittivity " + num(m.coulomb.relativePermittivity) + ") on " + on +
            charge + ")",
        "the charges (charge.qbar, charge.rule) are extreme for Coulomb forces (the paper's "
        "qbar = 100 per unit area gives coulombs per particle): give physical charges, or "
        "coulomb.enabled = false"};
  case BodyForce::Source::NearField: {
    const auto measures = sys.forceField().nearFieldMeasures();
    return {detail::concat("the near field of particle ", s.id(b.j), " at a centre distance of ",
                           num(norm(s.position(b.j) - s.position(b.i))),
                           " m (measures s c = ", num(measures[b.i]), " and ", num(measures[b.j]),
                           ", abar1 = ", num(m.nearField.abar1),
                           ", abar2 = ", num(m.nearField.abar2), ") on ", on, ")"),
            "near_field.abar1/abar2 or what near_field.basis measures (the charges: "
            "charge.qbar; the masses: the species' density; the sizes) is extreme for this "
            "scenario"};
  }
  }
  return {};
}

void wallOverlaps(const System& sys, std::vector<Overlap>& top, std::optional<Approach>& next) {
  const ParticleStore& s = sys.particles();
  const auto& walls = sys.forceField().model().walls;
  for (std::size_t w = 0; w < walls.size(); ++w) {
    if (walls[w].shape != WallShape::Plane) { // a box or a mesh: its overlaps, no prediction
      for (std::size_t i = 0; i < s.size(); ++i)
        forEachWallContact(s.position(i), s.radius(i), walls[w], [&](const WallContact& c) {
          keepDeepest(top, {i, Overlap::wallNone, w, c.g.eps});
        });
      continue;
    }
    const Vec3 nrm = walls[w].plane.normal / norm(walls[w].plane.normal);
    for (std::size_t i = 0; i < s.size(); ++i) {
      const double gap = dot(s.position(i) - walls[w].plane.point, nrm);
      const double overlap = s.radius(i) - gap;
      if (std::isfinite(overlap) && overlap > 0.0)
        keepDeepest(top, {i, Overlap::wallNone, w, overlap / s.radius(i)});
      else if (std::isfinite(overlap) && isFinite(s.velocity(i)))
        if (const double closing = -dot(s.velocity(i), nrm); closing > 0.0)
          keepSoonest(next, {i, Overlap::wallNone, w, -overlap / closing, closing});
    }
  }
}

std::string idList(const std::vector<NonFiniteParticle>& v, const ParticleStore& s,
                   std::size_t shown = 5) {
  std::string out;
  for (std::size_t k = 0; k < v.size() && k < shown; ++k) {
    if (k > 0) out += k + 1 == v.size() ? " and " : ", ";
    out += detail::concat(s.id(v[k].id), " (", v[k].quantities, ")");
  }
  if (v.size() > shown) out += detail::concat(" and ", v.size() - shown, " more");
  return out;
}

/// What an excessive body force is (a finding) and the likely-cause sentence it gives.
std::pair<std::string, std::string> bodyForceTexts(const BodyForce& b, const System& sys,
                                                   double step) {
  const ParticleStore& s = sys.particles();
  const auto [what, hint] = describe(b, sys);
  double rmin = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.radius(i) > 0.0) rmin = std::min(rmin, s.radius(i));
  const std::string gives = b.whereItActs ? " would give " : " gives ";
  if (!std::isfinite(b.acceleration))
    return {what + " is a force that is not finite (" + num(b.force) + " N)",
            what + gives + "a force that is not finite (" + num(b.force) + " N): " + hint + "."};
  return {what + gives + "an acceleration of " + num(b.acceleration) + " m/s^2",
          what + gives + "an acceleration of " + num(b.acceleration) +
              " m/s^2, which moves a particle farther than the smallest radius (" + num(rmin) +
              " m) within a step of " + num(step) +
              " s (a dt^2 = " + num(b.acceleration * step * step) + " m): " + hint + "."};
}

double stepOr(double dt) {
  return dt > 0.0 ? dt : StepControlParams{}.dtMin;
}

} // namespace

void checkDomain(const System& sys, const DomainBox& box) {
  checkDomain(sys.particles(), sys.time(), box);
}

void checkDomain(const ParticleStore& s, double time, const DomainBox& box) {
  const auto i = firstOutside(s, box);
  if (!i) return;
  throw SolverError(detail::concat("particle ", s.id(*i), " left the domain lo = ", vec(box.lo),
                                   ", hi = ", vec(box.hi), " at t = ", num(time), " s: position ",
                                   vec(s.position(*i)), " m, velocity ", vec(s.velocity(*i)),
                                   " m/s"),
                    FailureKind::LeftDomain);
}

Diagnosis diagnose(const System& sys, FailureKind kind, const DomainBox* domain, double dt) {
  Diagnosis d;
  d.time = sys.time();
  const ParticleStore& s = sys.particles();
  for (std::size_t i = 0; i < s.size(); ++i) {
    std::string q;
    auto add = [&](bool bad, const char* what) {
      if (!bad) return;
      if (!q.empty()) q += ", ";
      q += what;
    };
    add(!isFinite(s.position(i)), "position");
    add(!isFinite(s.velocity(i)), "velocity");
    add(!isFinite(s.angularVelocity(i)), "angular velocity");
    if (!q.empty()) d.nonFinite.push_back({.id = i, .quantities = q});
    const double speed = norm(s.velocity(i));
    if (std::isfinite(speed) && (!d.fastest || speed > d.fastestSpeed)) {
      d.fastest = i;
      d.fastestSpeed = speed;
    }
  }
  if (domain) d.outside = firstOutside(s, *domain);
  const double step = stepOr(dt);
  d.bodyForce = excessiveBodyForce(sys, step);
  particleOverlaps(s, d.overlaps, d.nextContact);
  wallOverlaps(sys, d.overlaps, d.nextContact);
  if (kind == FailureKind::Unspecified) {
    if (!d.nonFinite.empty())
      kind = FailureKind::NonFinite;
    else if (d.outside)
      kind = FailureKind::LeftDomain;
  }
  d.kind = kind;

  // What the state shows.
  std::vector<std::string> parts;
  if (!d.nonFinite.empty())
    parts.push_back(detail::concat(d.nonFinite.size() == 1 ? "particle " : "particles ",
                                   idList(d.nonFinite, s), d.nonFinite.size() == 1 ? " is" : " are",
                                   " not finite"));
  if (d.outside && kind != FailureKind::LeftDomain && isFinite(s.position(*d.outside)))
    parts.push_back(detail::concat("particle ", s.id(*d.outside), " is outside the domain at ",
                                   vec(s.position(*d.outside)), " m"));
  for (const Overlap& o : d.overlaps) parts.push_back(describe(o, s));
  if (d.overlaps.empty()) parts.push_back("no particle touches another or a wall");
  if (d.nextContact) parts.push_back(describe(*d.nextContact, s));
  if (d.fastest)
    parts.push_back(detail::concat("the fastest particle, ", s.id(*d.fastest), ", moves at ",
                                   num(d.fastestSpeed), " m/s"));
  std::string bodyCause;
  if (d.bodyForce) {
    const auto [finding, cause] = bodyForceTexts(*d.bodyForce, sys, step);
    parts.insert(parts.begin(), finding);
    bodyCause = cause;
  }
  for (std::size_t k = 0; k < parts.size(); ++k) d.findings += (k ? "; " : "") + parts[k];

  // The likely cause. A body force or field that no step can carry comes first.
  if (!bodyCause.empty() && kind != FailureKind::Unspecified) {
    d.cause =
        kind == FailureKind::NonFinite ? "a force became NaN or infinite: " + bodyCause : bodyCause;
    return d;
  }
  const Overlap* deepest = d.overlaps.empty() ? nullptr : &d.overlaps.front();
  const bool deep = deepest && deepest->fraction >= 0.25;
  switch (kind) {
  case FailureKind::StepFloor:
  case FailureKind::Diverged:
    if (deep)
      d.cause = "the deepest contact (" + describe(*deepest, s) +
                ") makes the force change too fast for the sweeps to converge at any step above "
                "the floor: the contact stiffness or the field strength may be too high for this "
                "scenario.";
    else if (deepest)
      d.cause = "the contacts (deepest: " + describe(*deepest, s) +
                ") are too stiff for the fixed-point sweeps to contract at a step above the "
                "floor: the contact stiffness (kp0, kf, damping) or the field strength may be "
                "too high for this scenario, or integrator.dt_min too large.";
    else if (d.nextContact)
      d.cause = "the contact about to form (" + describe(*d.nextContact, s) +
                ") is too stiff for the fixed-point sweeps at any step above the floor: the "
                "contact stiffness or the field strength may be too high for this scenario, or "
                "integrator.dt_min too large.";
    else
      d.cause = "with no contact, the near-field or field forces (near_field.abar1/abar2, "
                "electric.E) may be too strong for the sweeps to contract, or integrator.tol too "
                "small or integrator.dt_min too large.";
    break;
  case FailureKind::NonFinite:
    d.cause = "a force became NaN or infinite: a parameter may be extreme for this scenario "
              "(field strength, charge, contact stiffness), two particle centres may (nearly) "
              "coincide, or the step may be far too large for the contact stiffness "
              "(integrator.dt with the verlet scheme).";
    break;
  case FailureKind::LeftDomain:
    d.cause = deep ? "a particle was ejected by an unphysically large force (" +
                         describe(*deepest, s) +
                         "): the contact stiffness or the field strength may be too high for "
                         "this scenario, or the step too large."
                   : "the particle's motion is not contained by the walls and fields, or "
                     "[domain] is too small for this scenario.";
    break;
  case FailureKind::Unspecified:
    d.cause = "see the solver's message above.";
    break;
  }
  return d;
}

void rankAtLastGoodState(Diagnosis& d, const System& kept, double dt) {
  const double step = stepOr(dt);
  const std::optional<BodyForce> b = excessiveBodyForce(kept, step);
  if (!b) return;
  d.bodyForce = b;
  d.bodyForceAtKept = true;
  d.cause = (d.kind == FailureKind::NonFinite ? "a force became NaN or infinite: " : "") +
            ("at the last good state (t = " + num(kept.time()) + " s) ") +
            bodyForceTexts(*b, kept, step).second;
}

std::string failureReport(const Diagnosis& d, const std::string& solverMessage) {
  return solverMessage + ". At t = " + num(d.time) + " s " + d.findings +
         ". Likely cause: " + d.cause;
}

} // namespace electrodem
