#pragma once
// Numerical failure reports (issue #5): what the state of a failed run says about the
// failure. The core integrators throw SolverError with what they saw (dt, floor, error); the
// run layer adds what the state shows (non-finite particles, the deepest overlaps, the fastest
// particle, a particle outside the scenario's domain) and a likely-cause sentence. No I/O.
#include "electrodem/core/error.hpp"
#include "electrodem/core/vec3.hpp"

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace electrodem {

class System;
class ParticleStore;

/// The axis-aligned box every particle centre must stay in ([domain] of a scenario): a centre
/// outside [lo, hi] (or non-finite) after an accepted step is a numerical failure.
struct DomainBox {
  Vec3 lo, hi;
  bool contains(const Vec3& r) const {
    return r.x >= lo.x && r.x <= hi.x && r.y >= lo.y && r.y <= hi.y && r.z >= lo.z && r.z <= hi.z;
  }
};

/// The lowest id of a particle whose centre is outside box (none: all inside).
std::optional<std::size_t> firstOutside(const ParticleStore& particles, const DomainBox& box);

/// Throws SolverError (FailureKind::LeftDomain) naming the first particle outside box, its
/// position, velocity and the time; does nothing when every centre is inside.
void checkDomain(const System& sys, const DomainBox& box);

struct NonFiniteParticle {
  std::size_t id = 0;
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

struct Diagnosis {
  FailureKind kind = FailureKind::Unspecified;
  double time = 0.0;
  std::vector<NonFiniteParticle> nonFinite; ///< every particle with a NaN or Inf, by id
  std::vector<Overlap> overlaps;            ///< the deepest (up to 3), deepest first
  std::optional<Approach> nextContact;      ///< the soonest contact to form (within 2 R_max)
  std::optional<std::size_t> fastest;       ///< the particle with the largest finite speed
  double fastestSpeed = 0.0;
  std::optional<std::size_t> outside; ///< first particle outside the domain (when one given)
  /// "particles 17 and 1203 overlap by 60% of the smaller radius; the fastest, 5, moves at
  /// 3.2 m/s" (what the state shows, empty when nothing stands out).
  std::string findings;
  /// The likely cause, one sentence ending in a full stop.
  std::string cause;
};

/// Looks at sys as the failure left it (or, better, at the last accepted state). kind is the
/// SolverError's; Unspecified is classified from the state (non-finite values, a particle
/// outside domain). Overlaps are found by binning, O(N), independent of the interaction lists.
Diagnosis diagnose(const System& sys, FailureKind kind, const DomainBox* domain = nullptr);

/// "numerical failure at t = T s: <solver message>; <findings>. Likely cause: <cause>"
std::string failureReport(const Diagnosis& d, const std::string& solverMessage);

} // namespace electrodem
