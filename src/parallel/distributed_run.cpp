// The run loop's distribution over MPI ranks: the whole state on rank 0 when it is needed,
// reductions otherwise, decisions to all.
#include "electrodem/parallel/distributed_run.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/sim/snapshot.hpp"
#include "wire.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <type_traits>

namespace electrodem::parallel {

namespace {

static_assert(std::is_trivially_copyable_v<ParticleSpec>);
static_assert(std::is_trivially_copyable_v<Impact>);
static_assert(std::is_trivially_copyable_v<PieceDigest>);

template <class T>
void put(std::vector<char>& out, const T& v) {
  static_assert(std::is_trivially_copyable_v<T>);
  const auto* p = reinterpret_cast<const char*>(&v);
  out.insert(out.end(), p, p + sizeof(T));
}
template <class T>
void putAll(std::vector<char>& out, const std::vector<T>& v) {
  put(out, static_cast<std::uint64_t>(v.size()));
  for (const T& x : v) put(out, x);
}
template <class T>
T get(const std::vector<char>& in, std::size_t& at) {
  T v;
  require(at + sizeof(T) <= in.size(), "distributed step decision size", in.size(),
          "the bytes rank 0 sent");
  std::memcpy(&v, in.data() + at, sizeof(T));
  at += sizeof(T);
  return v;
}
template <class T>
void getAll(const std::vector<char>& in, std::size_t& at, std::vector<T>& v) {
  v.resize(static_cast<std::size_t>(get<std::uint64_t>(in, at)));
  for (T& x : v) x = get<T>(in, at);
}

} // namespace

DistributedRun::DistributedRun(MPI_Comm comm, System& local, Integrator& integ, System* whole,
                               Integrator* wholeIntegrator, const DecompositionOptions& options)
    : comm_(comm), local_(local), integ_(integ), whole_(whole), wholeInteg_(wholeIntegrator),
      reported_(local), decomposition_(comm, local, &integ, options) {
  MPI_Comm_rank(comm_, &rank_);
  require(rank_ != 0 || (whole_ && wholeInteg_), "the whole state of a distributed run",
          "none on rank 0", "a System and an integrator of the scenario on rank 0");
}

// The gathered Snapshot is one process's (Decomposition::capture); restoring it into the
// whole System gives that process's state, lists and integrator caches.
System& DistributedRun::refresh(bool exact) {
  decomposition_.endStep(); // the step's busy time ends here: the outputs' work is not in it
  const double start = MPI_Wtime();
  const Snapshot snap = decomposition_.capture(integ_, 0);
  // Between exact refreshes the whole System keeps its own lists (a list build per step was
  // most of a gather's cost: at N = 2000, 3.2 of 3.8 ms).
  if (rank_ == 0 && (exact || !restoreMotion(snap, *whole_, *wholeInteg_)))
    restore(snap, *whole_, *wholeInteg_);
  refreshSeconds_ += MPI_Wtime() - start;
  return whole();
}

std::pair<double, double> DistributedRun::kineticEnergies() {
  const double start = MPI_Wtime();
  const std::pair<double, double> e = decomposition_.kineticEnergies();
  reducedSeconds_ += MPI_Wtime() - start;
  return e;
}

Observables DistributedRun::observe() {
  const double start = MPI_Wtime();
  const Observables o = decomposition_.observe(0);
  reducedSeconds_ += MPI_Wtime() - start;
  return o;
}

// Each rank's new wall contacts among its own particles, on rank 0 in id order: the order
// in which one process, its store in id order, records them.
std::vector<Impact> DistributedRun::impacts() {
  const double start = MPI_Wtime();
  const std::vector<Impact> mine = reported_.observe(local_, decomposition_.ownedMask());
  std::vector<Impact> all = detail::gatherToRoot(comm_, mine, 0);
  std::sort(all.begin(), all.end(), [](const Impact& a, const Impact& b) { return a.id < b.id; });
  reducedSeconds_ += MPI_Wtime() - start;
  return all;
}

bool DistributedRun::anyOutside(const DomainBox& box) {
  const double start = MPI_Wtime();
  const ParticleStore& s = local_.particles();
  const std::span<const std::uint8_t> owned = decomposition_.ownedMask();
  int any = 0;
  for (std::size_t i = 0; i < s.size() && !any; ++i)
    if (owned[i] && !box.contains(s.position(i))) any = 1;
  MPI_Allreduce(MPI_IN_PLACE, &any, 1, MPI_INT, MPI_MAX, comm_);
  reducedSeconds_ += MPI_Wtime() - start;
  return any != 0;
}

bool DistributedRun::anyFarRemovable(std::span<const Vec3> nozzles, double distance,
                                     bool inFlightOnly) {
  const double start = MPI_Wtime();
  const bool any = decomposition_.anyFarRemovable(nozzles, distance, inFlightOnly);
  reducedSeconds_ += MPI_Wtime() - start;
  return any;
}

void DistributedRun::gatherNearExits(std::span<const ExitReach> exits, const PeriodicBox& box,
                                     std::vector<Vec3>& centres, std::vector<double>& radii) {
  const double start = MPI_Wtime();
  struct Kept {
    std::uint64_t id;
    Vec3 centre;
    double radius;
  };
  const ParticleStore& s = local_.particles();
  const std::span<const std::uint8_t> owned = decomposition_.ownedMask();
  std::vector<Kept> mine;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (owned[i] && std::any_of(exits.begin(), exits.end(), [&](const ExitReach& e) {
          return e.mayBlock(s.position(i), s.radius(i), &box);
        }))
      mine.push_back({s.id(i), s.position(i), s.radius(i)});
  std::vector<Kept> all = detail::gatherToRoot(comm_, mine, 0);
  std::sort(all.begin(), all.end(), [](const Kept& a, const Kept& b) { return a.id < b.id; });
  centres.clear();
  radii.clear();
  for (const Kept& k : all) {
    centres.push_back(k.centre);
    radii.push_back(k.radius);
  }
  reducedSeconds_ += MPI_Wtime() - start;
}

SnapshotPiece DistributedRun::capturePiece(Snapshot& head) {
  decomposition_.endStep();
  const double start = MPI_Wtime();
  SnapshotPiece piece = decomposition_.capturePiece(integ_, head);
  pieceSeconds_ += MPI_Wtime() - start;
  return piece;
}

std::vector<PieceDigest> DistributedRun::gatherDigests(const PieceDigest& mine) {
  return detail::gatherToRoot(comm_, std::vector<PieceDigest>{mine}, 0);
}

Snapshot DistributedRun::gatherPieces(const SnapshotPiece& mine, Snapshot head) {
  const double start = MPI_Wtime();
  std::vector<SnapshotPiece> pieces;
  const auto field = [&](auto member) {
    auto all = detail::gatherPerRank(comm_, mine.*member, 0);
    if (rank_ != 0) return;
    pieces.resize(all.size());
    for (std::size_t r = 0; r < all.size(); ++r) pieces[r].*member = std::move(all[r]);
  };
  field(&SnapshotPiece::ids);
  field(&SnapshotPiece::positions);
  field(&SnapshotPiece::velocities);
  field(&SnapshotPiece::angularVelocities);
  field(&SnapshotPiece::images);
  field(&SnapshotPiece::contactReferences);
  field(&SnapshotPiece::nearReferences);
  field(&SnapshotPiece::forces);
  field(&SnapshotPiece::moments);
  field(&SnapshotPiece::addedIds);
  field(&SnapshotPiece::added);
  field(&SnapshotPiece::pairs);
  field(&SnapshotPiece::walls);
  Snapshot out = rank_ == 0 ? mergePieces(std::move(head), pieces) : Snapshot{};
  refreshSeconds_ += MPI_Wtime() - start;
  return out;
}

void DistributedRun::share(StepDecision& d) {
  const double start = MPI_Wtime();
  std::vector<char> bytes;
  if (rank_ == 0) {
    putAll(bytes, d.removed);
    putAll(bytes, d.added);
    putAll(bytes, d.addedIds);
    put(bytes, static_cast<std::uint8_t>(d.failed));
    put(bytes, d.kind);
    put(bytes, static_cast<std::uint8_t>(d.stop));
    put(bytes, static_cast<std::uint8_t>(d.abort));
    put(bytes, static_cast<std::uint8_t>(d.checkpoint));
    put(bytes, static_cast<std::uint8_t>(d.keep));
    bytes.insert(bytes.end(), d.message.begin(), d.message.end());
  }
  std::uint64_t size = bytes.size();
  MPI_Bcast(&size, 1, MPI_UINT64_T, 0, comm_);
  bytes.resize(static_cast<std::size_t>(size));
  MPI_Bcast(bytes.data(), static_cast<int>(size), MPI_CHAR, 0, comm_);
  shareSeconds_ += MPI_Wtime() - start;
  if (rank_ == 0) return;
  std::size_t at = 0;
  getAll(bytes, at, d.removed);
  getAll(bytes, at, d.added);
  getAll(bytes, at, d.addedIds);
  d.failed = get<std::uint8_t>(bytes, at) != 0;
  d.kind = get<FailureKind>(bytes, at);
  d.stop = get<std::uint8_t>(bytes, at) != 0;
  d.abort = get<std::uint8_t>(bytes, at) != 0;
  d.checkpoint = get<std::uint8_t>(bytes, at) != 0;
  d.keep = get<std::uint8_t>(bytes, at) != 0;
  d.message.assign(bytes.begin() + static_cast<std::ptrdiff_t>(at), bytes.end());
}

// Removals first, then insertions: the order in which one process made them (the removed
// particles left before the feeds drew against the rest).
void DistributedRun::apply(const StepDecision& d) {
  const double start = MPI_Wtime();
  if (!d.removed.empty()) decomposition_.removeParticles(integ_, d.removed);
  if (!d.added.empty()) decomposition_.addParticles(integ_, d.added, d.addedIds);
  applySeconds_ += MPI_Wtime() - start;
}

std::string DistributedRun::costs() const {
  const DecompositionStats& st = decomposition_.stats();
  char line[600];
  std::snprintf(line, sizeof line,
                "rank %d: %zu owned, %zu ghosts, halo margin %.3g m; wall s: steps busy %.3g "
                "(%zu steps) and waiting %.3g, whole-state gathers %.3g, checkpoint pieces %.3g, "
                "reduced observables %.3g, decisions "
                "%.3g (waits included), insertions and removals %.3g, ghost refreshes %.3g "
                "(%zu), redistributions %.3g (%zu, %zu partitioned), list rebuilds %zu",
                rank_, st.owned, st.ghosts, st.margin, st.busySeconds, st.steps, st.waitSeconds,
                refreshSeconds_, pieceSeconds_, reducedSeconds_, shareSeconds_, applySeconds_,
                st.exchangeSeconds, st.exchanges, st.redistributeSeconds, st.redistributions,
                st.partitions, st.listRebuilds);
  return line;
}

std::string DistributedRun::balanceTable() const {
  const std::vector<BalanceInterval>& rows = decomposition_.balance();
  if (rank_ != 0 || rows.empty()) return {};
  const std::size_t ranks = rows.front().busy.size();
  std::string csv = "first_step,steps,t,imbalance,placements,partitioned";
  for (std::size_t r = 0; r < ranks; ++r) csv += ",busy_ms_per_step_" + std::to_string(r);
  for (std::size_t r = 0; r < ranks; ++r) csv += ",owned_" + std::to_string(r);
  for (std::size_t r = 0; r < ranks; ++r) csv += ",share_" + std::to_string(r);
  csv += "\n";
  char cell[64];
  for (const BalanceInterval& b : rows) {
    std::snprintf(cell, sizeof cell, "%zu,%zu,%.9g,%.6f,%zu,%zu", b.firstStep, b.steps, b.time,
                  b.imbalance, b.placements, b.partitions);
    csv += cell;
    for (const double s : b.busy) {
      std::snprintf(cell, sizeof cell, ",%.4f",
                    b.steps ? 1e3 * s / static_cast<double>(b.steps) : 0.0);
      csv += cell;
    }
    for (const double n : b.owned) {
      std::snprintf(cell, sizeof cell, ",%.0f", n);
      csv += cell;
    }
    for (std::size_t r = 0; r < ranks; ++r) {
      cell[0] = '\0';
      if (!b.shares.empty()) std::snprintf(cell, sizeof cell, "%.4f", b.shares[r]);
      csv += ",";
      csv += cell;
    }
    csv += "\n";
  }
  return csv;
}

} // namespace electrodem::parallel
