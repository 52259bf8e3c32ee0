// Particle sources over time (docs/printing.md).
#include "electrodem/sim/feed.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/core/splitmix.hpp"
#include "electrodem/state/species.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace electrodem {

double countRateOfMassRate(double massRate, double density, double radius) {
  return massRate / (density * (4.0 / 3.0) * std::numbers::pi * radius * radius * radius);
}

void exitBasis(const Vec3& axis, Vec3& e1, Vec3& e2) {
  const Vec3 a = (1.0 / norm(axis)) * axis;
  const Vec3 ref = std::abs(a.x) > 0.9 ? Vec3{0.0, 1.0, 0.0} : Vec3{1.0, 0.0, 0.0};
  const Vec3 p = tangential(ref, a);
  e1 = (1.0 / norm(p)) * p;
  e2 = cross(a, e1);
}

Feed::Feed(FeedParams params, const SpeciesTable& species) : params_(std::move(params)) {
  const FeedParams& p = params_;
  p.path.validate();
  require(isFinite(p.axis) && norm(p.axis) > 0.0, "feed axis length", norm(p.axis),
          "finite and > 0");
  if (p.exit == FeedParams::Exit::Disk)
    require(std::isfinite(p.exitRadius) && p.exitRadius >= 0.0, "feed exit radius", p.exitRadius,
            "finite and >= 0 [m]");
  else
    require(std::isfinite(p.exitSizeA) && p.exitSizeA >= 0.0 && std::isfinite(p.exitSizeB) &&
                p.exitSizeB >= 0.0,
            "feed exit size", std::min(p.exitSizeA, p.exitSizeB), "finite and >= 0 [m]");
  require(std::isfinite(p.speed) && p.speed >= 0.0, "feed speed", p.speed, "finite and >= 0");
  require(std::isfinite(p.speedSpread) && p.speedSpread >= 0.0 && p.speedSpread <= p.speed,
          "feed speed spread", p.speedSpread, "finite, >= 0 and <= the speed");
  require(std::isfinite(p.coneAngle) && p.coneAngle >= 0.0 && p.coneAngle <= 0.5 * std::numbers::pi,
          "feed cone angle", p.coneAngle, "in [0, pi/2] rad");
  require(std::isfinite(p.start) && p.start >= 0.0, "feed start", p.start, "finite and >= 0");
  require(!std::isnan(p.stop) && p.stop >= p.start, "feed stop", p.stop,
          ">= the start (inf: never)");
  require(p.maxAttempts >= 1, "feed max_attempts", p.maxAttempts, ">= 1");
  require(std::isfinite(p.qbar), "feed charge density qbar", p.qbar, "finite");
  require(p.speciesCharge.empty() || p.speciesCharge.size() == species.size(),
          "feed per-species charge laws", p.speciesCharge.size(), "none or one per species");
  for (const ChargeLaw& law : p.speciesCharge) validate(law);
  require(!p.members.empty(), "feed member count", p.members.size(), ">= 1");
  for (const FeedMember& m : p.members) {
    require(m.species < species.size(), "feed member species", m.species, "an existing species");
    require(std::isfinite(m.radius) && m.radius > 0.0, "feed member radius", m.radius,
            "finite and > 0 [m]");
    require(std::isfinite(m.countRate) && m.countRate >= 0.0, "feed member count rate", m.countRate,
            "finite and >= 0 [1/s]");
    require(m.sign == 1 || m.sign == -1, "feed member sign", m.sign, "+1 or -1");
    density_.push_back(species[m.species].density);
  }
  axis_ = (1.0 / norm(p.axis)) * p.axis;
  exitBasis(axis_, e1_, e2_);
  // The stream of this feed: the seed mixed once, so that seeds 1, 2, ... give unrelated
  // streams (splitmix64 of consecutive counters are).
  state_.rng = p.seed * 0xd1b54a32d192ed03ull;
  state_.remainder.assign(p.members.size(), 0.0);
  state_.insertedBy.assign(p.members.size(), 0);
}

double Feed::memberMass(std::size_t m) const {
  const double r = params_.members.at(m).radius;
  return density_[m] * (4.0 / 3.0) * std::numbers::pi * r * r * r;
}

void Feed::restore(const FeedState& st) {
  require(st.remainder.size() == params_.members.size() &&
              st.insertedBy.size() == params_.members.size(),
          "feed state member count", st.remainder.size(),
          detail::concat("the feed's ", params_.members.size()).c_str());
  for (const double rem : st.remainder)
    require(rem >= 0.0 && rem < 1.0, "feed state carried fraction", rem,
            "in [0, 1) (what a draw carries to the next step)");
  state_ = st;
}

double Feed::openDuring(double t0, double t1) const {
  return std::max(0.0, std::min(t1, params_.stop) - std::max(t0, params_.start));
}

bool Feed::drawsNothing(double t0, double t1) const {
  return openDuring(t0, t1) == 0.0;
}

double Feed::uniform() {
  return splitmixUniform(state_.rng += 0x9e3779b97f4a7c15ull);
}

Vec3 Feed::exitPoint() {
  const double u1 = uniform(), u2 = uniform();
  if (params_.exit == FeedParams::Exit::Disk) { // uniform on the disk: r = R sqrt(u)
    const double r = params_.exitRadius * std::sqrt(u1), phi = 2.0 * std::numbers::pi * u2;
    return (r * std::cos(phi)) * e1_ + (r * std::sin(phi)) * e2_;
  }
  return ((u1 - 0.5) * params_.exitSizeA) * e1_ + ((u2 - 0.5) * params_.exitSizeB) * e2_;
}

Vec3 Feed::exitVelocity(double t) {
  const FeedParams& p = params_;
  const double s = p.speed + p.speedSpread * (2.0 * uniform() - 1.0);
  // Uniform in solid angle within the cone: cos(alpha) uniform in [cos(theta), 1].
  const double c = 1.0 - uniform() * (1.0 - std::cos(p.coneAngle));
  const double sn = std::sqrt(std::max(0.0, 1.0 - c * c)), phi = 2.0 * std::numbers::pi * uniform();
  const Vec3 dir = c * axis_ + (sn * std::cos(phi)) * e1_ + (sn * std::sin(phi)) * e2_;
  Vec3 v = s * dir;
  if (p.addNozzleVelocity) v += p.path.velocity(t);
  return v;
}

namespace {

/// The counters saturate at kMaxCount (2^64) instead of wrapping.
constexpr double kMaxCount = 18446744073709551615.0;
void addCount(std::uint64_t& counter, double n) {
  const double room = kMaxCount - static_cast<double>(counter);
  counter = n >= room ? std::numeric_limits<std::uint64_t>::max()
                      : counter + static_cast<std::uint64_t>(n);
}

/// r wrapped into [lo, hi) along the periodic axes of box.
Vec3 wrapped(Vec3 r, const PeriodicBox& box) {
  double* c[3] = {&r.x, &r.y, &r.z};
  for (int a = 0; a < 3; ++a) {
    if (!box.axes[static_cast<std::size_t>(a)]) continue;
    const double lo = PeriodicBox::component(box.lo, a), l = box.length(a);
    *c[a] -= std::floor((*c[a] - lo) / l) * l;
    if (*c[a] >= lo + l) *c[a] = lo; // rounding of a point just below hi
  }
  return r;
}

} // namespace

double Feed::exitCapacity(std::size_t m) const {
  // Non-overlapping spheres of radius r with their centres on the exit: their equatorial
  // discs are disjoint and lie within the exit grown by r.
  const double r = params_.members.at(m).radius;
  const double area = params_.exit == FeedParams::Exit::Disk
                          ? std::numbers::pi * (params_.exitRadius + r) * (params_.exitRadius + r)
                          : (params_.exitSizeA + 2.0 * r) * (params_.exitSizeB + 2.0 * r);
  return std::max(1.0, std::floor(area / (std::numbers::pi * r * r)));
}

namespace {

// The separation of a from b: by the nearest image along the periodic axes of box (null or
// none periodic: a - b).
Vec3 separation(const Vec3& a, const Vec3& b, const PeriodicBox* box) {
  return box && box->any() ? a - (b + box->shift(box->nearest(a, b))) : a - b;
}

} // namespace

ExitReach Feed::exitReach(double t1) const {
  const FeedParams& p = params_;
  double rNewMax = 0.0;
  for (const FeedMember& m : p.members) rNewMax = std::max(rNewMax, m.radius);
  const double extent =
      p.exit == FeedParams::Exit::Disk ? p.exitRadius : 0.5 * std::hypot(p.exitSizeA, p.exitSizeB);
  return {p.path.position(t1), extent + rNewMax};
}

bool ExitReach::mayBlock(const Vec3& x, double r, const PeriodicBox* box) const {
  const double within = reach + r;
  return norm2(separation(x, centre, box)) < within * within;
}

FeedBatch Feed::draw(double t0, double t1, const ParticleStore& existing,
                     std::span<const Wall> walls, const PeriodicBox* box) {
  return draw(t0, t1, existing.positions(), existing.radii(), walls, box);
}

FeedBatch Feed::draw(double t0, double t1, std::span<const Vec3> positions,
                     std::span<const double> radii, std::span<const Wall> walls,
                     const PeriodicBox* box) {
  require(positions.size() == radii.size(), "feed draw: radii given", radii.size(),
          detail::concat("one per centre (", positions.size(), ")").c_str());
  const bool periodic = box && box->any();
  const auto sep = [&](const Vec3& a, const Vec3& b) { return separation(a, b, box); };
  FeedBatch out;
  const FeedParams& p = params_;
  const double open = openDuring(t0, t1);
  std::vector<std::size_t> counts(p.members.size(), 0);
  for (std::size_t m = 0; m < p.members.size(); ++m) {
    double& rem = state_.remainder[m];
    rem += p.members[m].countRate * open;
    const double whole = std::isfinite(rem) ? std::floor(rem) : kMaxCount;
    rem = std::isfinite(rem) ? rem - whole : 0.0;
    // Counted in double: a rate x dt beyond any integer (1e25) no longer wraps to nothing.
    // Beyond what the exit can hold at once the particles cannot be placed: they are counted
    // as a shortfall without drawing for them, so a step's attempts stay bounded.
    const double placeable = std::min(whole, exitCapacity(m));
    counts[m] = static_cast<std::size_t>(placeable);
    addCount(out.requested, whole);
    addCount(out.shortfall, whole - placeable);
  }
  if (out.requested == 0) return out;

  // Only particles near the exit can block it: those within its extent plus both radii.
  const ExitReach exit = exitReach(t1);
  const Vec3 centre = exit.centre;
  std::vector<std::size_t> near;
  for (std::size_t j = 0; j < positions.size(); ++j)
    if (exit.mayBlock(positions[j], radii[j], box)) near.push_back(j);
  const auto blocked = [&](const Vec3& r, double R) {
    for (const std::size_t j : near) {
      const double d = R + radii[j];
      if (norm2(sep(positions[j], r)) < d * d) return true;
    }
    for (const ParticleSpec& q : out.particles) {
      const double d = R + q.radius;
      if (norm2(sep(q.position, r)) < d * d) return true;
    }
    // Every wall shape (plane, box, mesh): a candidate touching one is blocked; for a plane
    // also one behind it (touchesWall sees the overlap R - d > R there).
    for (const Wall& w : walls)
      if (touchesWall(r, R, w)) return true;
    return false;
  };

  for (std::size_t m = 0; m < p.members.size(); ++m) {
    const FeedMember& mem = p.members[m];
    const double mass = memberMass(m);
    for (std::size_t k = 0; k < counts[m]; ++k) {
      bool placed = false;
      for (std::size_t a = 0; a < p.maxAttempts && !placed; ++a) {
        ++out.attempts;
        const Vec3 r = periodic ? wrapped(centre + exitPoint(), *box) : centre + exitPoint();
        if (blocked(r, mem.radius)) continue;
        ParticleSpec s;
        s.position = r;
        s.velocity = exitVelocity(t1);
        s.radius = mem.radius;
        s.species = mem.species;
        s.sign = mem.sign;
        s.temperature = p.temperature;
        if (p.speciesCharge.empty()) {
          s.charge = chargeFor(p.chargeRule, p.qbar, mem.radius, mass);
        } else {
          // The spread draws from this feed's stream (checkpointed: a resume stays bit
          // for bit), only when there is a spread: without one the stream is as before.
          const ChargeLaw& law = p.speciesCharge[mem.species];
          const double u1 = law.spread > 0.0 ? uniform() : 0.0;
          const double u2 = law.spread > 0.0 ? uniform() : 0.0;
          s.charge = chargeFor(law, mem.radius, mass, u1, u2);
        }
        out.particles.push_back(s);
        ++state_.insertedBy[m];
        placed = true;
      }
      if (!placed) addCount(out.shortfall, 1.0);
    }
  }
  addCount(state_.requested, static_cast<double>(out.requested));
  state_.inserted += out.particles.size();
  addCount(state_.shortfall, static_cast<double>(out.shortfall));
  return out;
}

std::vector<double> fedMass(std::vector<double> initial, std::span<const Feed> feeds) {
  for (const Feed& f : feeds)
    for (std::size_t m = 0; m < f.params().members.size(); ++m)
      initial.at(f.params().members[m].species) +=
          static_cast<double>(f.state().insertedBy[m]) * f.memberMass(m);
  return initial;
}

} // namespace electrodem
