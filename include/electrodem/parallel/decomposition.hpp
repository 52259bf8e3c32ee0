#pragma once
// A System spread over MPI ranks by spatial domain decomposition (docs/parallel.md,
// "Distributed stepping"). Each rank owns the particles of its Zoltan subdomain and holds,
// beside them, copies ("ghosts") of the other ranks' particles within the lists' reach of its
// subdomain, all in one store sorted by global id. Before every force evaluation of all
// particles (the System's ForceHook) the ghosts get their owners' positions, velocities and
// spins; when a particle anywhere has moved far enough for a list to rebuild, the particles
// are partitioned and migrated again, with their contact history, and the lists are rebuilt
// as one process would rebuild them. An integrator steps the local System as it would the
// whole one; only the owned particles' results are kept.
//
// Why the owned particles get the single process's bits: their list rows, partner order and
// the pair results in them are the single process's, because the local store is in id order
// and every partner within a row's reach is present (the halo reaches twice the skin beyond
// the pair range); the sums are then the same sums in the same order. The single process
// must keep its store in id order too ([neighbors] sort_every = 0): a cell reordering
// changes the order of its sums.
#include "electrodem/parallel/partition.hpp"
#include "electrodem/system/system.hpp"

#include <mpi.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace electrodem::parallel {

struct DecompositionOptions {
  PartitionOptions partition;
};

struct DecompositionStats {
  std::size_t redistributions = 0;   ///< partitions with migration, the first included
  std::size_t exchanges = 0;         ///< ghost refreshes (one per force evaluation)
  std::size_t owned = 0, ghosts = 0; ///< on this rank now
};

class Decomposition final : public ForceHook {
public:
  /// Spreads `sys` over the ranks of comm. On entry sys holds the same particles, history and
  /// lists on every rank (the same scenario built on each); on return it holds this rank's
  /// particles and their ghosts, and this object is its force hook until destroyed. Collective.
  /// Throws InvalidArgument on every rank for a system that cannot run distributed: an
  /// all-pairs near field (`[near_field] cutoff = "all_pairs"`, direct or tree; give a finite
  /// cut-off) or unsorted ids.
  Decomposition(MPI_Comm comm, System& sys, const DecompositionOptions& options = {});
  ~Decomposition() override;
  Decomposition(const Decomposition&) = delete;
  Decomposition& operator=(const Decomposition&) = delete;

  /// Refreshes the ghosts; redistributes when a list would rebuild. Collective: every rank
  /// evaluates its forces together (the integrators call computeForces once per evaluation).
  void beforeForces(System& sys) override;

  /// Whether local particle i is owned by this rank (else a ghost).
  bool owned(std::size_t i) const { return owned_[i] != 0; }
  /// This rank's subdomain boxes (index = rank) from the last partition.
  const std::vector<Box>& boxes() const { return boxes_; }
  const DecompositionStats& stats() const { return stats_; }
  /// Every rank's owned particles, sorted by id, on rank `root` (an empty store elsewhere).
  /// Collective.
  ParticleStore gather(int root = 0) const;
  /// The owned particles' ids of every rank's contact history as (lower id, higher id) pairs
  /// with their entries, sorted, on rank `root` (empty elsewhere): what a single process
  /// holds, for comparison. Collective.
  std::vector<std::pair<std::pair<std::uint64_t, std::uint64_t>, ContactHistory>>
  gatherPairHistory(int root = 0) const;

private:
  /// Partitions, migrates the owned particles with their history and list references (new
  /// references at the current positions for a list that rebuilds) and rebuilds the ghosts.
  void redistribute(System& sys, bool rebuildContacts, bool rebuildNear);
  void refreshGhosts(System& sys);

  MPI_Comm comm_;
  System* sys_;
  DecompositionOptions options_;
  int rank_ = 0, ranks_ = 1;
  std::vector<std::uint8_t> owned_; ///< per local particle
  std::vector<Box> boxes_;
  /// The per-evaluation ghost exchange: local owned indices to send, grouped by rank, with
  /// counts; the local index of each received ghost in arrival order, with counts.
  std::vector<std::size_t> sendIndex_, recvIndex_;
  std::vector<std::size_t> sendCount_, recvCount_;
  DecompositionStats stats_;
};

} // namespace electrodem::parallel
