#pragma once
// Numerical failure reports: what the state of a failed run says about the
// failure. The core integrators throw SolverError with what they saw (dt, floor, error); the
// run layer adds what the state shows (non-finite particles, the deepest overlaps, the fastest
// particle, a particle outside the scenario's domain) and a likely-cause sentence. No I/O.
#include "electrodem/core/error.hpp"
#include "electrodem/core/vec3.hpp"
#include "electrodem/sim/domain.hpp"

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace electrodem {

class System;
class ParticleStore;

/// Throws SolverError (FailureKind::LeftDomain) naming (by id) the first particle outside box, its
/// position, velocity and the time; does nothing when every centre is inside.
void checkDomain(const System& sys, const DomainBox& box);
/// checkDomain() of particles at `time` (particles inserted between steps, checked alone).
void checkDomain(const ParticleStore& particles, double time, const DomainBox& box);

// The fields below hold particle indices (into the store as diagnosed); the texts name the
// particles by their ids (ParticleStore::id).
struct NonFiniteParticle {
  std::size_t id = 0;     ///< the particle's index
  std::string quantities; ///< "position", "velocity, angular velocity", ...
};

/// Two particles (j == wallNone: particle i and wall `wall`) overlapping by `fraction` of the
/// smaller radius (of the particle's radius for a wall).
struct Overlap {
  static constexpr std::size_t wallNone = static_cast<std::size_t>(-1);
  std::size_t i = 0, j = wallNone, wall = 0;
  double fraction = 0.0;
  bool isWall() const { return j == wallNone; }
};

/// The pair (j == Overlap::wallNone: particle i and wall `wall`) that, not yet touching, would
/// touch first at the current velocities: a failed step's trial positions are undone, so the
/// contact that made it fail shows here, not among the overlaps.
struct Approach {
  std::size_t i = 0, j = Overlap::wallNone, wall = 0;
  double timeToContact = 0.0; ///< gap / closing speed [s]
  double closingSpeed = 0.0;  ///< [m/s]
  bool isWall() const { return j == Overlap::wallNone; }
};

/// The largest acceleration a body force or field gives one particle (gravity, the electric
/// or magnetic field, gas drag, the near field of a close neighbour), when it is more than
/// a step can carry: not finite, or a * dt^2 above the smallest radius.
struct BodyForce {
  std::size_t i = 0; ///< the particle
  std::size_t j = 0; ///< the near field's partner (source == NearField)
  enum class Source {
    Gravity,
    Electric,
    Magnetic,
    Drag,
    NearField,
    Coulomb ///< [coulomb]: the other charges and the grounded substrate's images
  } source = Source::Gravity;
  double force = 0.0;        ///< |F| [N] (inf or NaN: not finite)
  double acceleration = 0.0; ///< |F| / m_i [m/s^2]
  /// The particle is outside the field's region: the force it would feel where the field
  /// acts (Electric only), the field at its strongest.
  bool whereItActs = false;
};

struct Diagnosis {
  FailureKind kind = FailureKind::Unspecified;
  double time = 0.0;
  std::vector<NonFiniteParticle> nonFinite; ///< every particle with a NaN or Inf, by index
  std::vector<Overlap> overlaps;            ///< the deepest (up to 3), deepest first
  std::optional<Approach> nextContact;      ///< the soonest contact to form (within 2 R_max)
  std::optional<std::size_t> fastest;       ///< the particle with the largest finite speed
  double fastestSpeed = 0.0;
  std::optional<std::size_t> outside; ///< first particle outside the domain (when one given)
  std::optional<BodyForce> bodyForce; ///< a body force no step can carry (then the cause)
  /// bodyForce was ranked at the last good state (rankAtLastGoodState): its indices are
  /// those of that state's store.
  bool bodyForceAtKept = false;
  /// "particles 17 and 1203 overlap by 60% of the smaller radius; the fastest, 5, moves at
  /// 3.2 m/s" (what the state shows, empty when nothing stands out).
  std::string findings;
  /// The likely cause, one sentence ending in a full stop.
  std::string cause;
};

/// Looks at sys as the failure left it (or, better, at the last accepted state). kind is the
/// SolverError's; Unspecified is classified from the state (non-finite values, a particle
/// outside domain). Overlaps are found by binning, O(N), independent of the interaction lists.
///
/// Body forces and fields are tested first: a non-finite one, or an acceleration a with
/// a dt^2 above the smallest radius (dt: the step the failure was at; 0: the default step
/// floor StepControlParams::dtMin, 1e-14 s), is named as the likely cause with its numbers (the
/// field, the charge, the mass, the near-field measures), whatever the contacts show:
/// E = 1e300 at t = 0 was blamed on "the contact about to form".
Diagnosis diagnose(const System& sys, FailureKind kind, const DomainBox* domain = nullptr,
                   double dt = 0.0);

/// Ranks the body forces again at `kept`, the last good state the run went back to after the
/// failure diagnosed in d: the forces of a blown-up state are the blow-up's consequences (a
/// particle at 6e16 m/s feels an absurd drag), those of the state before it its causes. When
/// one is excessive at kept it becomes d's likely cause, named with that state's time; else d
/// is left as it is. The findings still describe the failed state.
void rankAtLastGoodState(Diagnosis& d, const System& kept, double dt);

/// "numerical failure at t = T s: <solver message>; <findings>. Likely cause: <cause>"
std::string failureReport(const Diagnosis& d, const std::string& solverMessage);

} // namespace electrodem
