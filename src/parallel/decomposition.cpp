#include "electrodem/parallel/decomposition.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/parallel/halo.hpp"
#include "electrodem/parallel/migrate.hpp"
#include "wire.hpp"

#include <algorithm>
#include <cstring>
#include <numeric>
#include <stdexcept>
#include <utility>

namespace electrodem::parallel {

namespace {

// A particle's payload through a redistribution: its list references, then its wall and
// pair history (pairs by the partner's global id; the spring in the pair's canonical
// orientation, lower id to higher id, which is lower index to higher index on every rank).
struct PayloadHead {
  Vec3 refContacts, refNear;
  std::uint32_t walls, pairs;
};
struct WallRecord {
  std::uint64_t lowKey; ///< feature << 8 | wall (PairHistory::wallKey without the particle)
  Vec3 spring;
  std::uint8_t bonded;
};
struct PairRecord {
  std::uint64_t partner;
  Vec3 spring;
  std::uint8_t bonded;
};

template <class T>
void put(std::vector<std::byte>& out, const T& v) {
  const auto* p = reinterpret_cast<const std::byte*>(&v);
  out.insert(out.end(), p, p + sizeof(T));
}
template <class T>
T get(std::span<const std::byte> in, std::size_t& at) {
  require(at + sizeof(T) <= in.size(), "migration payload bytes", in.size(),
          "a whole record (a payload written by Decomposition)");
  T v;
  std::memcpy(&v, in.data() + at, sizeof(T));
  at += sizeof(T);
  return v;
}

// Appends particle i of `from` to `to` with its id and image count (ids increasing).
void appendCopy(ParticleStore& to, const ParticleStore& from, std::size_t i,
                const SpeciesTable& species) {
  to.setNextId(from.id(i));
  const std::size_t k = to.add(from.spec(i), species);
  to.image(k) = from.image(i);
}

// The local index of id in the id-sorted store, or size() when absent.
std::size_t indexOfId(const ParticleStore& s, std::uint64_t id) {
  const auto ids = s.ids();
  const auto it = std::lower_bound(ids.begin(), ids.end(), id);
  return it != ids.end() && *it == id ? static_cast<std::size_t>(it - ids.begin()) : s.size();
}

bool idsSorted(const ParticleStore& s) {
  const auto ids = s.ids();
  return std::adjacent_find(ids.begin(), ids.end(), std::greater_equal<>()) == ids.end();
}

// One MPI_Alltoallv of `per` values of T per entry, entries grouped by rank with `count`
// entries for each; returns what this rank receives, grouped by source rank.
template <class T>
std::vector<T> alltoall(MPI_Comm comm, const std::vector<T>& out,
                        const std::vector<std::size_t>& sendCount,
                        const std::vector<std::size_t>& recvCount, std::size_t per) {
  const detail::Layout send = detail::layoutOf(sendCount, per * sizeof(T));
  const detail::Layout recv = detail::layoutOf(recvCount, per * sizeof(T));
  std::vector<T> in(recv.total / sizeof(T));
  detail::alltoallvBytes(comm, out.data(), send, in.data(), recv);
  return in;
}

} // namespace

Decomposition::Decomposition(MPI_Comm comm, System& sys, const DecompositionOptions& options)
    : comm_(comm), sys_(&sys), options_(options) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &ranks_);
  const Interactions& lists = sys.interactions();
  require(!lists.nearFieldAllPairs(), "near-field cut-off ([near_field] cutoff)", "all_pairs",
          "a finite cut-off under MPI: the all-pairs sum (direct or tree) needs every particle "
          "on every rank");
  require(idsSorted(sys.particles()), "particle order at the start of a distributed run",
          "ids not increasing", "particles in increasing id order (as a scenario builds them)");
  // Rank r starts with every particle whose index is r modulo the rank count: a share of
  // the whole, which the first partition and migration put in place.
  const std::size_t n = sys.particles().size();
  owned_.assign(n, 0);
  for (std::size_t i = static_cast<std::size_t>(rank_); i < n;
       i += static_cast<std::size_t>(ranks_))
    owned_[i] = 1;
  redistribute(sys, false, false);
  sys.setForceHook(this);
}

Decomposition::~Decomposition() {
  if (sys_ && sys_->forceHook() == this) sys_->setForceHook(nullptr);
}

void Decomposition::beforeForces(System& sys) {
  refreshGhosts(sys);
  // The lists of one process rebuild when any particle has moved more than half the skin:
  // the same test over the owned particles, agreed over the ranks.
  const ParticleStore& s = sys.particles();
  const Interactions& lists = sys.interactions();
  int rebuild[2] = {0, 0};
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!owned_[i]) continue;
    if (lists.contacts().movedTooFar(i, s.position(i))) rebuild[0] = 1;
    if (lists.usesNearFieldList() && lists.nearField().movedTooFar(i, s.position(i)))
      rebuild[1] = 1;
  }
  MPI_Allreduce(MPI_IN_PLACE, rebuild, 2, MPI_INT, MPI_MAX, comm_);
  if (rebuild[0] || rebuild[1]) redistribute(sys, rebuild[0] != 0, rebuild[1] != 0);
}

void Decomposition::refreshGhosts(System& sys) {
  ParticleStore& s = sys.particles();
  std::vector<Vec3> out;
  out.reserve(3 * sendIndex_.size());
  for (const std::size_t i : sendIndex_) {
    out.push_back(s.position(i));
    out.push_back(s.velocity(i));
    out.push_back(s.angularVelocity(i));
  }
  const std::vector<Vec3> in = alltoall(comm_, out, sendCount_, recvCount_, 3);
  for (std::size_t k = 0; k < recvIndex_.size(); ++k) {
    const std::size_t i = recvIndex_[k];
    s.position(i) = in[3 * k];
    s.velocity(i) = in[3 * k + 1];
    s.angularVelocity(i) = in[3 * k + 2];
  }
  ++stats_.exchanges;
}

namespace {

// The owned particles of `sys` (owned[i]) as a store of their own, and each one's payload:
// list references (the current position for a list that rebuilds), walls, pairs.
ParticleStore packOwned(const System& sys, std::span<const std::uint8_t> owned,
                        bool rebuildContacts, bool rebuildNear, Payload& payload) {
  const ParticleStore& s = sys.particles();
  const Interactions& lists = sys.interactions();
  const PairHistory& history = sys.history();
  const std::size_t n = s.size();
  const bool useNear = lists.usesNearFieldList();
  const NeighborListState contactState = lists.contacts().state();
  const NeighborListState nearState = useNear ? lists.nearField().state() : NeighborListState{};
  auto reference = [&](const NeighborListState& st, bool rebuild, std::size_t i) {
    return rebuild || st.reference.empty() ? s.position(i) : st.reference[i];
  };
  // Each owned particle's history: its wall entries and every pair it is part of.
  std::vector<std::vector<WallRecord>> walls(n);
  for (const auto& [key, e] : history.walls()) {
    const auto i = static_cast<std::size_t>(key >> 32);
    if (owned[i]) walls[i].push_back({key & 0xffffffffu, e.spring, e.bonded});
  }
  std::vector<std::vector<PairRecord>> pairs(n);
  history.forEachPair([&](std::uint64_t key, const ContactHistory& e) {
    const auto a = static_cast<std::size_t>(key >> 32);
    const auto b = static_cast<std::size_t>(key & 0xffffffffu);
    if (owned[a]) pairs[a].push_back({s.id(b), e.spring, e.bonded});
    if (owned[b]) pairs[b].push_back({s.id(a), e.spring, e.bonded});
  });
  ParticleStore mine;
  std::vector<std::byte> bytes;
  for (std::size_t i = 0; i < n; ++i) {
    if (!owned[i]) continue;
    appendCopy(mine, s, i, sys.forceField().species());
    std::sort(walls[i].begin(), walls[i].end(),
              [](const WallRecord& x, const WallRecord& y) { return x.lowKey < y.lowKey; });
    bytes.clear();
    put(bytes, PayloadHead{reference(contactState, rebuildContacts, i),
                           useNear ? reference(nearState, rebuildNear, i) : Vec3{},
                           static_cast<std::uint32_t>(walls[i].size()),
                           static_cast<std::uint32_t>(pairs[i].size())});
    for (const WallRecord& w : walls[i]) put(bytes, w);
    for (const PairRecord& p : pairs[i]) put(bytes, p);
    payload.append(bytes);
  }
  mine.setNextId(std::max(mine.nextId(), s.nextId()));
  return mine;
}

// How far beyond a box the halo reaches: a row's partner was within range + skin at the
// row's references, and both have moved less than half the skin since, so it is within
// range + 2 skin now. Range is at most 2 R_max (contacts, R_i + R_j) or the near-field
// cut-off.
double haloReach(MPI_Comm comm, const System& sys, const ParticleStore& mine) {
  double rmax = 0.0;
  for (std::size_t i = 0; i < mine.size(); ++i) rmax = std::max(rmax, mine.radius(i));
  MPI_Allreduce(MPI_IN_PLACE, &rmax, 1, MPI_DOUBLE, MPI_MAX, comm);
  const Interactions& lists = sys.interactions();
  auto listReach = [&](const NeighborList& l) {
    const CutoffRule& r = l.rule();
    return r.radiusFactor * 2.0 * rmax + r.fixed + 2.0 * l.skin();
  };
  double reach = 0.0;
  if (sys.forceField().model().contacts) reach = std::max(reach, listReach(lists.contacts()));
  if (lists.usesNearFieldList()) reach = std::max(reach, listReach(lists.nearField()));
  return reach;
}

// The history of every pair with an owned particle of `mine`, keyed by indices of `local`.
// A pair of two owned particles comes from both (the same entry); each partner is local.
PairHistory localHistory(const ParticleStore& mine, const Payload& payload,
                         const ParticleStore& local, int rank) {
  PairHistory h;
  std::vector<std::pair<std::uint64_t, ContactHistory>> entries;
  for (std::size_t a = 0; a < mine.size(); ++a) {
    const std::span<const std::byte> b = payload.of(a);
    std::size_t at = 0;
    const auto head = get<PayloadHead>(b, at);
    const std::size_t i = indexOfId(local, mine.id(a));
    for (std::uint32_t k = 0; k < head.walls; ++k) {
      const auto w = get<WallRecord>(b, at);
      h.walls()[(static_cast<std::uint64_t>(i) << 32) | w.lowKey] =
          ContactHistory{.bonded = w.bonded != 0, .spring = w.spring};
    }
    for (std::uint32_t k = 0; k < head.pairs; ++k) {
      const auto p = get<PairRecord>(b, at);
      const std::size_t j = indexOfId(local, p.partner);
      if (j == local.size())
        throw std::logic_error(::electrodem::detail::concat(
            "distributed run: the contact partner ", p.partner, " of particle ", mine.id(a),
            " is not within the halo of rank ", rank));
      entries.push_back({PairHistory::pairKey(i, j),
                         ContactHistory{.bonded = p.bonded != 0, .spring = p.spring}});
    }
  }
  std::sort(entries.begin(), entries.end(),
            [](const auto& x, const auto& y) { return x.first < y.first; });
  entries.erase(std::unique(entries.begin(), entries.end(),
                            [](const auto& x, const auto& y) { return x.first == y.first; }),
                entries.end());
  h.assignPairs(entries);
  h.recheckBonds();
  return h;
}

} // namespace

void Decomposition::redistribute(System& sys, bool rebuildContacts, bool rebuildNear) {
  const SpeciesTable& species = sys.forceField().species();
  const bool useNear = sys.interactions().usesNearFieldList();
  const double contactSkin = sys.interactions().contacts().skin();
  const double nearSkin = useNear ? sys.interactions().nearField().skin() : 0.0;
  Payload payload;
  ParticleStore mine = packOwned(sys, owned_, rebuildContacts, rebuildNear, payload);

  // Zoltan's boxes for the owned particles where they are now; each to its new owner.
  {
    const Partition part = partition(comm_, mine.positions(), mine.ids(), {}, options_.partition);
    boxes_ = part.boxes;
    migrate(comm_, mine, species, part.owner, &payload);
  }

  // The halo. Ghosts go without their periodic shift: the local lists find the images
  // themselves, as one process's lists do, so each particle is held once per rank.
  std::vector<std::size_t> copyIndex;
  std::vector<int> copyRank;
  for (const GhostSend& g :
       selectHalo(rank_, mine.positions(), mine.radii(), boxes_, haloReach(comm_, sys, mine),
                  sys.interactions().contacts().box())) {
    if (g.rank == rank_) continue;
    if (!copyIndex.empty() && copyRank.back() == g.rank && copyIndex.back() == g.index) continue;
    copyIndex.push_back(g.index);
    copyRank.push_back(g.rank);
  }
  Payload ghostPayload; // the list references only
  for (const std::size_t i : copyIndex) ghostPayload.append(payload.of(i).first(2 * sizeof(Vec3)));
  const ParticleStore ghosts =
      copyToRanks(comm_, mine, species, copyIndex, copyRank, &ghostPayload);

  // The local store: owned particles and ghosts merged in id order.
  ParticleStore local;
  local.reserve(mine.size() + ghosts.size());
  std::vector<std::uint8_t> owned;
  NeighborListState contacts{.skin = contactSkin, .reference = {}};
  NeighborListState near{.skin = nearSkin, .reference = {}};
  for (std::size_t a = 0, g = 0; a < mine.size() || g < ghosts.size();) {
    const bool takeOwned = g == ghosts.size() || (a < mine.size() && mine.id(a) < ghosts.id(g));
    const std::span<const std::byte> b = takeOwned ? payload.of(a) : ghostPayload.of(g);
    std::size_t at = 0;
    const Vec3 rc = get<Vec3>(b, at), rn = get<Vec3>(b, at);
    appendCopy(local, takeOwned ? mine : ghosts, takeOwned ? a++ : g++, species);
    owned.push_back(takeOwned ? 1 : 0);
    contacts.reference.push_back(rc);
    if (useNear) near.reference.push_back(rn);
  }
  local.setNextId(std::max(local.nextId(), mine.nextId()));
  PairHistory h = localHistory(mine, payload, local, rank_);

  // The ghost exchange of every force evaluation: to each rank, in the order sent here.
  sendCount_.assign(static_cast<std::size_t>(ranks_), 0);
  sendIndex_.clear();
  std::vector<std::uint64_t> sendIds;
  for (std::size_t k = 0; k < copyIndex.size(); ++k) {
    ++sendCount_[static_cast<std::size_t>(copyRank[k])];
    sendIndex_.push_back(indexOfId(local, mine.id(copyIndex[k])));
    sendIds.push_back(mine.id(copyIndex[k]));
  }
  recvCount_ = detail::exchangeCounts(comm_, sendCount_);
  recvIndex_.clear();
  for (const std::uint64_t id : alltoall(comm_, sendIds, sendCount_, recvCount_, 1))
    recvIndex_.push_back(indexOfId(local, id));

  owned_ = std::move(owned);
  stats_.owned = mine.size();
  stats_.ghosts = ghosts.size();
  ++stats_.redistributions;
  sys.replaceParticles(std::move(local), std::move(h), contacts, near);
}

ParticleStore Decomposition::gather(int root) const {
  const ParticleStore& s = sys_->particles();
  ParticleStore mine;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (owned_[i]) appendCopy(mine, s, i, sys_->forceField().species());
  const std::vector<int> owner(mine.size(), root);
  migrate(comm_, mine, sys_->forceField().species(), owner);
  return mine;
}

std::vector<std::pair<std::pair<std::uint64_t, std::uint64_t>, ContactHistory>>
Decomposition::gatherPairHistory(int root) const {
  const ParticleStore& s = sys_->particles();
  struct Flat {
    std::uint64_t lo, hi;
    Vec3 spring;
    std::uint64_t bonded;
  };
  std::vector<Flat> mine;
  sys_->history().forEachPair([&](std::uint64_t key, const ContactHistory& e) {
    const auto a = static_cast<std::size_t>(key >> 32),
               b = static_cast<std::size_t>(key & 0xffffffffu);
    // Each pair once: from the rank that owns its lower particle.
    if (owned_[a]) mine.push_back({s.id(a), s.id(b), e.spring, e.bonded ? 1u : 0u});
  });
  std::vector<int> counts(static_cast<std::size_t>(ranks_)), displs(counts.size());
  const int bytes = static_cast<int>(mine.size() * sizeof(Flat));
  MPI_Gather(&bytes, 1, MPI_INT, counts.data(), 1, MPI_INT, root, comm_);
  std::size_t total = 0;
  for (std::size_t r = 0; r < counts.size(); ++r) {
    displs[r] = static_cast<int>(total);
    total += static_cast<std::size_t>(counts[r]);
  }
  std::vector<Flat> all(rank_ == root ? total / sizeof(Flat) : 0);
  MPI_Gatherv(mine.data(), bytes, MPI_BYTE, all.data(), counts.data(), displs.data(), MPI_BYTE,
              root, comm_);
  std::vector<std::pair<std::pair<std::uint64_t, std::uint64_t>, ContactHistory>> out;
  for (const Flat& f : all)
    out.push_back({{f.lo, f.hi}, ContactHistory{.bonded = f.bonded != 0, .spring = f.spring}});
  std::sort(out.begin(), out.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  return out;
}

} // namespace electrodem::parallel
