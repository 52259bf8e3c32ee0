#include "electrodem/state/particles.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/core/splitmix.hpp"
#include "electrodem/state/species.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

namespace electrodem {

namespace {
// Checks for particle i; the message (with the particle's index) is built only on failure.
template <class T>
void requireAt(bool ok, std::size_t i, const char* what, const T& value, const char* accepted) {
  if (!ok) require(false, ("particle " + std::to_string(i) + ": " + what).c_str(), value, accepted);
}
void requireFiniteVec(const Vec3& v, std::size_t i, const char* what) {
  if (!isFinite(v))
    throw InvalidArgument(detail::concat("particle ", i, ": ", what, " must be finite, got (", v.x,
                                         ", ", v.y, ", ", v.z, ")"));
}
} // namespace

std::size_t ParticleStore::add(const ParticleSpec& p, const SpeciesTable& species) {
  const std::size_t i = size();
  requireAt(std::isfinite(p.radius) && p.radius > 0.0, i, "radius", p.radius, "finite and > 0");
  requireAt(p.species < species.size(), i, "species", p.species, "an existing species id");
  requireAt(p.sign == 1 || p.sign == -1, i, "sign", p.sign, "+1 or -1");
  requireAt(std::isfinite(p.charge), i, "charge", p.charge, "finite");
  requireAt(std::isfinite(p.temperature) && p.temperature > 0.0, i, "temperature", p.temperature,
            "finite and > 0 [K]");
  requireAt(std::isfinite(p.mass) && p.mass >= 0.0, i, "mass", p.mass,
            "finite and > 0 (or 0 to derive it from the density)");
  requireFiniteVec(p.position, i, "position");
  requireFiniteVec(p.velocity, i, "velocity");
  requireFiniteVec(p.angularVelocity, i, "angular velocity");

  // docs/model.md §1: m = rho (4/3) pi R^3, I = (2/5) m R^2.
  const double m = p.mass > 0.0 ? p.mass
                                : species[p.species].density * (4.0 / 3.0) * std::numbers::pi *
                                      p.radius * p.radius * p.radius;
  requireAt(m > 0.0 && std::isfinite(m), i, "mass", m, "finite and > 0");

  position_.push_back(p.position);
  velocity_.push_back(p.velocity);
  angularVelocity_.push_back(p.angularVelocity);
  radius_.push_back(p.radius);
  mass_.push_back(m);
  inertia_.push_back(0.4 * m * p.radius * p.radius);
  charge_.push_back(p.charge);
  temperature_.push_back(p.temperature);
  sign_.push_back(static_cast<std::int8_t>(p.sign));
  species_.push_back(p.species);
  // A new particle gets the next id after the largest one ever given: its index while no
  // particle was removed.
  id_.push_back(nextId_++);
  image_.push_back(ImageCount{0, 0, 0});
  idsAreIndices_ = idsAreIndices_ && id_.back() == i;
  if (!idsIncrease_) byId_.push_back(i); // the largest id so far: last in id order
  return i;
}

ParticleSpec ParticleStore::spec(std::size_t i) const {
  ParticleSpec p;
  p.position = position_[i];
  p.velocity = velocity_[i];
  p.angularVelocity = angularVelocity_[i];
  p.radius = radius_[i];
  p.species = species_[i];
  p.charge = charge_[i];
  p.sign = sign_[i];
  p.temperature = temperature_[i];
  p.mass = mass_[i];
  return p;
}

std::size_t ParticleStore::append(const ParticleStore& from, std::size_t i,
                                  const SpeciesTable& species) {
  setNextId(from.id(i)); // InvalidArgument unless above every id held
  const std::size_t k = add(from.spec(i), species);
  image_[k] = from.image(i);
  return k;
}

ParticleStore ParticleStore::copyRange(std::size_t begin, std::size_t end,
                                       const SpeciesTable& species) const {
  const std::string held = "within the " + std::to_string(size()) + " particles held";
  require(begin <= end && end <= size(), "particle range",
          std::to_string(begin) + ".." + std::to_string(end), held.c_str());
  ParticleStore out;
  out.reserve(end - begin);
  for (std::size_t i = begin; i < end; ++i) out.append(*this, i, species);
  out.setNextId(std::max(out.nextId(), nextId_));
  return out;
}

void ParticleStore::reserve(std::size_t n) {
  position_.reserve(n);
  velocity_.reserve(n);
  angularVelocity_.reserve(n);
  radius_.reserve(n);
  mass_.reserve(n);
  inertia_.reserve(n);
  charge_.reserve(n);
  temperature_.reserve(n);
  sign_.reserve(n);
  species_.reserve(n);
  id_.reserve(n);
  image_.reserve(n);
}

void ParticleStore::remove(std::span<const std::size_t> removed) {
  for (std::size_t k = 0; k < removed.size(); ++k) {
    require(removed[k] < size(), "index of a particle to remove", removed[k],
            detail::concat("< the particle count ", size()).c_str());
    if (k > 0)
      require(
          removed[k] > removed[k - 1], "index of a particle to remove", removed[k],
          detail::concat("> the one before it, ", removed[k - 1], " (strictly increasing indices)")
              .c_str());
  }
  if (removed.empty()) return;
  eraseIndices(position_, removed);
  eraseIndices(velocity_, removed);
  eraseIndices(angularVelocity_, removed);
  eraseIndices(radius_, removed);
  eraseIndices(mass_, removed);
  eraseIndices(inertia_, removed);
  eraseIndices(charge_, removed);
  eraseIndices(temperature_, removed);
  eraseIndices(sign_, removed);
  eraseIndices(species_, removed);
  eraseIndices(id_, removed);
  eraseIndices(image_, removed);
  // Removing the last particles only keeps ids equal to indices.
  idsAreIndices_ = idsAreIndices_ && (id_.empty() || id_.back() == id_.size() - 1);
  sortIdOrder();
}

void requirePermutation(std::span<const std::size_t> order, std::size_t n) {
  require(order.size() == n, "length of a particle order", order.size(),
          detail::concat("the particle count ", n).c_str());
  std::vector<unsigned char> seen(n, 0);
  for (const std::size_t i : order) {
    require(i < n, "index in a particle order", i,
            detail::concat("< the particle count ", n).c_str());
    require(seen[i] == 0, "index in a particle order", i, "each index once (a permutation)");
    seen[i] = 1;
  }
}

void ParticleStore::permute(std::span<const std::size_t> order) {
  requirePermutation(order, size());
  permuteInto(position_, order);
  permuteInto(velocity_, order);
  permuteInto(angularVelocity_, order);
  permuteInto(radius_, order);
  permuteInto(mass_, order);
  permuteInto(inertia_, order);
  permuteInto(charge_, order);
  permuteInto(temperature_, order);
  permuteInto(sign_, order);
  permuteInto(species_, order);
  permuteInto(id_, order);
  permuteInto(image_, order);
  idsIncrease_ = std::is_sorted(id_.begin(), id_.end());
  idsAreIndices_ = idsIncrease_ && (id_.empty() || id_.back() == id_.size() - 1);
  sortIdOrder();
}

std::vector<std::size_t> ParticleStore::idOrder() const {
  if (!idsIncrease_) return byId_;
  std::vector<std::size_t> order(size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  return order;
}

void ParticleStore::sortIdOrder() {
  byId_.clear();
  if (idsIncrease_) return;
  byId_.resize(size());
  for (std::size_t i = 0; i < byId_.size(); ++i) byId_[i] = i;
  std::sort(byId_.begin(), byId_.end(),
            [&](std::size_t a, std::size_t b) { return id_[a] < id_[b]; });
}

void ParticleStore::setNextId(std::uint64_t id) {
  // O(1) while ids increase (the last is the largest): a store built by setNextId(id) and
  // add() per particle, as migration builds one, stays O(N).
  const bool above =
      id_.empty() || id > (idsIncrease_ ? id_.back() : *std::max_element(id_.begin(), id_.end()));
  require(above, "next particle id", id, "above every id held");
  nextId_ = id;
}

void ParticleStore::setCharge(std::size_t i, double q) {
  requireAt(std::isfinite(q), i, "charge", q, "finite");
  charge_.at(i) = q;
}

void ParticleStore::setTemperature(std::size_t i, double theta) {
  requireAt(std::isfinite(theta) && theta > 0.0, i, "temperature", theta, "finite and > 0 [K]");
  temperature_.at(i) = theta;
}

double chargeFor(ChargeRule rule, double qbar, double radius, double mass) {
  switch (rule) {
  case ChargeRule::PerParticle:
    return qbar;
  case ChargeRule::PerUnitMass:
    return qbar * mass;
  case ChargeRule::PerUnitArea:
    return qbar * 4.0 * std::numbers::pi * radius * radius;
  }
  return qbar;
}

void assignCharges(ParticleStore& s, ChargeRule rule, double qbar) {
  require(std::isfinite(qbar), "charge density qbar", qbar, "finite");
  for (std::size_t i = 0; i < s.size(); ++i)
    s.setCharge(i, chargeFor(rule, qbar, s.radius(i), s.mass(i)));
}

void validate(const ChargeLaw& law) {
  require(std::isfinite(law.qbar), "charge density qbar", law.qbar, "finite");
  require(std::isfinite(law.spread) && law.spread >= 0.0, "charge spread", law.spread,
          "finite and >= 0 (relative)");
}

double chargeFor(const ChargeLaw& law, double radius, double mass, double u1, double u2) {
  const double q0 = chargeFor(law.rule, law.qbar, radius, mass);
  if (law.spread == 0.0) return q0; // bit for bit the charge of before the spread
  double xi = 0.0;
  if (law.kind == ChargeSpread::Uniform) {
    xi = 2.0 * u1 - 1.0; // uniform on [-1, 1)
  } else {
    // Box-Muller: 1 - u1 is in (0, 1], so the logarithm is finite.
    xi = std::sqrt(-2.0 * std::log(1.0 - u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }
  return q0 * (1.0 + law.spread * xi);
}

double counterUniform(std::uint64_t seed, std::uint64_t id, unsigned k) {
  // splitmix64 of the counter (id, k) in the stream of the mixed seed (a different constant
  // from the feeds' mixing, so that the two streams are unrelated).
  return splitmixUniform(seed * 0x9fb21c651e98df25ull + (2 * id + k + 1) * 0x9e3779b97f4a7c15ull);
}

void assignCharges(ParticleStore& s, const std::vector<ChargeLaw>& laws, std::uint64_t seed) {
  for (const ChargeLaw& law : laws) validate(law);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const ChargeLaw& law = laws.at(s.species(i));
    const double u1 = law.spread > 0.0 ? counterUniform(seed, s.id(i), 0) : 0.0;
    const double u2 = law.spread > 0.0 ? counterUniform(seed, s.id(i), 1) : 0.0;
    s.setCharge(i, chargeFor(law, s.radius(i), s.mass(i), u1, u2));
  }
}

void addKineticEnergies(const ParticleStore& s, std::span<const std::uint8_t> counted,
                        ExactSum& translational, ExactSum& rotational) {
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!counted.empty() && !counted[i]) continue;
    translational.add(0.5 * s.mass(i) * norm2(s.velocity(i)));
    rotational.add(0.5 * s.inertia(i) * norm2(s.angularVelocity(i)));
  }
}

double translationalKineticEnergy(const ParticleStore& s) {
  ExactSum e;
  for (std::size_t i = 0; i < s.size(); ++i) e.add(0.5 * s.mass(i) * norm2(s.velocity(i)));
  return e.value();
}

double rotationalKineticEnergy(const ParticleStore& s) {
  ExactSum e;
  for (std::size_t i = 0; i < s.size(); ++i)
    e.add(0.5 * s.inertia(i) * norm2(s.angularVelocity(i)));
  return e.value();
}

Vec3 linearMomentum(const ParticleStore& s) {
  Vec3 p;
  for (std::size_t i = 0; i < s.size(); ++i) p += s.mass(i) * s.velocity(i);
  return p;
}

Vec3 angularMomentum(const ParticleStore& s) {
  Vec3 l;
  for (std::size_t i = 0; i < s.size(); ++i)
    l += cross(s.position(i), s.mass(i) * s.velocity(i)) + s.inertia(i) * s.angularVelocity(i);
  return l;
}

} // namespace electrodem
