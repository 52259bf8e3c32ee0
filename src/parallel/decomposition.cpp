#include "electrodem/parallel/decomposition.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/integrate/implicit_staggered.hpp"
#include "electrodem/parallel/halo.hpp"
#include "electrodem/parallel/migrate.hpp"
#include "electrodem/parallel/reduce.hpp"
#include "electrodem/sim/run.hpp"
#include "wire.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <utility>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace electrodem::parallel {

namespace {

// A particle's payload through a redistribution: its list references, then its wall and
// pair history (pairs by the partner's global id; the spring in the pair's canonical
// orientation, lower id to higher id, which is lower index to higher index on every rank).
struct PayloadHead {
  Vec3 refContacts, refNear;
  Vec3 force, moment; ///< the integrator's cached force and moment (zero when none)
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

// Particle i's centre with its periodic crossings undone (its image counts times the periods):
// a wrap moves nothing, so the displacement a placement is measured by ignores it. The
// ghosts follow a wrapped particle as they are (sent without a shift, found by the lists at
// whichever image is near), and its partners stay within the halo of its owner's box.
Vec3 unwrapped(const ParticleStore& s, std::size_t i, const PeriodicBox& box) {
  Vec3 r = s.position(i);
  const ImageCount& m = s.image(i);
  if (box.axes[0]) r.x += m[0] * box.length(0);
  if (box.axes[1]) r.y += m[1] * box.length(1);
  if (box.axes[2]) r.z += m[2] * box.length(2);
  return r;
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
// entries for each; `in` becomes what this rank receives, grouped by source rank.
template <class T>
void alltoall(MPI_Comm comm, const std::vector<T>& out, const std::vector<std::size_t>& sendCount,
              const std::vector<std::size_t>& recvCount, std::size_t per, std::vector<T>& in) {
  const detail::Layout send = detail::layoutOf(sendCount, per * sizeof(T));
  const detail::Layout recv = detail::layoutOf(recvCount, per * sizeof(T));
  in.resize(recv.total / sizeof(T));
  detail::alltoallvBytes(comm, out.data(), send, in.data(), recv);
}

} // namespace

Decomposition::Decomposition(MPI_Comm comm, System& sys, Integrator* integrator,
                             const DecompositionOptions& options)
    : comm_(comm), sys_(&sys), integrator_(integrator), options_(options) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &ranks_);
  const Interactions& lists = sys.interactions();
  require(!lists.nearFieldAllPairs(), "near-field cut-off ([near_field] cutoff)", "all_pairs",
          "a finite cut-off under MPI: the all-pairs sum (direct or tree) needs every particle "
          "on every rank");
  require(!sys.forceField().model().coulomb.enabled, "Coulomb forces ([coulomb] enabled)", "true",
          "false under MPI: the sum over all charges (and their images) needs every particle "
          "on every rank");
  if (const auto* implicit = dynamic_cast<const ImplicitStaggered*>(integrator)) {
    // Gauss-Seidel updates each particle from its predecessors' latest values: across ranks
    // another iteration; a colouring is of one rank's graph. (Anderson mixes on every
    // rank, with exact dot products: AndersonReduction.)
    require(implicit->params().ordering == SweepOrdering::Jacobi,
            "implicit sweep ordering ([integrator] ordering)",
            implicit->params().ordering == SweepOrdering::Coloured ? "coloured" : "gauss_seidel",
            "\"jacobi\" under MPI");
  }
  require(idsSorted(sys.particles()), "particle order at the start of a distributed run",
          "ids not increasing", "particles in increasing id order (as a scenario builds them)");
  skin_ = lists.contacts().skin();
  if (lists.usesNearFieldList()) skin_ = std::min(skin_, lists.nearField().skin());
  require(std::isfinite(options.haloMargin) && options.haloMargin >= 0.0, "halo margin",
          options.haloMargin, "finite and >= 0 [m] (0: the lists' skin)");
  margin_ = options.haloMargin > 0.0 ? options.haloMargin : skin_;
  require(std::isfinite(options.rebalanceThreshold) && options.rebalanceThreshold >= 1.0,
          "rebalance threshold", options.rebalanceThreshold,
          "finite and >= 1 (max / mean busy time; 1: partition at every placement)");
#if defined(__GLIBC__)
  // A redistribution builds its stores anew. glibc maps each block over 128 KiB afresh and
  // unmaps it when freed, so every redistribution page-faulted all of its memory again
  // (after impact at N = 32000 on 2 ranks: the whole run 2.1x slower). Large blocks stay in
  // the heap instead (up to glibc's ceiling of 32 MiB), and the heap is not trimmed.
  mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
#endif
  // Rank r starts with every particle whose index is r modulo the rank count (replicated),
  // or with all it holds (disjoint): a share of the whole, which the first partition and
  // migration put in place.
  const std::size_t n = sys.particles().size();
  owned_.assign(n, 0);
  if (options.start == DecompositionOptions::Start::Disjoint) {
    std::fill(owned_.begin(), owned_.end(), std::uint8_t{1});
    // The ids a feed gives next: above every rank's (one process's nextId).
    unsigned long long next = sys.particles().nextId();
    MPI_Allreduce(MPI_IN_PLACE, &next, 1, MPI_UNSIGNED_LONG_LONG, MPI_MAX, comm_);
    sys.particles().setNextId(next);
  } else {
    for (std::size_t i = static_cast<std::size_t>(rank_); i < n;
         i += static_cast<std::size_t>(ranks_))
      owned_[i] = 1;
  }
  redistribute(sys);
  sys.setParallelHook(this);
}

Decomposition::~Decomposition() {
  if (sys_ && sys_->parallelHook() == this) sys_->setParallelHook(nullptr);
}

double Decomposition::maxDisplacement(const System& sys) const {
  const ParticleStore& s = sys.particles();
  const PeriodicBox& box = sys.interactions().contacts().box();
  double d2 = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (owned_[i]) d2 = std::max(d2, norm2(unwrapped(s, i, box) - placed_[i]));
  return std::sqrt(d2);
}

Decomposition::WaitClock::WaitClock(Decomposition& dec) : d(dec), start(MPI_Wtime()) {}

Decomposition::WaitClock::~WaitClock() {
  const double w = MPI_Wtime() - start;
  d.stats_.waitSeconds += w;
  if (d.inStep_) d.stepWait_ += w;
}

void Decomposition::startStep() {
  inStep_ = true;
  stepStart_ = MPI_Wtime();
  stepWait_ = 0.0;
}

void Decomposition::endStep() {
  if (!inStep_) return;
  inStep_ = false;
  const double busy = std::max(0.0, MPI_Wtime() - stepStart_ - stepWait_);
  intervalBusy_ += busy;
  ++intervalSteps_;
  stats_.busySeconds += busy;
  ++stats_.steps;
}

namespace {

// The slowest rank's busy time over the mean (1 when nothing was measured).
double imbalanceOf(const std::vector<double>& busy) {
  double sum = 0.0, most = 0.0;
  for (const double b : busy) {
    sum += b;
    most = std::max(most, b);
  }
  return sum > 0.0 ? most * static_cast<double>(busy.size()) / sum : 1.0;
}

} // namespace

// Past balanceRows, adjacent rows merge in pairs: the table keeps the whole run, at half the
// resolution each time it fills.
void Decomposition::record(BalanceInterval b) {
  balance_.push_back(std::move(b));
  if (balance_.size() <= std::max<std::size_t>(options_.balanceRows, 2)) return;
  std::vector<BalanceInterval> merged;
  for (std::size_t k = 0; k < balance_.size(); k += 2) {
    if (k + 1 == balance_.size()) {
      merged.push_back(std::move(balance_[k]));
      break;
    }
    BalanceInterval m = std::move(balance_[k]);
    const BalanceInterval& next = balance_[k + 1];
    m.steps += next.steps;
    m.time = next.time;
    m.owned = next.owned;
    for (std::size_t r = 0; r < m.busy.size(); ++r) m.busy[r] += next.busy[r];
    m.imbalance = imbalanceOf(m.busy);
    m.placements += next.placements;
    m.partitions += next.partitions;
    if (!next.shares.empty()) m.shares = next.shares;
    merged.push_back(std::move(m));
  }
  balance_ = std::move(merged);
}

// Every rank's busy time and owned count over the interval, on every rank: the same
// decision everywhere. forced: movement forces a placement (else a balance check, which
// places only when the imbalance passes the threshold). Returns whether Zoltan partitions.
bool Decomposition::closeInterval(const System& sys, bool forced) {
  BalanceInterval b;
  b.firstStep = intervalFirst_;
  b.steps = intervalSteps_;
  b.time = sys.time();
  // The weight stepped, for the speeds: only shares by speed read it.
  double weight = static_cast<double>(stats_.owned);
  if (options_.speedShares && options_.weight == DecompositionOptions::Weight::Pairs) {
    weight = 0.0;
    for (const double w : ownedWeights(sys)) weight += w;
  }
  const double mine[3] = {intervalBusy_, static_cast<double>(stats_.owned), weight};
  const std::size_t n = static_cast<std::size_t>(ranks_);
  std::vector<double> all(3 * n);
  MPI_Allgather(mine, 3, MPI_DOUBLE, all.data(), 3, MPI_DOUBLE, comm_);
  workSince_.resize(n, 0.0);
  busySince_.resize(n, 0.0);
  for (std::size_t r = 0; r < n; ++r) {
    b.busy.push_back(all[3 * r]);
    b.owned.push_back(all[3 * r + 1]);
    workSince_[r] += all[3 * r + 2] * static_cast<double>(b.steps);
    busySince_[r] += all[3 * r];
  }
  b.imbalance = imbalanceOf(b.busy);
  const bool repartition = b.imbalance > options_.rebalanceThreshold;
  b.placements = forced || repartition ? 1 : 0;
  b.partitions = repartition ? 1 : 0;
  if (repartition) {
    chooseShares();
    b.shares = shares_.empty() ? std::vector<double>(n, 1.0 / ranks_) : shares_;
  }
  if (rank_ == 0) record(std::move(b));
  intervalFirst_ += intervalSteps_;
  intervalBusy_ = 0.0;
  intervalSteps_ = 0;
  return repartition;
}

// Speeds from everything since the last partition (one interval is a few steps: noisy).
void Decomposition::chooseShares() {
  const std::size_t n = static_cast<std::size_t>(ranks_);
  shares_.clear();
  std::vector<double> speed(n);
  double total = 0.0;
  for (std::size_t r = 0; r < n; ++r) {
    speed[r] = busySince_[r] > 0.0 ? workSince_[r] / busySince_[r] : 0.0;
    total += speed[r];
  }
  const bool measured =
      options_.speedShares && total > 0.0 &&
      std::all_of(speed.begin(), speed.end(), [](double v) { return std::isfinite(v) && v > 0.0; });
  if (measured) {
    // Shares in proportion to speed, each within [lo, hi], summing to 1: the ones past a
    // bound are held there and the rest scaled to the remainder, until none passes.
    const double lo = 0.5 / ranks_, hi = 2.0 / ranks_;
    for (const double v : speed) shares_.push_back(v / total);
    std::vector<std::uint8_t> held(n, 0);
    for (int pass = 0; pass < ranks_; ++pass) {
      double heldSum = 0.0, freeSum = 0.0;
      for (std::size_t r = 0; r < n; ++r) (held[r] ? heldSum : freeSum) += shares_[r];
      if (!(freeSum > 0.0)) break;
      bool changed = false;
      for (std::size_t r = 0; r < n; ++r) {
        if (held[r]) continue;
        shares_[r] *= (1.0 - heldSum) / freeSum;
        if (shares_[r] < lo || shares_[r] > hi) {
          shares_[r] = std::clamp(shares_[r], lo, hi);
          held[r] = 1;
          changed = true;
        }
      }
      if (!changed) break;
    }
  }
  std::fill(workSince_.begin(), workSince_.end(), 0.0);
  std::fill(busySince_.begin(), busySince_.end(), 0.0);
}

void Decomposition::beforeStep(System& sys) {
  if (ranks_ == 1) return; // nothing to migrate, no ghosts: the placement never goes stale
  endStep();
  // Half the margin: the step that follows may move a particle by the other half before the
  // halo (chosen for the margin) could miss a partner (beforeListUpdate).
  int move = maxDisplacement(sys) > 0.5 * margin_ ? 1 : 0;
  {
    const WaitClock wait(*this);
    MPI_Allreduce(MPI_IN_PLACE, &move, 1, MPI_INT, MPI_MAX, comm_);
  }
  ++stepsSincePlacement_;
  ++stepsSinceBalance_; // the same count on every rank: the same decision
  if (move)
    place(sys);
  else if (options_.balanceEvery > 0 && stepsSinceBalance_ >= options_.balanceEvery) {
    // For balance alone: no movement to adapt the margin to.
    stepsSinceBalance_ = 0;
    if (closeInterval(sys, false)) redistribute(sys, true);
  }
  startStep();
}

void Decomposition::place(System& sys) {
  // The same counts on every rank, so the same margin.
  if (!(options_.haloMargin > 0.0) && options_.adaptMargin) {
    if (stepsSincePlacement_ < DecompositionOptions::kShortPlacement)
      marginSkins_ = std::min(2.0 * marginSkins_, DecompositionOptions::kMaxMarginSkins);
    else if (stepsSincePlacement_ > DecompositionOptions::kLongPlacement)
      marginSkins_ = std::max(1.0, 0.5 * marginSkins_);
  }
  stepsSincePlacement_ = stepsSinceBalance_ = 0;
  redistribute(sys, closeInterval(sys, true));
}

void Decomposition::beforeListUpdate(System& sys) {
  {
    const WaitClock wait(*this);
    refreshGhosts(sys);
  }
  // One process's lists rebuild when any particle has moved more than half the skin since
  // the list's build: the same test over the owned particles, agreed over the ranks.
  const ParticleStore& s = sys.particles();
  const Interactions& lists = sys.interactions();
  int flags[3] = {0, 0, 0}; // rebuild contacts, rebuild near field, halo exceeded
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!owned_[i]) continue;
    if (lists.contacts().movedTooFar(i, s.position(i))) flags[0] = 1;
    if (lists.usesNearFieldList() && lists.nearField().movedTooFar(i, s.position(i))) flags[1] = 1;
  }
  if ((flags[0] || flags[1]) && ranks_ > 1) flags[2] = maxDisplacement(sys) > margin_ ? 1 : 0;
  {
    const WaitClock wait(*this);
    MPI_Allreduce(MPI_IN_PLACE, flags, 3, MPI_INT, MPI_MAX, comm_);
  }
  if (!flags[0] && !flags[1]) return;
  if (flags[2])
    throw SolverError(::electrodem::detail::concat(
                          "distributed run: a particle moved more than the halo margin (", margin_,
                          " m) within one step, beyond what the ghosts cover; accepted: a larger "
                          "margin (DecompositionOptions::haloMargin) or a smaller step"),
                      FailureKind::NonFinite);
  sys.rebuildLists(flags[0] != 0, flags[1] != 0);
  ++stats_.listRebuilds;
}

bool Decomposition::allProcesses(bool mine) {
  const WaitClock wait(*this);
  int all = mine ? 1 : 0;
  MPI_Allreduce(MPI_IN_PLACE, &all, 1, MPI_INT, MPI_MIN, comm_);
  return all != 0;
}

void Decomposition::reduceSums(std::span<ExactSum> sums) {
  const WaitClock wait(*this);
  parallel::allreduce(comm_, sums);
}

void Decomposition::refreshGhosts(System& sys) {
  const double start = MPI_Wtime();
  ParticleStore& s = sys.particles();
  // The buffers are kept: every force evaluation refreshes the ghosts.
  std::vector<Vec3>& out = sendBuffer_;
  std::vector<Vec3>& in = recvBuffer_;
  out.clear();
  for (const std::size_t i : sendIndex_) {
    out.push_back(s.position(i));
    out.push_back(s.velocity(i));
    out.push_back(s.angularVelocity(i));
  }
  alltoall(comm_, out, sendCount_, recvCount_, 3, in);
  for (std::size_t k = 0; k < recvIndex_.size(); ++k) {
    const std::size_t i = recvIndex_[k];
    s.position(i) = in[3 * k];
    s.velocity(i) = in[3 * k + 1];
    s.angularVelocity(i) = in[3 * k + 2];
  }
  ++stats_.exchanges;
  stats_.exchangeSeconds += MPI_Wtime() - start;
}

namespace {

// The owned particles of `sys` (owned[i]) as a store of their own, and each one's payload:
// list references, the integrator's cached force and moment (when caches), walls, pairs.
// lowerOnly: each pair only with its lower particle (a whole-state gather: each pair once).
ParticleStore packOwned(const System& sys, std::span<const std::uint8_t> owned,
                        const IntegratorState* caches, Payload& payload, bool lowerOnly = false) {
  const ParticleStore& s = sys.particles();
  const Interactions& lists = sys.interactions();
  const PairHistory& history = sys.history();
  const std::size_t n = s.size();
  const bool useNear = lists.usesNearFieldList();
  const NeighborListState contactState = lists.contacts().state();
  const NeighborListState nearState = useNear ? lists.nearField().state() : NeighborListState{};
  auto reference = [&](const NeighborListState& st, std::size_t i) {
    return st.reference.empty() ? s.position(i) : st.reference[i];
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
    if (owned[b] && !lowerOnly) pairs[b].push_back({s.id(a), e.spring, e.bonded});
  });
  ParticleStore mine;
  std::vector<std::byte> bytes;
  for (std::size_t i = 0; i < n; ++i) {
    if (!owned[i]) continue;
    mine.append(s, i, sys.forceField().species());
    std::sort(walls[i].begin(), walls[i].end(),
              [](const WallRecord& x, const WallRecord& y) { return x.lowKey < y.lowKey; });
    bytes.clear();
    put(bytes, PayloadHead{reference(contactState, i), useNear ? reference(nearState, i) : Vec3{},
                           caches ? caches->force[i] : Vec3{}, caches ? caches->moment[i] : Vec3{},
                           static_cast<std::uint32_t>(walls[i].size()),
                           static_cast<std::uint32_t>(pairs[i].size())});
    for (const WallRecord& w : walls[i]) put(bytes, w);
    for (const PairRecord& p : pairs[i]) put(bytes, p);
    payload.append(bytes);
  }
  mine.setNextId(std::max(mine.nextId(), s.nextId()));
  return mine;
}

// How far beyond a box the halo reaches. A row built while nothing has moved more than the
// margin D since the placement holds partners within range + skin then: within range +
// skin + 2 D of the placed positions. A row restored at its references at a redistribution
// holds partners within range + skin of the references, both within half the skin of the
// placed positions: within range + 2 skin. Range is at most 2 R_max (contacts, R_i + R_j)
// or the near-field cut-off.
/// The largest radius over every rank's particles (collective).
double largestRadius(MPI_Comm comm, const ParticleStore& mine) {
  double rmax = 0.0;
  for (std::size_t i = 0; i < mine.size(); ++i) rmax = std::max(rmax, mine.radius(i));
  MPI_Allreduce(MPI_IN_PLACE, &rmax, 1, MPI_DOUBLE, MPI_MAX, comm);
  return rmax;
}

/// How far beyond a box its ghosts reach, rmax the largest radius anywhere, the lists' skins
/// those agreed over the ranks.
double haloReach(const System& sys, double rmax, double margin, double contactSkin,
                 double nearSkin) {
  const Interactions& lists = sys.interactions();
  auto listReach = [&](const NeighborList& l, double skin) {
    const CutoffRule& r = l.rule();
    return r.radiusFactor * 2.0 * rmax + r.fixed + skin + std::max(skin, 2.0 * margin);
  };
  double reach = 0.0;
  if (sys.forceField().model().contacts)
    reach = std::max(reach, listReach(lists.contacts(), contactSkin));
  if (lists.usesNearFieldList()) reach = std::max(reach, listReach(lists.nearField(), nearSkin));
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

// Each local particle's partners in the lists (full rows: every pair in both), the work of
// the pair loops it brings (DecompositionOptions::Weight::Pairs).
std::vector<double> Decomposition::ownedWeights(const System& sys) const {
  std::vector<double> w;
  if (options_.weight == DecompositionOptions::Weight::Count) return w;
  const Interactions& lists = sys.interactions();
  for (std::size_t i = 0; i < owned_.size(); ++i) {
    if (!owned_[i]) continue;
    double partners = static_cast<double>(lists.contacts().neighbors(i).size());
    if (lists.usesNearFieldList())
      partners += static_cast<double>(lists.nearField().neighbors(i).size());
    w.push_back(1.0 + partners);
  }
  return w;
}

void Decomposition::redistribute(System& sys, bool repartition) {
  const double start = MPI_Wtime();
  const SpeciesTable& species = sys.forceField().species();
  const bool useNear = sys.interactions().usesNearFieldList();
  // The lists' skins, agreed: an automatic skin (half the smallest radius) comes from the
  // particles of the first build, so the smallest over the ranks is one process's (a
  // disjoint start built each rank's lists over its share), and a rank that held none then
  // (a print's first particles, the cuts kept) has 0 and is left out.
  const double inf = std::numeric_limits<double>::infinity();
  auto held = [&](double skin) { return skin > 0.0 ? skin : inf; };
  double skins[2] = {held(sys.interactions().contacts().skin()),
                     held(useNear ? sys.interactions().nearField().skin() : 0.0)};
  MPI_Allreduce(MPI_IN_PLACE, skins, 2, MPI_DOUBLE, MPI_MIN, comm_);
  const double contactSkin = skins[0] < inf ? skins[0] : 0.0;
  const double nearSkin = skins[1] < inf ? skins[1] : 0.0;
  // The automatic skin is known once the lists were first built with particles (a print
  // starts with none): the margin follows it until then.
  if (!(options_.haloMargin > 0.0)) {
    skin_ = useNear && nearSkin > 0.0 ? std::min(contactSkin, nearSkin) : contactSkin;
    margin_ = marginSkins_ * skin_;
  }
  stats_.margin = margin_;
  // The integrator's per-particle caches travel when every rank has them.
  IntegratorState st;
  if (integrator_) st = integrator_->state();
  const std::size_t n = sys.particles().size();
  const bool caches = allProcesses(st.force.size() == n && st.moment.size() == n);
  Payload payload;
  // Before the packing: the lists are still of the local store the weights read.
  const std::vector<double> weights = ownedWeights(sys);
  ParticleStore mine = packOwned(sys, owned_, caches ? &st : nullptr, payload);

  // Zoltan's boxes for the owned particles where they are now, or the last cuts kept; each
  // to its new owner. (The same choice on every rank: cells_ and the method are.)
  {
    repartition =
        repartition || cells_.empty() || options_.partition.method != PartitionMethod::Rcb;
    const Partition part = repartition ? partition(comm_, mine.positions(), mine.ids(), weights,
                                                   options_.partition, shares_)
                                       : assignToCells(comm_, mine.positions(), cells_);
    if (repartition) ++stats_.partitions;
    boxes_ = part.boxes;
    cells_ = part.cells;
    migrate(comm_, mine, species, part.owner, &payload);
  }

  // The halo. Ghosts go without their periodic shift: the local lists find the images
  // themselves, as one process's lists do, so each particle is held once per rank.
  // One image per side along a periodic axis (selectHalo): an adapted margin shrinks to fit;
  // a given one that does not fit is refused on every rank (the largest radius is global).
  const double rmax = largestRadius(comm_, mine);
  const PeriodicBox& periodic = sys.interactions().contacts().box();
  double shortest = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a)
    if (periodic.axes[static_cast<std::size_t>(a)])
      shortest = std::min(shortest, periodic.length(a));
  double reach = haloReach(sys, rmax, margin_, contactSkin, nearSkin);
  while (!(options_.haloMargin > 0.0) && marginSkins_ > 1.0 && reach + rmax >= shortest) {
    marginSkins_ = std::max(1.0, 0.5 * marginSkins_);
    margin_ = marginSkins_ * skin_;
    reach = haloReach(sys, rmax, margin_, contactSkin, nearSkin);
  }
  stats_.margin = margin_;
  require(reach + rmax < shortest, "halo margin (--halo-margin, DecompositionOptions::haloMargin)",
          margin_,
          ::electrodem::detail::concat("small enough that the halo (", reach,
                                       " m) plus the largest radius stays below the shortest "
                                       "periodic length ",
                                       shortest)
              .c_str());
  std::vector<std::size_t> copyIndex;
  std::vector<int> copyRank;
  for (const GhostSend& g : selectHalo(rank_, mine.positions(), mine.radii(), boxes_, reach,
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
    local.append(takeOwned ? mine : ghosts, takeOwned ? a++ : g++, species);
    owned.push_back(takeOwned ? 1 : 0);
    contacts.reference.push_back(rc);
    if (useNear) near.reference.push_back(rn);
  }
  local.setNextId(std::max(local.nextId(), mine.nextId()));
  PairHistory h = localHistory(mine, payload, local, rank_);
  if (caches) {
    // The owned particles' caches from their payload; the ghosts' are never read.
    st.force.assign(local.size(), Vec3{});
    st.moment.assign(local.size(), Vec3{});
    for (std::size_t a = 0; a < mine.size(); ++a) {
      std::size_t at = 0;
      const auto head = get<PayloadHead>(payload.of(a), at);
      const std::size_t i = indexOfId(local, mine.id(a));
      st.force[i] = head.force;
      st.moment[i] = head.moment;
    }
  }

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
  std::vector<std::uint64_t> recvIds;
  alltoall(comm_, sendIds, sendCount_, recvCount_, 1, recvIds);
  for (const std::uint64_t id : recvIds) recvIndex_.push_back(indexOfId(local, id));

  owned_ = std::move(owned);
  placed_.resize(local.size());
  for (std::size_t i = 0; i < local.size(); ++i) placed_[i] = unwrapped(local, i, periodic);
  stats_.owned = mine.size();
  stats_.ghosts = ghosts.size();
  ++stats_.redistributions;
  const double placed = MPI_Wtime();
  sys.replaceParticles(std::move(local), std::move(h), contacts, near);
  sys.setActive(owned_); // the ghosts' forces are never read: their own pairs are skipped
  stats_.listSeconds += MPI_Wtime() - placed;
  stats_.redistributeSeconds += MPI_Wtime() - start;
  if (integrator_) {
    // Caches not carried are dropped: they were for the old local particles.
    if (!caches) st.force.clear(), st.moment.clear();
    integrator_->restore(st);
  }
}

// One process's removal rebuilt its lists at the present positions (the particle count
// changed): every rank rebuilds its own there, also one that held none of them, with the hook
// off (the ghost exchange is for the old store), before the particles are placed anew.
void Decomposition::removeParticles(Integrator& integ, std::span<const std::uint64_t> ids) {
  System& sys = *sys_;
  const ParticleStore& s = sys.particles();
  std::vector<std::size_t> at;
  for (const std::uint64_t id : ids) {
    const auto it = std::lower_bound(s.ids().begin(), s.ids().end(), id);
    if (it != s.ids().end() && *it == id)
      at.push_back(static_cast<std::size_t>(it - s.ids().begin()));
  }
  sys.setParallelHook(nullptr);
  const std::vector<std::size_t> removed = electrodem::removeParticles(sys, integ, at);
  if (removed.empty()) sys.rebuildLists(true, true);
  sys.setParallelHook(this);
  eraseIndices(owned_, removed);
  eraseIndices(placed_, removed);
  redistribute(sys, false); // the cuts stay: the new balance is measured
}

// Appended on every rank through the hook, as one process appends them (the lists insert them
// unless periodic); not owned while the lists take them in (their rows are not yet listed),
// then rank 0's, and placed with their owners.
void Decomposition::addParticles(Integrator& integ, std::span<const ParticleSpec> specs,
                                 std::span<const std::uint64_t> ids) {
  System& sys = *sys_;
  const std::size_t n0 = sys.particles().size();
  owned_.resize(n0 + specs.size(), 0);
  for (const ParticleSpec& p : specs) placed_.push_back(p.position);
  electrodem::addParticles(sys, integ, specs, ids);
  for (std::size_t i = n0; i < owned_.size(); ++i) owned_[i] = rank_ == 0 ? 1 : 0;
  redistribute(sys, false); // the cuts stay: the new balance is measured
}

namespace {

// The piece of the particles of `all` (sorted by id) with their payload as packOwned packs
// it, each pair once (lowerOnly).
SnapshotPiece pieceOf(const ParticleStore& all, const Payload& payload, std::uint64_t firstAdded,
                      bool useNear, bool caches) {
  SnapshotPiece q;
  q.ids.assign(all.ids().begin(), all.ids().end());
  q.positions.assign(all.positions().begin(), all.positions().end());
  q.velocities.assign(all.velocities().begin(), all.velocities().end());
  q.angularVelocities.assign(all.angularVelocities().begin(), all.angularVelocities().end());
  q.images.assign(all.images().begin(), all.images().end());
  for (std::size_t a = 0; a < all.size(); ++a) {
    if (all.id(a) >= firstAdded) {
      ParticleSpec p = all.spec(a);
      p.position = p.velocity = p.angularVelocity = Vec3{};
      q.addedIds.push_back(all.id(a));
      q.added.push_back(p);
    }
    const std::span<const std::byte> b = payload.of(a);
    std::size_t at = 0;
    const auto head = get<PayloadHead>(b, at);
    q.contactReferences.push_back(head.refContacts);
    if (useNear) q.nearReferences.push_back(head.refNear);
    if (caches) {
      q.forces.push_back(head.force);
      q.moments.push_back(head.moment);
    }
    for (std::uint32_t k = 0; k < head.walls; ++k) {
      const auto w = get<WallRecord>(b, at);
      q.walls.push_back({all.id(a), static_cast<std::uint32_t>(w.lowKey), w.bonded != 0, w.spring});
    }
    for (std::uint32_t k = 0; k < head.pairs; ++k) {
      const auto p = get<PairRecord>(b, at);
      q.pairs.push_back({all.id(a), p.partner, p.bonded != 0, p.spring});
    }
  }
  return q;
}

} // namespace

SnapshotPiece Decomposition::packPiece(const Integrator& integ, Snapshot& head, int root,
                                       bool toRoot) const {
  const System& sys = *sys_;
  IntegratorState st = integ.state();
  const std::size_t n = sys.particles().size();
  int caches = st.force.size() == n && st.moment.size() == n ? 1 : 0;
  MPI_Allreduce(MPI_IN_PLACE, &caches, 1, MPI_INT, MPI_MIN, comm_);
  Payload payload;
  ParticleStore all = packOwned(sys, owned_, caches ? &st : nullptr, payload, true);
  if (toRoot) {
    const std::vector<int> owner(all.size(), root);
    migrate(comm_, all, sys.forceField().species(), owner, &payload);
  } else {
    // The next id of the whole state: the largest over the ranks (as migrate agrees it).
    std::uint64_t next = all.nextId();
    MPI_Allreduce(MPI_IN_PLACE, &next, 1, MPI_UINT64_T, MPI_MAX, comm_);
    all.setNextId(next);
  }
  // What capture() of one process holding every particle in id order gives, but the
  // particles: the time, the next id, the lists' skins (and the near field's whole state
  // when it keeps no list), the integrator's state without its caches.
  const bool useNear = sys.interactions().usesNearFieldList();
  head = Snapshot{};
  head.time = sys.time();
  head.nextId = all.nextId();
  head.contacts.skin = sys.interactions().contacts().skin();
  head.nearField =
      useNear ? NeighborListState{.skin = sys.interactions().nearField().skin(), .reference = {}}
              : sys.interactions().nearField().state();
  st.force.clear();
  st.moment.clear();
  head.integrator = std::move(st);
  return pieceOf(all, payload, sys.firstAddedId(), useNear, caches != 0);
}

Snapshot Decomposition::capture(const Integrator& integ, int root) const {
  Snapshot head;
  const SnapshotPiece whole = packPiece(integ, head, root, true);
  if (rank_ != root) return {};
  return mergePieces(std::move(head), std::span(&whole, 1));
}

SnapshotPiece Decomposition::capturePiece(const Integrator& integ, Snapshot& head) const {
  return packPiece(integ, head, 0, false);
}

ParticleStore Decomposition::gather(int root) const {
  const ParticleStore& s = sys_->particles();
  ParticleStore mine;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (owned_[i]) mine.append(s, i, sys_->forceField().species());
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
