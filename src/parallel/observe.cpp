// What the run loop observes of a distributed state without gathering it (docs/parallel.md,
// "Running distributed"): each rank counts its share (sim/observables.hpp observeShare: the
// pairs and bonds of which it owns the lower particle, the walls of its own particles), the
// counts are summed and the largest overlaps taken on one rank, and the connected groups are
// joined over the ranks through the particles that two ranks both hold. Integers and maxima:
// one process's observables, bit for bit.
#include "electrodem/core/disjoint_sets.hpp"
#include "electrodem/parallel/decomposition.hpp"
#include "electrodem/parallel/reduce.hpp"
#include "electrodem/sim/observables.hpp"
#include "wire.hpp"

#include <algorithm>
#include <array>

namespace electrodem::parallel {

namespace {

// Every rank's words, one vector per rank, on `root` (empty elsewhere).
std::vector<std::vector<std::uint64_t>>
gatherWords(MPI_Comm comm, const std::vector<std::uint64_t>& mine, int root) {
  std::vector<std::size_t> counts;
  const std::vector<std::uint64_t> all = detail::gatherToRoot(comm, mine, root, &counts);
  std::vector<std::vector<std::uint64_t>> out;
  std::size_t at = 0;
  for (const std::size_t c : counts) {
    out.emplace_back(all.begin() + static_cast<std::ptrdiff_t>(at),
                     all.begin() + static_cast<std::ptrdiff_t>(at + c));
    at += c;
  }
  return out;
}

// The words a rank sends: its counts, then per connected group of its particles that holds a
// particle another rank also holds (an open group): its owned particles, the number of those
// shared particles and their ids. Groups without one are whole on this rank: only counted.
enum Word : std::size_t {
  kContacts,
  kWallContacts,
  kBonds,
  kOnWall,
  kWhole,
  kWholeBig,
  kLargest,
  kHead
};

} // namespace

Observables Decomposition::observe(int root) const {
  const System& sys = *sys_;
  const ParticleStore& s = sys.particles();
  const std::size_t n = s.size();
  DisjointSets sets(n);
  Observables obs = observeShare(sys, owned_, sets);
  // Shared: a ghost here, or an owned particle that is a ghost elsewhere.
  std::vector<std::uint8_t> shared(n, 0);
  for (std::size_t i = 0; i < n; ++i) shared[i] = owned_[i] ? 0 : 1;
  for (const std::size_t i : sendIndex_) shared[i] = 1;
  std::vector<std::uint64_t> ownedIn(n, 0);
  std::vector<std::uint8_t> open(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t r = sets.find(i);
    if (owned_[i]) ++ownedIn[r];
    if (shared[i]) open[r] = 1;
  }
  std::vector<std::uint64_t> words(kHead, 0);
  words[kContacts] = obs.contacts;
  words[kWallContacts] = obs.wallContacts;
  words[kBonds] = obs.bonds;
  words[kOnWall] = obs.substrateContacts;
  for (std::size_t i = 0; i < n; ++i) {
    if (sets.find(i) != i || ownedIn[i] == 0 || open[i]) continue;
    ++words[kWhole];
    if (ownedIn[i] >= kBigCluster) ++words[kWholeBig];
    words[kLargest] = std::max<std::uint64_t>(words[kLargest], ownedIn[i]);
  }
  // Open groups (a ghost alone, with no owned particle, is no group of this rank's).
  std::vector<std::pair<std::size_t, std::uint64_t>> members; // (root, id), by root
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t r = sets.find(i);
    if (shared[i] && ownedIn[r] > 0) members.emplace_back(r, s.id(i));
  }
  std::sort(members.begin(), members.end());
  for (std::size_t a = 0; a < members.size();) {
    std::size_t b = a;
    while (b < members.size() && members[b].first == members[a].first) ++b;
    words.push_back(ownedIn[members[a].first]);
    words.push_back(b - a);
    for (std::size_t k = a; k < b; ++k) words.push_back(members[k].second);
    a = b;
  }
  std::array<double, 2> eps{obs.largestEps, obs.largestActingEps};
  MPI_Reduce(rank_ == root ? MPI_IN_PLACE : eps.data(), eps.data(), 2, MPI_DOUBLE, MPI_MAX, root,
             comm_);
  const std::vector<std::vector<std::uint64_t>> all = gatherWords(comm_, words, root);
  if (rank_ != root) return {};

  Observables out;
  out.largestEps = eps[0];
  out.largestActingEps = eps[1];
  // The open groups of every rank, joined by the ids they share.
  struct Group {
    std::uint64_t owned;
    std::size_t first, count; // its ids in `ids`
  };
  std::vector<Group> groups;
  std::vector<std::uint64_t> ids;
  for (const std::vector<std::uint64_t>& w : all) {
    out.contacts += w[kContacts];
    out.wallContacts += w[kWallContacts];
    out.bonds += w[kBonds];
    out.substrateContacts += w[kOnWall];
    out.clusters += w[kWhole];
    out.clustersAtLeast20 += w[kWholeBig];
    out.largestCluster = std::max<std::size_t>(out.largestCluster, w[kLargest]);
    for (std::size_t at = kHead; at < w.size();) {
      const std::size_t count = w[at + 1];
      groups.push_back({w[at], ids.size(), count});
      ids.insert(ids.end(), w.begin() + static_cast<std::ptrdiff_t>(at + 2),
                 w.begin() + static_cast<std::ptrdiff_t>(at + 2 + count));
      at += 2 + count;
    }
  }
  std::vector<std::uint64_t> nodes = ids;
  std::sort(nodes.begin(), nodes.end());
  nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
  auto node = [&](std::uint64_t id) {
    return static_cast<std::size_t>(std::lower_bound(nodes.begin(), nodes.end(), id) -
                                    nodes.begin());
  };
  DisjointSets joined(nodes.size());
  for (const Group& g : groups)
    for (std::size_t k = 1; k < g.count; ++k)
      joined.unite(node(ids[g.first]), node(ids[g.first + k]));
  std::vector<std::uint64_t> size(nodes.size(), 0);
  for (const Group& g : groups) size[joined.find(node(ids[g.first]))] += g.owned;
  for (const std::uint64_t sz : size) {
    if (sz == 0) continue; // not a root
    ++out.clusters;
    if (sz >= kBigCluster) ++out.clustersAtLeast20;
    out.largestCluster = std::max<std::size_t>(out.largestCluster, sz);
  }
  return out;
}

std::pair<double, double> Decomposition::kineticEnergies() const {
  std::array<ExactSum, 2> sums;
  addKineticEnergies(sys_->particles(), owned_, sums[0], sums[1]);
  allreduce(comm_, sums);
  return {sums[0].value(), sums[1].value()};
}

} // namespace electrodem::parallel
