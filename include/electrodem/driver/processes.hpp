#pragma once
// The processes of a run started by an MPI launcher (`mpirun -np N electrodem run`,
// docs/parallel.md "Running distributed"). Without a launcher, or in a build without MPI
// (ELECTRODEM_MPI off), a run is one process and nothing here touches MPI.
#include <cstddef>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

namespace electrodem {
class Integrator;
class RunDistribution;
class System;
} // namespace electrodem

namespace electrodem::driver {
struct RunRequest;

/// The ranks an MPI launcher started this program as, from the launchers' own variables
/// (Open MPI's OMPI_COMM_WORLD_SIZE, MPICH's and Intel MPI's PMI_SIZE); 1 without one.
int launchedRanks();
/// Whether this build can run distributed (ELECTRODEM_MPI).
bool mpiBuilt();

/// MPI for the life of the object (MPI_Init_thread, MPI_Finalize) when launchedRanks() > 1;
/// otherwise nothing. Throws InvalidArgument for a launch on several ranks of a build
/// without MPI.
class MpiScope {
public:
  MpiScope(int& argc, char**& argv);
  ~MpiScope();
  /// Collective: waits for every process, then finalizes. Called after this process has
  /// reported how it ended: a launcher ends the job once one process exits with a code other
  /// than 0, so no process may exit before rank 0 has written its report.
  void end();
  MpiScope(const MpiScope&) = delete;
  MpiScope& operator=(const MpiScope&) = delete;
  bool active() const { return active_; }

private:
  bool active_ = false;
};

/// This process's rank and the count (0 and 1 unless MPI is initialised).
struct Processes {
  int rank = 0, count = 1;
  bool root() const { return rank == 0; }
};
Processes processes();

/// Thrown on a process of a distributed run when another one failed (bad input, an output
/// error): that process reports it; this one ends with the code, silently.
struct PeerFailure : std::runtime_error {
  explicit PeerFailure(int code)
      : std::runtime_error("another process of the run failed"), exitCode(code) {}
  int exitCode;
};

/// Every process's exit code in one collective step: returns rank 0's code, and sets *worst
/// to the largest. One process: myCode.
int agreeOnCodes(int myCode, int* worst);

/// Rank 0's `mine` on every process (one process: mine). Collective.
bool rootDecides(bool mine);

/// The indices [first, second) of a scenario's n particles that process p builds its System
/// from when a fresh distributed run starts disjoint (docs/parallel.md "Running
/// distributed"): contiguous blocks, in id order, of n / p.count particles each; the first
/// placement sends every particle to its owner. No MPI.
std::pair<std::size_t, std::size_t> startShare(std::size_t n, const Processes& p);

/// The run loop's distribution over the processes (parallel::DistributedRun): local and
/// integ step on every process, whole and wholeIntegrator (rank 0 only) are the outputs'
/// view. Collective; throws InvalidArgument on every process for what cannot run
/// distributed. The request's haloMargin, rebalanceThreshold, balanceWeight, speedShares and
/// balanceEvery set the DecompositionOptions. disjoint: each process's local System holds
/// its startShare() alone (DecompositionOptions::Start::Disjoint), else the whole scenario.
std::unique_ptr<RunDistribution> distribute(System& local, Integrator& integ, System* whole,
                                            Integrator* wholeIntegrator, const RunRequest& o,
                                            bool disjoint);

/// Ends every process of the job (MPI_Abort) after an error this process could not share
/// with the others, which may wait for it forever; returns without MPI.
void abortProcesses(int code);

} // namespace electrodem::driver
