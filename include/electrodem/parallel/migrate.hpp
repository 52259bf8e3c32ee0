#pragma once
// Particle migration: every particle to its owner rank, with all of its per-particle state.
#include "electrodem/state/particles.hpp"

#include <mpi.h>

#include <cstddef>
#include <span>
#include <vector>

namespace electrodem {
class SpeciesTable;
}

namespace electrodem::parallel {

/// An opaque byte string per particle that travels with it (e.g. its contact history keyed
/// by global ids): particle i's bytes are bytes[offsets[i] .. offsets[i + 1]).
struct Payload {
  std::vector<std::byte> bytes;
  std::vector<std::size_t> offsets{0}; ///< size() + 1 entries, starting at 0
  std::size_t size() const { return offsets.size() - 1; }
  std::span<const std::byte> of(std::size_t i) const {
    return std::span(bytes).subspan(offsets[i], offsets[i + 1] - offsets[i]);
  }
  void append(std::span<const std::byte> b) {
    bytes.insert(bytes.end(), b.begin(), b.end());
    offsets.push_back(bytes.size());
  }
};

/// Sends each particle of `store` to the rank owner[i] (one entry per particle, each a rank
/// of comm) with every per-particle array of ParticleStore bit for bit (inertia is derived
/// from mass and radius as add() does, which gives the same bits) and, when payload is
/// given (one entry per particle), its payload. Collective. Afterwards each rank holds the
/// particles it owns sorted by global id, payload in the same order, and nextId() is the
/// largest nextId() over the ranks. `species` is the (replicated) table that the
/// particles' species indices refer to.
/// Throws InvalidArgument on a bad owner or payload size (on the rank that holds it, before
/// any communication: the others then wait), and on every rank when an id is held twice.
void migrate(MPI_Comm comm, ParticleStore& store, const SpeciesTable& species,
             std::span<const int> owner, Payload* payload = nullptr);

/// Sends a copy of particle index[k] of `store` to rank rank[k] (an index may repeat, for
/// several ranks), with every per-particle array as migrate() carries it and, when payload
/// is given, payload entry k (one per copy); `store` is unchanged. Returns the copies this
/// rank receives, sorted by id, with their payload (replacing *payload) in the same order.
/// Collective. Throws InvalidArgument as migrate() does, and on every rank when a rank
/// would receive one id twice.
ParticleStore copyToRanks(MPI_Comm comm, const ParticleStore& store, const SpeciesTable& species,
                          std::span<const std::size_t> index, std::span<const int> rank,
                          Payload* payload = nullptr);

} // namespace electrodem::parallel
