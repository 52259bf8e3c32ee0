#pragma once
// The complete dynamic state of a run, as plain data (checkpoints): what must be
// saved, beyond the scenario, for a continuation that gives the same bits as a run that was
// never interrupted. The core only captures and restores it; the file format is in the io
// layer (electrodem/io/checkpoint.hpp).
#include "electrodem/core/vec3.hpp"
#include "electrodem/integrate/integrator.hpp"
#include "electrodem/neighbor/neighbor_list.hpp"
#include "electrodem/state/particles.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace electrodem {

class System;

/// One PairHistory entry: key as PairHistory::pairKey / wallKey.
struct HistoryEntry {
  std::uint64_t key = 0;
  bool bonded = false;
  Vec3 spring;
};

struct Snapshot {
  double time = 0.0;
  std::vector<Vec3> positions, velocities, angularVelocities;
  /// The particles' ids and periodic image counts, in store order (empty: no particle, as at
  /// the start of a print whose particles all come from a feed).
  std::vector<std::uint64_t> ids;
  std::vector<ImageCount> images;
  /// false: a checkpoint of format 1 to 3, which holds no ids: every particle of the
  /// scenario, ids = indices, images 0. An empty id list alone cannot say this: a snapshot of
  /// no particle has one too.
  bool idsRecorded = true;
  /// Particles a feed added: the data of the last added.size() particles, those
  /// with ids >= the System's firstAddedId() (a scenario does not describe them), and the id
  /// the next one gets (0: not recorded, a checkpoint of format 4 or before).
  std::vector<ParticleSpec> added;
  std::uint64_t nextId = 0;
  /// Every particle's charge, in store order, when charges evolve during the run ([charging]
  /// or a grounded wall's decay); empty: the scenario's and the feeds' own (not recorded).
  std::vector<double> charges;
  /// The contact history, sorted by key (so equal states give equal files).
  std::vector<HistoryEntry> pairs, walls;
  /// The interaction lists: forces are summed in list order, which depends on the positions
  /// at the last build, so the lists are rebuilt at those positions.
  NeighborListState contacts, nearField;
  IntegratorState integrator;
};

/// One process's share of a state spread over processes (a checkpoint written in pieces,
/// docs/checkpoint.md "Checkpoints in pieces"): its own particles in id order, with what a
/// Snapshot holds per particle and their history keyed by particle ids, so that the pieces
/// of every process merge (mergePieces) into the Snapshot one process holding every particle
/// in id order captures.
struct SnapshotPiece {
  std::vector<std::uint64_t> ids; ///< increasing
  std::vector<Vec3> positions, velocities, angularVelocities;
  std::vector<ImageCount> images;
  /// The interaction lists' reference positions (nearReferences empty: the near field keeps
  /// no list) and the integrator's cached forces and moments (empty: none), per particle.
  std::vector<Vec3> contactReferences, nearReferences, forces, moments;
  /// The particles a feed added (Snapshot::added) among them, with their ids.
  std::vector<std::uint64_t> addedIds;
  std::vector<ParticleSpec> added;
  /// Each pair once (in the piece of its lower id's owner) and each wall entry of the
  /// piece's particles, by ids: the wall key's low 32 bits as PairHistory::wallKey.
  struct Pair {
    std::uint64_t lowId = 0, highId = 0;
    bool bonded = false;
    Vec3 spring;
  };
  struct WallEntry {
    std::uint64_t id = 0;
    std::uint32_t lowKey = 0;
    bool bonded = false;
    Vec3 spring;
  };
  std::vector<Pair> pairs;
  std::vector<WallEntry> walls;
};

/// The Snapshot of the pieces' particles together: head's scalars (time, next id, the lists'
/// skins, the integrator's state but its per-particle caches, and the near-field list's
/// state when the pieces keep no references for it) and the pieces' particles in id order,
/// their pairs and wall entries keyed by index and sorted, as capture() of one process
/// holding them all in id order gives. Throws InvalidArgument for pieces that do not fit
/// together (an id in two pieces, a pair naming an id no piece holds, arrays of unequal
/// lengths, some pieces with caches or references and others without).
Snapshot mergePieces(Snapshot head, std::span<const SnapshotPiece> pieces);

/// The state of sys and integ now (between steps); with charges, every particle's charge too
/// (Snapshot::charges: a run whose charges evolve).
Snapshot capture(const System& sys, const Integrator& integ, bool charges = false);

/// Puts a captured state into sys (built from the same scenario: radii, masses, charges and
/// the force model are not part of a snapshot) and integ (built with the same parameters).
/// A snapshot taken after particles were removed holds fewer ids than sys: the particles of
/// sys whose ids it does not hold are removed first (removeParticles of sim/run.hpp), so its
/// ids must be those of sys in the same order with some left out. Particles the snapshot
/// holds beyond those (a feed added them) are appended from `added` with their ids. Throws
/// InvalidArgument when they are not, when the counts differ or a value is unusable.
void restore(const Snapshot& snap, System& sys, Integrator& integ);
/// restore() for a snapshot of the particles sys holds, in its order (the same ids), whose
/// lists are not rebuilt at the snapshot's references: the motion, images, contact history
/// and integrator state, and a contact list valid for the positions by its own rule
/// (NeighborList::update), not necessarily the snapshot's rows; the near-field list is left
/// as it was (only a force evaluation reads it). For a System that is observed, not stepped.
/// Returns false, and changes nothing, for a snapshot of other particles.
bool restoreMotion(const Snapshot& snap, System& sys, Integrator& integ);

} // namespace electrodem
