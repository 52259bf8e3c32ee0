#pragma once
// A particle source over time ([[feed]], docs/printing.md): a nozzle on a path
// (sim/nozzle_path.hpp) whose exit (a disk or a rectangle) emits particles of its members
// at a count rate each, from `start` to `stop`. No I/O.
//
// Per step [t0, t1): each member's count is rate x (the part of [t0, t1) inside
// [start, stop)) plus the fraction carried from the steps before, rounded down; the rest is
// carried. Each requested particle gets a centre uniform on the exit at the nozzle's
// position at t1 (the run loop inserts after the step [t0, t1]), a speed uniform in [speed -
// spread, speed + spread] along a direction uniform in solid angle within the cone of half-angle
// coneAngle about the axis, plus the nozzle's own velocity if addNozzleVelocity; the charge of the
// [charge] rule (chargeFor). A candidate that overlaps a particle, a wall or a particle inserted
// before it is drawn again, up to maxAttempts times; then it counts as a shortfall, never silently
// dropped. A member's count beyond what its exit can hold at once (exitCapacity) counts as a
// shortfall without a draw, so that a step draws at most maxAttempts x exitCapacity candidates
// per member, whatever the rate; the counts are kept in double and the counters saturate.
#include "electrodem/core/vec3.hpp"
#include "electrodem/geometry/periodic_box.hpp"
#include "electrodem/geometry/wall.hpp"
#include "electrodem/sim/nozzle_path.hpp"
#include "electrodem/state/particles.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace electrodem {

class SpeciesTable;

/// One species of a feed: its particles' radius, their count rate and sign c_i.
struct FeedMember {
  std::uint32_t species = 0;
  double radius = 0.0;    ///< [m]
  double countRate = 0.0; ///< particles per second [1/s]
  int sign = +1;
};

/// The count rate that carries massRate [kg/s] in spheres of radius R and density rho
/// (docs/model.md §1: m = rho (4/3) pi R^3).
double countRateOfMassRate(double massRate, double density, double radius);

struct FeedParams {
  NozzlePath path;
  enum class Exit { Disk, Rectangle };
  Exit exit = Exit::Disk;
  double exitRadius = 0.0; ///< Disk [m]
  /// Rectangle: side lengths along e1 and e2 of exitBasis() [m].
  double exitSizeA = 0.0, exitSizeB = 0.0;
  Vec3 axis{0.0, 0.0, -1.0}; ///< the exit velocity's mean direction (normalised on use)
  double speed = 0.0;        ///< mean exit speed [m/s]
  double speedSpread = 0.0;  ///< half-width of the uniform speed distribution [m/s]
  double coneAngle = 0.0;    ///< half-angle of the velocity cone [rad], in [0, pi/2]
  bool addNozzleVelocity = false;
  double start = 0.0, stop = 0.0; ///< [s]; stop may be inf (never)
  std::size_t maxAttempts = 100;
  ChargeRule chargeRule = ChargeRule::PerUnitArea;
  double qbar = 0.0;
  /// Per species id: the charge law of that species' particles,
  /// spread drawn from this feed's stream; empty: chargeRule and qbar for every member.
  std::vector<ChargeLaw> speciesCharge;
  double temperature = 300.0; ///< Theta_i of inserted particles [K]
  std::uint64_t seed = 1;
  std::vector<FeedMember> members;
};

/// Two unit vectors spanning the plane normal to `axis`: e1 is the projection of x (of y
/// when the axis is along x) onto it, e2 = axis x e1.
void exitBasis(const Vec3& axis, Vec3& e1, Vec3& e2);

/// What a feed carries from step to step: with it restored, the next insertion gives the
/// same bits as without the interruption (checkpoints).
struct FeedState {
  std::uint64_t rng = 0;         ///< the splitmix64 counter
  std::vector<double> remainder; ///< per member: the fraction of a particle carried
  std::uint64_t requested = 0, inserted = 0, shortfall = 0; ///< whole run
  std::vector<std::uint64_t> insertedBy; ///< per member: inserted over the whole run
};

/// One step's insertion.
struct FeedBatch {
  std::vector<ParticleSpec> particles;
  std::uint64_t requested = 0, shortfall = 0;
  std::uint64_t attempts = 0; ///< candidate draws in all
};

/// The exit of a draw: its centre at the step's end and its reach, the exit's extent plus
/// the largest member's radius [m].
struct ExitReach {
  Vec3 centre;
  double reach = 0.0;
  /// Whether a particle centred at x with radius r may block a candidate: its centre within
  /// reach + r of the exit's centre (by the nearest image along the periodic axes of box;
  /// null: none).
  bool mayBlock(const Vec3& x, double r, const PeriodicBox* box = nullptr) const;
};

class Feed {
public:
  /// Validates the parameters against the species (InvalidArgument naming the bad value).
  Feed(FeedParams params, const SpeciesTable& species);

  /// The particles due over [t0, t1), to insert at t1 into a system holding `existing` and
  /// `walls` (at their current positions); the counters in state() are updated. Along the
  /// periodic axes of `box` (null: none) the candidates are wrapped into the box and tested
  /// against the nearest image of every particle (a long print on a periodic substrate).
  FeedBatch draw(double t0, double t1, const ParticleStore& existing, std::span<const Wall> walls,
                 const PeriodicBox* box = nullptr);
  /// draw() against the particles given by their centres and radii alone (the same length):
  /// every particle that may block the exit at t1 (exitReach(t1).mayBlock()) must be among
  /// them, the others and the order do not matter. A run spread over processes gathers only
  /// those.
  FeedBatch draw(double t0, double t1, std::span<const Vec3> positions,
                 std::span<const double> radii, std::span<const Wall> walls,
                 const PeriodicBox* box = nullptr);
  /// Where the draw whose step ends at t1 can be blocked (a draw tests only those particles).
  ExitReach exitReach(double t1) const;
  /// True when draw(t0, t1, ...) requests no particle and changes no state: [t0, t1) is
  /// outside [start, stop) (the carried fractions are below 1 between steps). A run spread
  /// over processes skips the draw's exchanges then.
  bool drawsNothing(double t0, double t1) const;

  const FeedParams& params() const { return params_; }
  const FeedState& state() const { return state_; }
  /// Throws InvalidArgument when the state is not of this feed (member count).
  void restore(const FeedState& st);
  Vec3 nozzlePosition(double t) const { return params_.path.position(t); }
  /// Member m's particle mass, rho (4/3) pi R^3 [kg] (what ParticleStore::add derives).
  double memberMass(std::size_t m) const;
  /// The most spheres of member m one step can place: (R + r)^2 / r^2 for a disk of radius
  /// R, (a + 2r)(b + 2r) / (pi r^2) for a rectangle, at least 1 (their equatorial discs are
  /// disjoint and within the exit grown by r).
  double exitCapacity(std::size_t m) const;

private:
  /// The part of [t0, t1) inside [start, stop) [s].
  double openDuring(double t0, double t1) const;
  double uniform(); ///< [0, 1), portable (splitmix64)
  Vec3 exitPoint();
  Vec3 exitVelocity(double t);

  FeedParams params_;
  std::vector<double> density_; ///< per member, for the charge rule's mass
  Vec3 e1_, e2_, axis_;
  FeedState state_;
};

/// The feed of the deposit metrics (docs/analysis.md "Mass fractions"): per species the mass
/// `initial` (of the run's initial particles) plus what `feeds` inserted so far.
std::vector<double> fedMass(std::vector<double> initial, std::span<const Feed> feeds);

} // namespace electrodem
