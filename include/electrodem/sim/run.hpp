#pragma once
// Advancing a system to a given time, landing on it exactly (§12.10), and the run loop that
// every front end shares: the stepping schedule (frames, series rows, checkpoints),
// the [domain] checks and removal, the last good state and what a numerical failure leaves.
// No I/O: what is written, and where, is the observers' business (electrodem/driver).
#include "electrodem/integrate/integrator.hpp"
#include "electrodem/sim/charging.hpp"
#include "electrodem/sim/diagnose.hpp"
#include "electrodem/sim/feed.hpp"
#include "electrodem/sim/impacts.hpp"
#include "electrodem/sim/observables.hpp"
#include "electrodem/sim/snapshot.hpp"
#include "electrodem/system/system.hpp"

#include <chrono>
#include <cstdint>
#include <exception>
#include <functional>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace electrodem {

using StepObserver = std::function<void(const System&, const StepRecord&)>;

/// Removes particles between steps from the System (System::removeParticles) and tells the
/// integrator (Integrator::particlesRemoved); returns the removed indices, sorted.
/// Reorders the System's particles (System::reorderParticles: the particle at order[k] moves
/// to k) and tells the integrator (Integrator::particlesReordered).
void reorderParticles(System& sys, Integrator& integrator, std::span<const std::size_t> order);
/// Reorders them by cell (cellOrder of neighbor/cell_order.hpp, cells of sortCellSize()).
void sortByCell(System& sys, Integrator& integrator);

std::vector<std::size_t> removeParticles(System& sys, Integrator& integrator,
                                         std::span<const std::size_t> indices);

/// Appends particles between steps to the System (System::addParticles) and tells the
/// integrator (Integrator::particlesAdded); returns the index of the first new one.
std::size_t addParticles(System& sys, Integrator& integrator, std::span<const ParticleSpec> specs,
                         std::span<const std::uint64_t> ids = {});

/// Steps until sys.time() == tEnd; calls observer after every accepted step.
/// Returns the number of accepted steps.
std::size_t advanceTo(System& sys, Integrator& integrator, double tEnd,
                      const StepObserver& observer = {});

/// The time of frame k: k times the interval in decimal, the interval read as its shortest
/// round-tripping decimal (the digits of the scenario's value, 0.1), rounded once to the
/// nearest double, so frame 3 of 0.1 is 0.3 (k * 0.1 in binary is 0.30000000000000004).
/// Exactly interval for k = 1, increasing in k, within two ulps of k * interval. An interval
/// of more than 15 significant digits (DBL_DIG: a quotient such as the default duration / 7,
/// not a decimal anyone wrote) and a product beyond the doubles give k * interval.
double outputTime(std::size_t k, double interval);

/// When a RunLoop observes what.
struct RunSchedule {
  double duration = 0.0;       ///< the end time [s]
  double outputInterval = 0.0; ///< frames at outputTime(k, outputInterval), and at duration [s]
  std::size_t seriesEvery = 1; ///< a series row (and the overlap check) every N-th step
  /// The store is reordered by cell (cellOrder) after every sortEvery-th step (0: never;
  /// [neighbors] sort_every).
  std::size_t sortEvery = 0;
  /// Periodic checkpoints: at each multiple of checkpointSimSeconds of simulated time, and/or
  /// when checkpointWallSeconds of wall time passed since the last one (0: none).
  double checkpointSimSeconds = 0.0, checkpointWallSeconds = 0.0;
  const DomainBox* domain = nullptr; ///< [domain] (none: no bound); must outlive the RunLoop
  /// [[feed]]: the particle sources (none: null); must outlive the RunLoop, which draws from
  /// them after every accepted step (their states are its to advance and rewind).
  std::vector<Feed>* feeds = nullptr;
  /// [charging] and the grounded walls' decay: the charges advanced after every accepted
  /// step (none: null, or charges that never change); must outlive the RunLoop.
  const ChargingModel* charging = nullptr;
};

/// The run's counters: what a checkpoint saves beside the state, and what a numerical
/// failure rolls back to with the last good state.
struct RunCounters {
  std::size_t steps = 0, restarts = 0; ///< accepted steps and rejected attempts, whole run
  std::size_t seriesRows = 0;          ///< series rows observed so far
  bool warnedEps = false;              ///< the overlap warning was given
  /// Particles removed for leaving the domain, cumulative over the run's parts (as LAMMPS'
  /// thermo_modify lost ignore counts them: each particle once), and the first ones' ids
  /// (at most kLostIdsKept of sim/domain.hpp).
  std::uint64_t lost = 0;
  std::vector<std::uint64_t> lostIds;
  /// Of those, the particles removed far from the print ([domain] far_distance).
  std::uint64_t lostFar = 0;
};

/// What a process reports of the piece of a checkpoint it wrote (RunObservers::checkpointPiece).
struct PieceDigest {
  std::uint64_t bytes = 0, hash = 0; ///< the file's length and FNV-1a hash
  std::uint8_t written = 0;          ///< 0: it could not be written
};

/// The observers of a RunLoop. Each is called at most once per step (none in the force loops);
/// any may be empty. An exception thrown by one (an output error) ends advance() with it.
struct RunObservers {
  /// After every accepted step, once the counters count it (a progress line). Distributed,
  /// the System is older than the step unless RunLoop::stateCurrent() (a step that changes
  /// no particle brings the whole state up to date only when an output needs it).
  std::function<void(const System&, const StepRecord&)> step;
  /// Distributed, at a step that did not bring the whole state up to date: the step's impacts,
  /// found by the processes (RunDistribution::impacts), for ImpactRecorder::record().
  std::function<void(std::span<const Impact>)> impacts;
  /// Every seriesEvery-th step: the step's number, record and observables, the lost count.
  std::function<void(std::size_t step, const StepRecord&, const Observables&, std::uint64_t lost)>
      seriesRow;
  /// A frame is due at sys.time(): index 0 is the initial state, the last one t = duration.
  std::function<void(const System&, std::size_t index)> frame;
  /// A periodic checkpoint is due (after the step's series row, so that the checkpoint
  /// holds it). Failing to write one need not end the run: the observer decides.
  std::function<void(const System&)> checkpoint;
  /// Distributed, a periodic checkpoint written in pieces (when both are set, on every
  /// process): checkpointPiece writes this process's piece of the state after the counted
  /// step and returns its digest (throws, or written = 0: not written; it says why);
  /// checkpointPieces, on the observing process, then writes the checkpoint of the whole
  /// state's scalars (head) that lists every process's piece (digests in rank order).
  std::function<PieceDigest(const SnapshotPiece&)> checkpointPiece;
  std::function<void(const Snapshot& head, std::span<const PieceDigest>)> checkpointPieces;
  /// A warning (the largest acting overlap above 0.5), once per run.
  std::function<void(const std::string&)> warning;
  /// Particles were removed: they left the domain (on_exit = "remove"; far = false) or were
  /// far from the print (far_distance; far = true). Their ids; the counters count them.
  std::function<void(std::span<const std::uint64_t> ids, bool far)> removed;
  /// Polled after every step's series row: true stops the run there (a signal, Python's
  /// KeyboardInterrupt); advance() returns Outcome::Stopped.
  std::function<bool()> stopRequested;
  /// The outputs' position to keep with the last good state (e.g. the series' length), and
  /// the rewind to it when a failure restores that state.
  std::function<std::size_t()> mark;
  std::function<void(std::size_t mark, const RunCounters&)> rewound;
  /// Wall seconds of the run so far (wall-time checkpoints); empty: since construction.
  std::function<double()> wall;
};

/// What the observing process decided after a step of a run spread over processes, for all
/// of them: the particles removed (ids, in the order the single process removed them) and
/// added (with their ids), a failure found on the whole state (a particle outside an erroring
/// [domain]), a stop request, an observer's exception.
struct StepDecision {
  std::vector<std::uint64_t> removed;
  std::vector<ParticleSpec> added;
  std::vector<std::uint64_t> addedIds;
  bool failed = false; ///< a SolverError with `kind` and `message`
  FailureKind kind = FailureKind::NonFinite;
  std::string message;
  bool stop = false;       ///< stopRequested() said so
  bool abort = false;      ///< an observer threw on the observing process
  bool checkpoint = false; ///< a periodic checkpoint is due
  bool keep = false;       ///< the kept copy is due (every process's piece)
  bool changes() const { return !removed.empty() || !added.empty(); }
};

/// A run spread over processes (parallel::DistributedRun implements it; docs/parallel.md
/// "Running distributed"). Every process steps its local System; one process, the observing
/// one, also holds the whole state, on which the run loop applies the single process's logic
/// (removal, feeds, the [domain] check, the observers), and passes its decisions on.
class RunDistribution {
public:
  virtual ~RunDistribution() = default;
  /// Whether this process observes (holds the whole state and calls the observers).
  virtual bool observes() const = 0;
  /// Brings the whole state up to date with every process's particles (collective) and
  /// returns it; on a process that does not observe, the local System. exact: as one
  /// process holds it, its lists built as that process's were (what a checkpoint or the kept
  /// copy captures); otherwise the motion, history and integrator state, with lists valid
  /// for the positions (restoreMotion: what the observables, frames and metrics read).
  virtual System& refresh(bool exact) = 0;
  virtual System& whole() = 0;
  virtual Integrator& wholeIntegrator() = 0;
  /// Ends this process's step without bringing the whole state up to date: a step that
  /// changes no particle and whose observers need only what the processes reduce below.
  virtual void skipRefresh() = 0;
  /// The whole state's kinetic energies (translational, rotational), summed exactly as one
  /// process sums them, on every process. Collective.
  virtual std::pair<double, double> kineticEnergies() = 0;
  /// The whole state's observables (observe() of one process, bit for bit) on the observing
  /// process. Collective.
  virtual Observables observe() = 0;
  /// The wall contacts of the step among every process's own particles that it had not
  /// reported before, as impacts (ImpactRecorder::observe), on the observing process in id
  /// order: one process's impacts of the step once ImpactRecorder::record() drops those
  /// already recorded. Collective.
  virtual std::vector<Impact> impacts() = 0;
  /// Whether the centre of some process's own particle is outside box (DomainBox::contains),
  /// on every process. Collective.
  virtual bool anyOutside(const DomainBox& box) = 0;
  /// Whether the far removal would remove a particle of some process now
  /// (Decomposition::anyFarRemovable), on every process. Collective.
  virtual bool anyFarRemovable(std::span<const Vec3> nozzles, double distance,
                               bool inFlightOnly) = 0;
  /// The centres and radii of every process's own particles that may block one of the exits
  /// (ExitReach::mayBlock, by the nearest image along the periodic axes of box), in id order,
  /// on the observing process (empty elsewhere). Collective.
  virtual void gatherNearExits(std::span<const ExitReach> exits, const PeriodicBox& box,
                               std::vector<Vec3>& centres, std::vector<double>& radii) = 0;
  /// The id one process holding the whole state gives its next particle
  /// (ParticleStore::nextId), on every process.
  virtual std::uint64_t nextId() const = 0;
  /// This process's own particles as a piece of the whole state, and in head the whole
  /// state's scalars (Decomposition::capturePiece). Collective.
  virtual SnapshotPiece capturePiece(Snapshot& head) = 0;
  /// The Snapshot of every process's piece (mergePieces with head's scalars) on the observing
  /// process (empty elsewhere). Collective.
  virtual Snapshot gatherPieces(const SnapshotPiece& mine, Snapshot head) = 0;
  /// Every process's digest, in rank order, on the observing process (empty elsewhere).
  /// Collective.
  virtual std::vector<PieceDigest> gatherDigests(const PieceDigest& mine) = 0;
  /// The observing process's decision, on every process (collective).
  virtual void share(StepDecision& d) = 0;
  /// Applies a decision's removals and insertions to the local System (collective).
  virtual void apply(const StepDecision& d) = 0;
  /// What the distribution cost this process so far, one line (for the log).
  virtual std::string costs() const = 0;
  /// The load balance over the run so far as CSV text (balance.csv), on the observing
  /// process; empty when there is nothing to tell.
  virtual std::string balanceTable() const { return {}; }
};

/// Thrown on the processes of a distributed run that do not observe when an observer failed
/// on the observing one: the run ends there, with the observing process's report.
struct PeerAbort : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// The run loop: advances a System frame by frame to the schedule's duration, landing on
/// every frame time, and calls the observers for frames, series rows and checkpoints.
///
/// The last good state: the implicit scheme undoes a failed attempt itself, so its state at
/// a failure is the last accepted one; velocity Verlet updates in place, and a particle
/// leaving the [domain] is found only after its step was accepted: for those a copy of the
/// state (with the counters and the observers' mark) is kept every kKeepEvery steps, at
/// every frame and after every removal (restore() cannot bring removed particles back), and
/// restored on a numerical failure. A copy costs a small fraction of kKeepEvery steps (a
/// capture copies the state and sorts the contact history). Distributed, each process keeps
/// its piece (RunDistribution::capturePiece), put together only when a failure restores it.
///
/// After each accepted step [t0, t1], in this order: particles outside a removing domain go
/// (and `removed` is called), every farEvery-th step those far from every nozzle
/// ([domain] far_distance; `removed` again), each feed inserts the particles due over [t0, t1) at
/// the nozzle's position at t1 (Feed::draw, addParticles), a particle outside an erroring domain is
/// a numerical failure, the counters count the step, `step`, the series row (every seriesEvery-th
/// step) with the overlap warning, `stopRequested`, a due checkpoint, the kept copy.
class RunLoop {
public:
  static constexpr std::size_t kKeepEvery = 50;
  enum class Outcome { Finished, Failed, Stopped };
  /// What a numerical failure left.
  struct Failure {
    Diagnosis diagnosis; ///< of the state the failure left (before the restore)
    std::string report;  ///< failureReport(diagnosis, the solver's message)
    bool restoredKept;   ///< the kept copy was restored (else: the last accepted state)
  };

  /// counters, framesWritten and lastFrameTime continue a resumed run (a fresh run: none
  /// written). Takes the first kept copy (observers.mark is called) and checks a resumed
  /// state against an erroring domain (throws SolverError, as a step would).
  /// distribution (null: one process) spreads the run over processes: sys and integrator
  /// are then the local ones, the observers run on the observing process only and see the
  /// whole state, and [neighbors] sort_every is not applied (the stores stay in id order).
  RunLoop(System& sys, Integrator& integrator, RunSchedule schedule, RunObservers observers,
          RunCounters counters = {}, std::size_t framesWritten = 0, double lastFrameTime = 0.0,
          RunDistribution* distribution = nullptr);

  /// Runs until the frame at the duration is written, a numerical failure (the kept state
  /// restored, failure() says what happened) or a stop request. Exceptions of the observers
  /// pass through.
  Outcome advance();

  const RunCounters& counters() const { return counters_; }
  double lastDt() const { return lastDt_; } ///< the last accepted step's size (0: none yet)
  std::size_t frames() const { return frames_; }
  bool keepsCopies() const { return lastGood_.has_value(); }
  const std::optional<Failure>& failure() const { return failure_; }
  const RunSchedule& schedule() const { return schedule_; }
  /// Whether the System the observers see holds the present state: always on one process;
  /// distributed, after a step that brought the whole state up to date (RunObservers::step).
  bool stateCurrent() const { return wholeCurrent_; }

private:
  struct Kept {
    Snapshot state;
    RunCounters counters;
    std::size_t mark;
    std::vector<FeedState> feeds;
  };
  void afterStep(const StepRecord& rec);
  void afterDistributedStep(const StepRecord& local);
  /// Distributed, a step that removes no particle: the energies, observables and impacts
  /// reduced over the processes, the feeds drawn against the particles near their exits, the
  /// whole state left as it was.
  void afterReducedStep(const StepRecord& local);
  /// Whether the step's run logic reads every particle (a [domain] that some particle has
  /// left: its removal or failure; a far_distance step that removes a particle), or an
  /// observer does (no distributed impacts): the same on every process (collective).
  bool needsWholeState();
  /// Distributed, a step that removed nothing: the feeds' insertions (collective).
  void feedReduced(double t0);
  /// The end of a distributed step once its decision is shared: failures rethrown, the
  /// whole state made exact for a checkpoint, the kept copy or a stop.
  void finishDistributedStep(std::exception_ptr error);
  /// The observing process's observers of a distributed step: a stop request or an
  /// observer's exception (returned, to rethrow once shared) goes into the step's decision.
  std::exception_ptr observeForAll(const std::function<void()>& observers);
  /// Distributed: a due checkpoint written in pieces by every process (collective).
  void checkpointInPieces();
  /// Distributed: the whole state up to date (collective), before an output that reads it.
  void refreshWhole(bool exact);
  /// After a step, the single process's changes: removal, feeds, the [domain] check;
  /// whether particles were removed.
  bool changeParticles(const StepRecord& rec);
  void countStep(const StepRecord& rec);
  /// The observers of a counted step, a stop request (throws StopRequested), a due
  /// checkpoint and the kept copy.
  void observeStep(const StepRecord& rec, bool removed, const Observables* reduced = nullptr);
  /// The System the run's logic and the observers see: the whole one when distributed.
  System& target() { return dist_ ? dist_->whole() : sys_; }
  Integrator& targetIntegrator() { return dist_ ? dist_->wholeIntegrator() : integ_; }
  bool observing() const { return !dist_ || dist_->observes(); }
  bool removeLeavers();
  bool removeFar();
  bool remove(std::vector<std::size_t> gone, bool far);
  void feed(double t0);
  void keep();
  double wall() const;
  double nextCheckpointTime(double t) const;
  void frame();

  System& sys_;
  Integrator& integ_;
  RunSchedule schedule_;
  RunObservers obs_;
  RunCounters counters_;
  std::size_t frames_;
  double lastFrameTime_;
  double lastDt_ = 0.0;
  double nextCkTime_ = 0.0, lastCkWall_ = 0.0;
  bool removing_ = false, farRemoving_ = false;
  std::chrono::steady_clock::time_point wallStart_;
  std::optional<Kept> lastGood_;
  std::optional<Failure> failure_;
  RunDistribution* dist_ = nullptr;
  StepDecision decision_; ///< distributed: what the observing process decides after a step
  /// Distributed: the checkpoint and the kept copy that observeStep() found due, taken once
  /// the whole state is exact (after the step's decision).
  bool keepsCopies_ = false; ///< the kept copy is taken (a [domain], or Verlet)
  /// Distributed: this process's piece of the kept copy (lastGood_ holds the scalars).
  SnapshotPiece keptPiece_;
  bool wholeCurrent_ = true; ///< distributed: the whole state is the present one
};

} // namespace electrodem
