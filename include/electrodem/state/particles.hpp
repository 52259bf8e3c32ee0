#pragma once
// Structure-of-arrays particle storage (docs/model.md §1).
#include "electrodem/core/exact_sum.hpp"
#include "electrodem/core/vec3.hpp"

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace electrodem {

class SpeciesTable;

/// Description of one particle to add; mass and inertia are derived (docs/model.md §1).
struct ParticleSpec {
  Vec3 position;
  Vec3 velocity;
  Vec3 angularVelocity;
  double radius = 0.0;
  std::uint32_t species = 0;
  double charge = 0.0;        ///< q_i [C]; see assignCharges() for per-mass / per-area rules
  int sign = +1;              ///< c_i = +1 or -1 (2.15)
  double temperature = 300.0; ///< Theta_i [K] (4.1)
  double mass = 0.0;          ///< 0: derive m = rho (4/3) pi R^3 from the species density
};

/// Periodic image counts of one particle: how many times it was wrapped across each periodic
/// axis (+1 per wrap from hi to lo), so that r + n * (hi - lo) is its unwrapped position.
using ImageCount = std::array<std::int32_t, 3>;

/// Removes the entries at `removed` (strictly increasing indices; those >= v.size() are
/// ignored) from v, keeping the order of the others: the compaction every per-particle array
/// undergoes when particles are removed (ParticleStore::remove, the integrators' caches).
template <class T>
void eraseIndices(std::vector<T>& v, std::span<const std::size_t> removed) {
  if (removed.empty() || removed.front() >= v.size()) return;
  std::size_t out = removed.front(), k = 0;
  for (std::size_t i = removed.front(); i < v.size(); ++i) {
    if (k < removed.size() && removed[k] == i) {
      ++k;
      continue;
    }
    v[out++] = std::move(v[i]);
  }
  v.resize(out);
}

/// Puts v into the order `order` (v'[k] = v[order[k]]; order a permutation of 0 ... v.size()
/// - 1, checked by the caller): the reordering every per-particle array undergoes when the
/// store is sorted by cell (ParticleStore::permute, the integrators' caches). An empty v (a
/// cache not held) stays empty.
/// v keeps its buffer: fresh buffers of one size would all start at the same offset within
/// a page, and the arrays read together in the pair loop (positions, velocities, spins) then
/// compete for the same cache sets.
template <class T>
void permuteInto(std::vector<T>& v, std::span<const std::size_t> order) {
  if (v.empty()) return;
  const std::vector<T> from = v;
  for (std::size_t k = 0; k < order.size(); ++k) v[k] = from[order[k]];
}

/// Whether `order` is a permutation of 0 ... n - 1; InvalidArgument names the first entry
/// that is out of range or repeated otherwise.
void requirePermutation(std::span<const std::size_t> order, std::size_t n);

/// Particle state in structure-of-arrays form, double precision.
/// Positions, velocities and spins are the integrated state; the rest is per-particle data.
///
/// Every particle has a persistent id (the index it got at add(), unless given) that stays
/// with it when particles are removed: outputs report ids, never indices.
class ParticleStore {
public:
  /// Validates the spec (radius > 0, mass > 0, finite state, sign = +-1, species known)
  /// and appends it. Throws InvalidArgument naming the bad value.
  /// Particle i's record as add() takes it (its mass as held, so add() gives the same bits).
  ParticleSpec spec(std::size_t i) const;
  std::size_t add(const ParticleSpec& spec, const SpeciesTable& species);
  void reserve(std::size_t n);
  std::size_t size() const { return radius_.size(); }
  /// Removes the particles at `removed` (strictly increasing indices, each < size(); else
  /// InvalidArgument) from every array, keeping the order of the others: particle i then
  /// moves to i minus the number of removed indices below it. Ids go with their particles.
  void remove(std::span<const std::size_t> removed);
  /// Reorders every array: the particle at order[k] moves to k (a permutation of the
  /// indices, else InvalidArgument), its id with it. Ids then need not increase with the
  /// index: idOrder() gives the indices in id order for outputs.
  void permute(std::span<const std::size_t> order);

  // Integrated state.
  Vec3& position(std::size_t i) { return position_[i]; }
  const Vec3& position(std::size_t i) const { return position_[i]; }
  Vec3& velocity(std::size_t i) { return velocity_[i]; }
  const Vec3& velocity(std::size_t i) const { return velocity_[i]; }
  Vec3& angularVelocity(std::size_t i) { return angularVelocity_[i]; }
  const Vec3& angularVelocity(std::size_t i) const { return angularVelocity_[i]; }
  std::span<Vec3> positions() { return position_; }
  std::span<const Vec3> positions() const { return position_; }
  std::span<Vec3> velocities() { return velocity_; }
  std::span<const Vec3> velocities() const { return velocity_; }
  std::span<Vec3> angularVelocities() { return angularVelocity_; }
  std::span<const Vec3> angularVelocities() const { return angularVelocity_; }

  // Per-particle data.
  double radius(std::size_t i) const { return radius_[i]; }
  double mass(std::size_t i) const { return mass_[i]; }
  double inertia(std::size_t i) const { return inertia_[i]; }
  double charge(std::size_t i) const { return charge_[i]; }
  void setCharge(std::size_t i, double q);
  int sign(std::size_t i) const { return sign_[i]; }
  double temperature(std::size_t i) const { return temperature_[i]; }
  void setTemperature(std::size_t i, double theta);
  std::uint32_t species(std::size_t i) const { return species_[i]; }
  std::span<const double> radii() const { return radius_; }
  std::span<const double> masses() const { return mass_; }
  std::span<const double> charges() const { return charge_; }
  std::span<const double> temperatures() const { return temperature_; }
  std::span<const std::int8_t> signs() const { return sign_; }
  /// Species indices into the SpeciesTable, one per particle.
  std::span<const std::uint32_t> speciesIndices() const { return species_; }

  // Bookkeeping.
  /// The persistent id of the particle at index i (its index at add() unless removals have
  /// happened since): what outputs and messages report.
  std::uint64_t id(std::size_t i) const { return id_[i]; }
  std::span<const std::uint64_t> ids() const { return id_; }
  /// The id the next add() gives: one above the largest id ever given, so an id is never
  /// given twice, not even after the particle that had it was removed.
  std::uint64_t nextId() const { return nextId_; }
  /// Sets nextId() (a checkpoint's restore); InvalidArgument unless above every id held.
  void setNextId(std::uint64_t id);
  /// True while every id equals its index (no particle was removed or reordered).
  bool idsAreIndices() const { return idsAreIndices_; }
  /// True while ids increase with the index (always, unless permute() reordered the store).
  bool idsIncrease() const { return idsIncrease_; }
  /// The indices in increasing id order: what outputs, which report by id, iterate over.
  /// The identity while idsIncrease(); else kept from the last permute() (O(N) here).
  std::vector<std::size_t> idOrder() const;
  /// Appends particle i of `from` with its id and image count (its id above every id held).
  std::size_t append(const ParticleStore& from, std::size_t i, const SpeciesTable& species);
  /// The particles of indices [begin, end) as a store of their own, with their ids, image
  /// counts and this store's next id (a process's share of a scenario, docs/parallel.md);
  /// the ids must increase over the range.
  ParticleStore copyRange(std::size_t begin, std::size_t end, const SpeciesTable& species) const;
  /// Periodic image counts (all 0 unless a periodic domain wrapped the particle).
  ImageCount& image(std::size_t i) { return image_[i]; }
  const ImageCount& image(std::size_t i) const { return image_[i]; }
  std::span<ImageCount> images() { return image_; }
  std::span<const ImageCount> images() const { return image_; }

private:
  void sortIdOrder();

  std::vector<Vec3> position_, velocity_, angularVelocity_;
  std::vector<double> radius_, mass_, inertia_, charge_, temperature_;
  std::vector<std::int8_t> sign_;
  std::vector<std::uint32_t> species_;
  std::vector<std::uint64_t> id_;
  std::vector<ImageCount> image_;
  std::uint64_t nextId_ = 0;
  bool idsAreIndices_ = true;
  bool idsIncrease_ = true;
  std::vector<std::size_t> byId_; ///< idOrder() while !idsIncrease_
};

/// How q_i follows from a scalar qbar (docs/model.md §5).
enum class ChargeRule { PerParticle, PerUnitMass, PerUnitArea };
/// Sets q_i = qbar (PerParticle), qbar m_i (PerUnitMass) or qbar 4 pi R_i^2 (PerUnitArea).
void assignCharges(ParticleStore& store, ChargeRule rule, double qbar);
/// The charge assignCharges() gives a particle of radius R and mass m (a feed's particles).
double chargeFor(ChargeRule rule, double qbar, double radius, double mass);

/// The distribution of the charge spread (docs/fields.md "Charges").
enum class ChargeSpread { Normal, Uniform };
/// One species' charge: the rule's q0 = chargeFor(rule, qbar, R, m)
/// times (1 + spread xi), xi standard normal (Normal: spread is the relative standard
/// deviation) or uniform on [-1, 1) (Uniform: spread is the relative half-width).
struct ChargeLaw {
  ChargeRule rule = ChargeRule::PerUnitArea;
  double qbar = 0.0;
  double spread = 0.0; ///< relative, >= 0; 0: every particle gets q0 exactly
  ChargeSpread kind = ChargeSpread::Normal;
};
/// Throws InvalidArgument for a non-finite qbar or a spread not finite and >= 0.
void validate(const ChargeLaw& law);
/// q0 (1 + spread xi) with xi made from u1, u2 in [0, 1) (Box-Muller for Normal, 2 u1 - 1
/// for Uniform); spread 0 gives chargeFor(rule, qbar, radius, mass) bit for bit.
double chargeFor(const ChargeLaw& law, double radius, double mass, double u1, double u2);
/// The k-th uniform in [0, 1) of the stream `seed` at counter `id` (splitmix64 of a counter,
/// a counter-based generator: a particle's draws depend on (seed, id, k) only, not on the
/// order particles are visited in or the thread count).
double counterUniform(std::uint64_t seed, std::uint64_t id, unsigned k);
/// q_i from the law of particle i's species (laws[species(i)]); the spread's draws are
/// counterUniform(seed, id(i), 0 and 1).
void assignCharges(ParticleStore& store, const std::vector<ChargeLaw>& laws, std::uint64_t seed);

/// Total kinetic energies and momenta: the observables the tests and records use. The
/// energies are exact sums of the particles' 1/2 m v^2 and 1/2 I w^2, rounded once
/// (ExactSum): the same bits in any order of the particles, so that a run spread over
/// processes sums them as one process does (addKineticEnergies).
double translationalKineticEnergy(const ParticleStore& s);
double rotationalKineticEnergy(const ParticleStore& s);
/// Adds the kinetic energies of the particles with counted[i] != 0 (all of them when
/// counted is empty) to the sums: a share of the whole, merged exactly with the others'.
void addKineticEnergies(const ParticleStore& s, std::span<const std::uint8_t> counted,
                        ExactSum& translational, ExactSum& rotational);
Vec3 linearMomentum(const ParticleStore& s);
/// Total angular momentum about the origin: sum r x m v + I w.
Vec3 angularMomentum(const ParticleStore& s);

} // namespace electrodem
