#pragma once
// A run loop spread over MPI ranks (docs/parallel.md, "Running distributed"): the
// RunDistribution of sim/run.hpp on a Decomposition. Every rank steps its local System;
// rank 0 also holds the whole state, gathered (Decomposition::capture, bit for bit one
// process's) after every step of a run whose steps change or check particles, and otherwise
// only for the outputs that read it, the energies, observables and impacts being reduced
// over the ranks; on it the run loop applies one process's logic and the observers write the
// outputs; its decisions (removals, insertions, a failure, a stop) reach every rank and are
// applied to the local Systems.
#include "electrodem/parallel/decomposition.hpp"
#include "electrodem/sim/impacts.hpp"
#include "electrodem/sim/run.hpp"

#include <mpi.h>

namespace electrodem::parallel {

class DistributedRun final : public RunDistribution {
public:
  /// local and integ: this rank's System (built from the scenario on every rank, as
  /// Decomposition takes it) and the integrator that steps it. whole and wholeIntegrator: on
  /// rank 0, a second System and integrator of the same scenario in the same state (the
  /// outputs' view); null elsewhere. Collective; throws InvalidArgument on every rank for
  /// what cannot run distributed (Decomposition).
  DistributedRun(MPI_Comm comm, System& local, Integrator& integ, System* whole,
                 Integrator* wholeIntegrator, const DecompositionOptions& options = {});

  bool observes() const override { return rank_ == 0; }
  System& refresh(bool exact) override;
  System& whole() override { return whole_ ? *whole_ : local_; }
  Integrator& wholeIntegrator() override { return wholeInteg_ ? *wholeInteg_ : integ_; }
  void skipRefresh() override { decomposition_.endStep(); }
  std::pair<double, double> kineticEnergies() override;
  Observables observe() override;
  std::vector<Impact> impacts() override;
  bool anyOutside(const DomainBox& box) override;
  bool anyFarRemovable(std::span<const Vec3> nozzles, double distance, bool inFlightOnly) override;
  void gatherNearExits(std::span<const ExitReach> exits, const PeriodicBox& box,
                       std::vector<Vec3>& centres, std::vector<double>& radii) override;
  std::uint64_t nextId() const override { return local_.particles().nextId(); }
  SnapshotPiece capturePiece(Snapshot& head) override;
  std::vector<PieceDigest> gatherDigests(const PieceDigest& mine) override;
  Snapshot gatherPieces(const SnapshotPiece& mine, Snapshot head) override;
  void share(StepDecision& d) override;
  void apply(const StepDecision& d) override;
  std::string costs() const override;
  /// One row per interval between placements and balance checks (Decomposition::balance(),
  /// merged in pairs past its row limit): the steps, the time, the imbalance, the placements
  /// and Zoltan partitions that ended it, each rank's busy milliseconds per step, owned
  /// particles and, where Zoltan partitioned, the last share of the weight asked.
  std::string balanceTable() const override;

private:
  MPI_Comm comm_;
  int rank_ = 0;
  System& local_;
  Integrator& integ_;
  System* whole_;
  Integrator* wholeInteg_;
  /// The wall contacts this rank has reported (impacts()): made from the state before the
  /// decomposition, which every rank holds whole, so that a particle touching a wall there
  /// is never reported; a particle that migrates is reported again by its new owner, and the
  /// observing process drops it (ImpactRecorder::record).
  ImpactRecorder reported_;
  Decomposition decomposition_;
  double refreshSeconds_ = 0.0, shareSeconds_ = 0.0, applySeconds_ = 0.0;
  double reducedSeconds_ = 0.0; ///< the energies, observables and impacts reduced
  double pieceSeconds_ = 0.0;   ///< this rank's pieces of checkpoints captured
};

} // namespace electrodem::parallel
