#pragma once
// Structure-of-arrays particle storage (MODEL.md §1).
#include "electrodem/core/vec3.hpp"

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace electrodem {

class SpeciesTable;

/// Description of one particle to add; mass and inertia are derived (MODEL.md §1).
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

/// Particle state in structure-of-arrays form, double precision.
/// Positions, velocities and spins are the integrated state; the rest is per-particle data.
class ParticleStore {
public:
  /// Validates the spec (radius > 0, mass > 0, finite state, sign = +-1, species known)
  /// and appends it. Throws InvalidArgument naming the bad value.
  std::size_t add(const ParticleSpec& spec, const SpeciesTable& species);
  void reserve(std::size_t n);
  std::size_t size() const { return radius_.size(); }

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

private:
  std::vector<Vec3> position_, velocity_, angularVelocity_;
  std::vector<double> radius_, mass_, inertia_, charge_, temperature_;
  std::vector<std::int8_t> sign_;
  std::vector<std::uint32_t> species_;
};

/// How q_i follows from a scalar qbar (MODEL.md §5).
enum class ChargeRule { PerParticle, PerUnitMass, PerUnitArea };
/// Sets q_i = qbar (PerParticle), qbar m_i (PerUnitMass) or qbar 4 pi R_i^2 (PerUnitArea).
void assignCharges(ParticleStore& store, ChargeRule rule, double qbar);

/// Total kinetic energies and momenta: the observables the tests and records use.
double translationalKineticEnergy(const ParticleStore& s);
double rotationalKineticEnergy(const ParticleStore& s);
Vec3 linearMomentum(const ParticleStore& s);
/// Total angular momentum about the origin: sum r x m v + I w.
Vec3 angularMomentum(const ParticleStore& s);

} // namespace electrodem
