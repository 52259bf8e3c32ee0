#include "electrodem/parallel/migrate.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/state/species.hpp"
#include "wire.hpp"

#include <algorithm>
#include <cstring>
#include <memory>
#include <numeric>
#include <type_traits>

namespace electrodem::parallel {

namespace {

// Everything ParticleStore holds per particle (inertia follows from mass and radius).
struct Wire {
  Vec3 position, velocity, angularVelocity;
  double radius, mass, charge, temperature;
  std::uint64_t id, payloadBytes;
  ImageCount image;
  std::uint32_t species;
  std::int32_t sign;
};
static_assert(std::is_trivially_copyable_v<Wire>);

#if defined(__GLIBCXX__) && defined(__x86_64__)
// A tripwire for a new per-particle array: ParticleStore holds 13 vectors (12 per-particle
// arrays and the id order), nextId and two flags. A new array changes its size: pack it in
// Wire, unpack it in rebuild(), and update this count.
static_assert(sizeof(ParticleStore) == 13 * sizeof(std::vector<double>) + 2 * sizeof(std::uint64_t),
              "ParticleStore changed: migrate() must carry every per-particle array");
#endif

Wire pack(const ParticleStore& s, std::size_t i, std::uint64_t payloadBytes) {
  Wire w{};
  w.position = s.position(i);
  w.velocity = s.velocity(i);
  w.angularVelocity = s.angularVelocity(i);
  w.radius = s.radius(i);
  w.mass = s.mass(i);
  w.charge = s.charge(i);
  w.temperature = s.temperature(i);
  w.id = s.id(i);
  w.payloadBytes = payloadBytes;
  w.image = s.image(i);
  w.species = s.species(i);
  w.sign = s.sign(i);
  return w;
}

// A store of the records in `order` (increasing ids): each added with its own id.
ParticleStore rebuild(std::span<const Wire> rec, const std::vector<std::size_t>& order,
                      const SpeciesTable& species, std::uint64_t nextId) {
  ParticleStore s;
  s.reserve(order.size());
  for (const std::size_t k : order) {
    const Wire& w = rec[k];
    ParticleSpec p;
    p.position = w.position;
    p.velocity = w.velocity;
    p.angularVelocity = w.angularVelocity;
    p.radius = w.radius;
    p.species = w.species;
    p.charge = w.charge;
    p.sign = w.sign;
    p.temperature = w.temperature;
    p.mass = w.mass;
    s.setNextId(w.id);
    const std::size_t i = s.add(p, species);
    s.image(i) = w.image;
  }
  s.setNextId(nextId);
  return s;
}

} // namespace

namespace {

// Sends record `index[k]` of `store` (indices may repeat) to rank dest[k], with payload entry
// k when given, and returns what this rank receives: a store sorted by id (nextId the
// largest over the ranks) and its payload in the same order. Collective.
ParticleStore exchangeRecords(MPI_Comm comm, const ParticleStore& store,
                              const SpeciesTable& species, std::span<const std::size_t> index,
                              std::span<const int> dest, Payload* payload) {
  int ranks = 1;
  MPI_Comm_size(comm, &ranks);
  const std::size_t n = index.size();
  const auto R = static_cast<std::size_t>(ranks);
  std::vector<std::size_t> count(R, 0), bytes(R, 0);
  for (std::size_t k = 0; k < n; ++k) {
    // The messages are built only for a bad entry (a per-particle string costs more than
    // the rest of the loop).
    if (dest[k] < 0 || dest[k] >= ranks)
      require(false, "owner rank", dest[k],
              ::electrodem::detail::concat("a rank of the communicator, 0 to ", ranks - 1).c_str());
    if (index[k] >= store.size())
      require(false, "index of a particle to send", index[k],
              ::electrodem::detail::concat("< the particle count ", store.size()).c_str());
    ++count[static_cast<std::size_t>(dest[k])];
    if (payload) bytes[static_cast<std::size_t>(dest[k])] += payload->of(k).size();
  }
  // Records and payload grouped by destination, in the given order within each.
  const detail::Layout sendRec = detail::layoutOf(count, sizeof(Wire));
  const detail::Layout sendPay = detail::layoutOf(bytes, 1);
  // Every record and byte is written below: no zero-filling first.
  const auto out = std::make_unique_for_overwrite<Wire[]>(n);
  const auto outPay = std::make_unique_for_overwrite<std::byte[]>(sendPay.total);
  std::vector<std::size_t> at(R, 0), payAt(R, 0);
  for (std::size_t r = 0; r < R; ++r) {
    at[r] = static_cast<std::size_t>(sendRec.displs[r]) / sizeof(Wire);
    payAt[r] = static_cast<std::size_t>(sendPay.displs[r]);
  }
  for (std::size_t k = 0; k < n; ++k) {
    const auto r = static_cast<std::size_t>(dest[k]);
    const std::span<const std::byte> b = payload ? payload->of(k) : std::span<const std::byte>{};
    out[at[r]++] = pack(store, index[k], b.size());
    std::copy(b.begin(), b.end(), outPay.get() + payAt[r]);
    payAt[r] += b.size();
  }
  const detail::Layout recvRec =
      detail::layoutOf(detail::exchangeCounts(comm, count), sizeof(Wire));
  const detail::Layout recvPay = detail::layoutOf(detail::exchangeCounts(comm, bytes), 1);
  const std::size_t arrived = recvRec.total / sizeof(Wire);
  const auto inRecords = std::make_unique_for_overwrite<Wire[]>(arrived);
  const auto inPay = std::make_unique_for_overwrite<std::byte[]>(recvPay.total);
  detail::alltoallvBytes(comm, out.get(), sendRec, inRecords.get(), recvRec);
  detail::alltoallvBytes(comm, outPay.get(), sendPay, inPay.get(), recvPay);
  const std::span<const Wire> in(inRecords.get(), arrived);

  std::vector<std::size_t> order(in.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return in[a].id < in[b].id; });
  // {next id, a repeated id}: one reduction, so that every rank throws or none does.
  std::uint64_t agreed[2] = {store.nextId(), 0};
  for (std::size_t k = 1; k < order.size(); ++k)
    if (in[order[k]].id == in[order[k - 1]].id)
      agreed[1] = std::max(agreed[1], in[order[k]].id + 1);
  MPI_Allreduce(MPI_IN_PLACE, agreed, 2, MPI_UINT64_T, MPI_MAX, comm);
  require(agreed[1] == 0, "particle id after migration", agreed[1] - 1,
          "held by one rank once (ids are global and unique)");
  ParticleStore received = rebuild(in, order, species, agreed[0]);
  const std::span<const std::byte> inBytes(inPay.get(), recvPay.total);
  if (payload) {
    // Received payloads lie in arrival order; put them in id order.
    std::vector<std::size_t> start(in.size() + 1, 0);
    for (std::size_t k = 0; k < in.size(); ++k) start[k + 1] = start[k] + in[k].payloadBytes;
    Payload sorted;
    sorted.bytes.reserve(inBytes.size());
    sorted.offsets.reserve(in.size() + 1);
    for (const std::size_t k : order)
      sorted.append(inBytes.subspan(start[k], start[k + 1] - start[k]));
    *payload = std::move(sorted);
  }
  return received;
}

void requirePayload(const Payload* payload, std::size_t n, const char* what) {
  if (payload)
    require(
        payload->size() == n && payload->offsets.front() == 0 &&
            payload->offsets.back() == payload->bytes.size(),
        "migration payload entries", payload->size(),
        ::electrodem::detail::concat("one per ", what, ", ", n, ", offsets from 0 to bytes.size()")
            .c_str());
}

} // namespace

void migrate(MPI_Comm comm, ParticleStore& store, const SpeciesTable& species,
             std::span<const int> owner, Payload* payload) {
  const std::size_t n = store.size();
  require(owner.size() == n, "number of owner ranks", owner.size(),
          ::electrodem::detail::concat("one per particle, ", n).c_str());
  requirePayload(payload, n, "particle");
  std::vector<std::size_t> all(n);
  std::iota(all.begin(), all.end(), std::size_t{0});
  store = exchangeRecords(comm, store, species, all, owner, payload);
}

ParticleStore copyToRanks(MPI_Comm comm, const ParticleStore& store, const SpeciesTable& species,
                          std::span<const std::size_t> index, std::span<const int> rank,
                          Payload* payload) {
  require(rank.size() == index.size(), "number of destination ranks", rank.size(),
          ::electrodem::detail::concat("one per copy, ", index.size()).c_str());
  requirePayload(payload, index.size(), "copy");
  return exchangeRecords(comm, store, species, index, rank, payload);
}

} // namespace electrodem::parallel
