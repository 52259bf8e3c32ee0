#pragma once
// A System spread over MPI ranks by spatial domain decomposition (docs/parallel.md,
// "Distributed stepping"). Each rank owns the particles of its Zoltan subdomain and holds,
// beside them, copies ("ghosts") of the other ranks' particles within the lists' reach of its
// subdomain, all in one store sorted by global id. As the System's ParallelHook it
// - refreshes the ghosts' positions, velocities and spins before every list update (every
//   force evaluation makes one), and rebuilds the lists of all ranks together when one
//   process's lists would rebuild (some particle anywhere moved more than half the skin);
// - between steps, when some particle has moved more than half the halo margin (the lists'
//   skin by default) since the last redistribution, partitions and migrates the particles
//   again, with their contact history, their lists' references and the integrator's
//   per-particle caches;
// - answers the integrators' global questions (is every rank's state finite, the sums of
//   the implicit sweeps' errors in id order).
// An integrator steps the local System as it would the whole one; only the owned
// particles' results are kept.
//
// Why the owned particles get the single process's bits: their list rows, partner order and
// the pair results in them are the single process's, because the local store is in id order,
// the lists rebuild when one process's would, and every partner within a row's reach is
// present (the halo reaches beyond the pair range by the skin and twice the margin, and
// nothing has moved more than the margin since the halo was chosen); the sums are then the
// same sums in the same order. The single process must keep its store in id order too
// ([neighbors] sort_every = 0): a cell reordering changes the order of its sums.
#include "electrodem/integrate/integrator.hpp"
#include "electrodem/parallel/partition.hpp"
#include "electrodem/sim/observables.hpp"
#include "electrodem/sim/snapshot.hpp"
#include "electrodem/system/system.hpp"

#include <mpi.h>

#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

namespace electrodem::parallel {

struct DecompositionOptions {
  PartitionOptions partition;
  /// D [m]: how far a particle may move between two placements of the particles (0: the
  /// lists' smallest skin). The halo reaches range + skin + max(skin, 2 D) beyond each box;
  /// the particles are placed anew (partitioned and migrated) between steps once one has
  /// moved D / 2, and a particle that moves more than D before that stops the run. A larger
  /// D means more ghosts and fewer placements.
  double haloMargin = 0.0;
  /// With haloMargin 0: D starts at the skin and doubles (up to 16 skins) while the
  /// placements that movement forces come within kShortPlacement steps of each other, and
  /// halves back toward the skin when they are kLongPlacement steps apart (fast particles
  /// made Example 4 place its particles every other step). The thresholds are measured: a
  /// placement costs about 25 ms per rank after impact at N = 32000, and the best fixed D
  /// there and on Example 4 placed every 30 to 40 steps (BENCHMARKS.md). The results do not
  /// depend on D.
  bool adaptMargin = true;
  static constexpr std::size_t kShortPlacement = 32, kLongPlacement = 128;
  static constexpr double kMaxMarginSkins = 16.0;
  /// What Zoltan balances: each particle's weight 1 (Count), or 1 plus its partners in the
  /// lists (Pairs: the pair loops' work it brings, counted once per partner).
  enum class Weight { Count, Pairs };
  Weight weight = Weight::Pairs;
  /// A placement calls Zoltan again when the ranks' busy time since the last one was out of
  /// balance, (max over the ranks) / (mean) > rebalanceThreshold, and otherwise keeps the
  /// bisection's cuts, each particle going to the rank whose cell holds it (Rcb only; Hsfc
  /// always partitions). 1: every placement partitions. Insertions and removals keep the cuts.
  double rebalanceThreshold = 1.03;
  /// Each rank's share of the weight in a new partition follows its measured speed (weight
  /// stepped per busy second since the last partition; within 1/2 and 2 times an equal
  /// share): a rank on a slower or busier core gets less. Off by default: with rank 0's core
  /// shared it lowered the steps' imbalance (1.35 to 1.14 on Example 4) but not the whole
  /// run's time (BENCHMARKS.md, "load balance").
  bool speedShares = false;
  /// After this many steps without a placement (a settled bed may never need one), the ranks
  /// compare their busy time as a placement does, and place the particles anew when the
  /// imbalance passes rebalanceThreshold. 0: only at the placements movement forces.
  std::size_t balanceEvery = 500;
  /// The most rows Decomposition::balance() keeps (on rank 0; the others keep none): beyond
  /// it adjacent rows are merged in pairs, so the table spans the whole run in bounded
  /// memory. At least 2.
  std::size_t balanceRows = 1024;
  /// How the particles are held on entry. Replicated: every rank holds the whole set (the
  /// same scenario built on each). Disjoint: each rank holds only its own share, a set up
  /// that never holds the whole (a bed too large for one process): ids unique over the
  /// ranks and increasing on each, the union the whole set, no contact history between
  /// particles of different ranks (a fresh state, or one process's split by the pairs), and
  /// the lists built over each rank's share at the present positions. Either start gives the
  /// same bits.
  enum class Start { Replicated, Disjoint };
  Start start = Start::Replicated;
};

/// The balance over one interval between two placements or balance checks
/// (Decomposition::balance()): the steps, each rank's busy wall seconds (the step less its
/// waits in the decomposition's exchanges and reductions) and owned particles at its end,
/// and what closed it. A long run's rows are merged in pairs (balanceRows): a merged row
/// spans both, its counts summed.
struct BalanceInterval {
  std::size_t firstStep = 0, steps = 0;
  double time = 0.0;         ///< the System's time at the placement or check that ended it [s]
  std::vector<double> busy;  ///< per rank, over the interval [s]
  std::vector<double> owned; ///< per rank, at the interval's end
  double imbalance = 1.0;    ///< max / mean of busy
  /// Placements that ended it (1; 0: a balance check that kept everything where it was),
  /// and of those the ones that called Zoltan.
  std::size_t placements = 1, partitions = 0;
  /// With partitions: each rank's share of the weight asked of Zoltan (sum 1), the last.
  std::vector<double> shares;
};

struct DecompositionStats {
  std::size_t redistributions = 0;   ///< partitions with migration, the first included
  std::size_t listRebuilds = 0;      ///< rebuilds of the lists of all ranks together
  std::size_t exchanges = 0;         ///< ghost refreshes (one per list update)
  std::size_t owned = 0, ghosts = 0; ///< on this rank now
  double margin = 0.0;               ///< D now [m]
  /// Wall seconds on this rank: ghost refreshes (waits included), redistributions, and of
  /// those the rebuild of the lists at their references (System::replaceParticles).
  double exchangeSeconds = 0.0, redistributeSeconds = 0.0, listSeconds = 0.0;
  std::size_t partitions = 0; ///< placements that called Zoltan (the rest kept the cuts)
  std::size_t steps = 0;      ///< steps measured
  double busySeconds = 0.0;   ///< this rank's busy seconds over them (BalanceInterval)
  double waitSeconds = 0.0;   ///< and its waits in the exchanges and reductions
};

class Decomposition final : public ParallelHook {
public:
  /// Spreads `sys` over the ranks of comm. On entry sys holds the same particles, history and
  /// lists on every rank (the same scenario built on each), or with Start::Disjoint each
  /// rank's own share of them, and `integrator` (may be null:
  /// no per-particle caches to carry) is the one that will step it; on return sys holds this
  /// rank's particles and their ghosts, and this object is its parallel hook until destroyed.
  /// Collective. Throws InvalidArgument on every rank for what cannot run distributed: an
  /// all-pairs near field (`[near_field] cutoff = "all_pairs"`, direct or tree: give a
  /// finite cut-off), the implicit scheme's Gauss-Seidel and coloured orderings
  /// (`[integrator] ordering = "jacobi"`), unsorted ids.
  Decomposition(MPI_Comm comm, System& sys, Integrator* integrator = nullptr,
                const DecompositionOptions& options = {});
  ~Decomposition() override;
  Decomposition(const Decomposition&) = delete;
  Decomposition& operator=(const Decomposition&) = delete;

  void beforeStep(System& sys) override;
  void beforeListUpdate(System& sys) override;
  bool owns(std::size_t i) const override { return owned_[i] != 0; }
  bool allProcesses(bool mine) override;
  void reduceSums(std::span<ExactSum> sums) override;

  /// Removes the particles with these ids (each held by some rank; in any order) between
  /// steps, as one process's removal does (sim/run.hpp removeParticles: the lists rebuild at
  /// the present positions, the integrator drops their caches), and places the rest anew.
  /// The same ids on every rank. Collective.
  void removeParticles(Integrator& integ, std::span<const std::uint64_t> ids);
  /// Appends particles between steps with the given ids (above every id held, increasing) as
  /// one process's insertion does (sim/run.hpp addParticles), and places them with their
  /// owners. The same particles on every rank. Collective.
  void addParticles(Integrator& integ, std::span<const ParticleSpec> specs,
                    std::span<const std::uint64_t> ids);
  /// This rank's subdomain boxes (index = rank) from the last partition.
  const std::vector<Box>& boxes() const { return boxes_; }
  const DecompositionStats& stats() const { return stats_; }
  /// One entry per placement that movement forced (the same on every rank).
  /// On rank 0; empty on the others.
  const std::vector<BalanceInterval>& balance() const { return balance_; }
  /// Ends the present step's busy time: what follows until the next step (the run loop's
  /// outputs) is not counted. Called by the run loop's distribution; beginStep() ends it
  /// otherwise.
  void endStep();
  /// The whole state on rank `root` (an empty Snapshot elsewhere), `integ` being the
  /// integrator that steps the local System: what capture() (sim/snapshot.hpp) of one
  /// process holding every particle in id order gives, bit for bit, so that it goes into a
  /// checkpoint as one process's would and resumes on any rank count (restore() into a
  /// System built from the scenario, then a Decomposition). Collective.
  Snapshot capture(const Integrator& integ, int root = 0) const;
  /// This rank's own particles as a piece of the whole state (sim/snapshot.hpp), and in head
  /// the whole state's scalars (the same on every rank): mergePieces(head, every rank's
  /// piece) is capture()'s Snapshot, bit for bit, with no gather (a checkpoint written by
  /// every rank, docs/checkpoint.md "Checkpoints in pieces"). Collective.
  SnapshotPiece capturePiece(const Integrator& integ, Snapshot& head) const;
  /// Every rank's owned particles, sorted by id, on rank `root` (an empty store elsewhere).
  /// Collective.
  ParticleStore gather(int root = 0) const;
  /// The whole state's Observables (sim/observables.hpp observe() of one process holding
  /// every particle, bit for bit: counts and maxima) on rank `root`, each rank counting its
  /// own share and the clusters joined through the particles two ranks hold; a default
  /// Observables elsewhere. Collective; no gather of the state.
  Observables observe(int root = 0) const;
  /// Whether one process's far removal ([domain] far_distance, sim/run.hpp) would remove a
  /// particle now, on every rank: one whose centre is farther than `distance` from each of
  /// `nozzles` (farFromAll of sim/domain.hpp), and with inFlightOnly not attached to a wall
  /// (depositFlags with gap 0 of sim/deposit.hpp: no particle of its group of contacts and
  /// bonds touches or is bonded to one; the groups joined over the ranks as observe() joins
  /// them). Collective; no gather of the state.
  bool anyFarRemovable(std::span<const Vec3> nozzles, double distance, bool inFlightOnly) const;
  /// The whole state's kinetic energies (translational, rotational) on every rank, summed
  /// exactly as one process sums them (translationalKineticEnergy). Collective.
  std::pair<double, double> kineticEnergies() const;
  /// Per local particle: owned by this rank (1) or a ghost (0).
  std::span<const std::uint8_t> ownedMask() const { return owned_; }
  /// Every pair of the contact history as (lower id, higher id) with its entry, sorted, on
  /// rank `root` (empty elsewhere): what a single process holds, for comparison. Collective.
  std::vector<std::pair<std::pair<std::uint64_t, std::uint64_t>, ContactHistory>>
  gatherPairHistory(int root = 0) const;

private:
  /// capture() and capturePiece(): this rank's piece, moved to root when toRoot (then
  /// root's piece is the whole state's, the others' empty). Collective.
  SnapshotPiece packPiece(const Integrator& integ, Snapshot& head, int root, bool toRoot) const;
  /// Partitions and migrates the owned particles with their history, list references and
  /// the integrator's caches, and chooses and copies the ghosts anew.
  /// repartition: call Zoltan (else keep the last cuts where they hold).
  void redistribute(System& sys, bool repartition = true);
  /// Closes the interval since the last placement (collective) and says whether the next
  /// placement repartitions.
  bool closeInterval(const System& sys, bool forced);
  void record(BalanceInterval b);
  /// A placement that movement forces: the margin adapts, the interval closes, the particles
  /// are partitioned (or keep the cuts) and migrate.
  void place(System& sys);
  /// Zoltan's weight per owned particle in local order (empty: equal weights).
  std::vector<double> ownedWeights(const System& sys) const;
  void startStep();
  /// The next partition's shares from the speeds measured since the last one.
  void chooseShares();
  /// A wait in an exchange or reduction: not busy time.
  struct WaitClock {
    Decomposition& d;
    double start;
    explicit WaitClock(Decomposition& dec);
    ~WaitClock();
  };
  void refreshGhosts(System& sys);
  /// The largest distance an owned particle has moved since the last redistribution.
  double maxDisplacement(const System& sys) const;

  MPI_Comm comm_;
  System* sys_;
  Integrator* integrator_;
  DecompositionOptions options_;
  int rank_ = 0, ranks_ = 1;
  double skin_ = 0.0;        ///< the smallest of the lists' skins
  double margin_ = 0.0;      ///< D of DecompositionOptions::haloMargin
  double marginSkins_ = 1.0; ///< automatic D in skins (adaptMargin)
  std::size_t stepsSincePlacement_ = 0;
  std::size_t stepsSinceBalance_ = 0; ///< since the last placement or balance check
  std::vector<std::uint8_t> owned_;   ///< per local particle
  std::vector<Vec3> placed_; ///< per local particle: its unwrapped centre at the redistribution
  std::vector<Box> boxes_;
  std::vector<Box> cells_; ///< the last bisection's cells, unclipped (Partition::cells)
  bool inStep_ = false;
  double stepStart_ = 0.0, stepWait_ = 0.0;
  double intervalBusy_ = 0.0;
  std::size_t intervalSteps_ = 0, intervalFirst_ = 0;
  std::vector<BalanceInterval> balance_;
  /// Per rank since the last partition: weight times steps, and busy seconds (speedShares).
  std::vector<double> workSince_, busySince_;
  std::vector<double> shares_; ///< the next partition's part sizes (empty: equal)
  /// The ghost exchange: local owned indices to send, grouped by rank, with counts; the
  /// local index of each received ghost in arrival order, with counts.
  std::vector<std::size_t> sendIndex_, recvIndex_;
  std::vector<std::size_t> sendCount_, recvCount_;
  std::vector<Vec3> sendBuffer_, recvBuffer_; ///< the refresh's x, v, w per ghost (kept)
  DecompositionStats stats_;
};

} // namespace electrodem::parallel
