// What the run loop observes of a distributed state without gathering it (docs/parallel.md,
// "Running distributed"): each rank counts its share (sim/observables.hpp observeShare: the
// pairs and bonds of which it owns the lower particle, the walls of its own particles), the
// counts are summed and the largest overlaps taken on one rank, and the connected groups are
// joined over the ranks through the particles that two ranks both hold. Integers and maxima:
// one process's observables, bit for bit.
#include "electrodem/core/disjoint_sets.hpp"
#include "electrodem/parallel/decomposition.hpp"
#include "electrodem/parallel/reduce.hpp"
#include "electrodem/sim/deposit.hpp"
#include "electrodem/sim/domain.hpp"
#include "electrodem/sim/observables.hpp"
#include "wire.hpp"

#include <algorithm>
#include <array>

namespace electrodem::parallel {

namespace {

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

namespace {

// This rank's share as connected groups: every edge (contact or bond) with a counted lower
// end (observeShare; the others are united on their lower end's owner), the owned particles
// each group holds, and whether it is open: it holds a particle another rank holds too (a
// ghost here, or an owned particle that is a ghost elsewhere), through which it may join
// groups of other ranks.
struct ShareGroups {
  DisjointSets sets;
  Observables obs;
  std::vector<std::uint8_t> shared, open;
  std::vector<std::uint64_t> ownedIn; ///< per group root
  /// (root, id) of the shared particles of the open groups with an owned particle, by root
  /// (a ghost alone, with no owned particle, is no group of this rank's).
  std::vector<std::pair<std::size_t, std::uint64_t>> members;
};

ShareGroups shareGroups(const System& sys, std::span<const std::uint8_t> owned,
                        std::span<const std::size_t> sendIndex) {
  const ParticleStore& s = sys.particles();
  const std::size_t n = s.size();
  ShareGroups g{DisjointSets(n),
                {},
                std::vector<std::uint8_t>(n, 0),
                std::vector<std::uint8_t>(n, 0),
                std::vector<std::uint64_t>(n, 0),
                {}};
  g.obs = observeShare(sys, owned, g.sets);
  for (std::size_t i = 0; i < n; ++i) g.shared[i] = owned[i] ? 0 : 1;
  for (const std::size_t i : sendIndex) g.shared[i] = 1;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t r = g.sets.find(i);
    if (owned[i]) ++g.ownedIn[r];
    if (g.shared[i]) g.open[r] = 1;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t r = g.sets.find(i);
    if (g.shared[i] && g.ownedIn[r] > 0) g.members.emplace_back(r, s.id(i));
  }
  std::sort(g.members.begin(), g.members.end());
  return g;
}

// Appends, per open group (members grouped by root), value(root), the shared count and the ids.
template <class Value>
void putOpenGroups(const ShareGroups& g, std::vector<std::uint64_t>& words, Value value) {
  for (std::size_t a = 0; a < g.members.size();) {
    std::size_t b = a;
    while (b < g.members.size() && g.members[b].first == g.members[a].first) ++b;
    words.push_back(value(g.members[a].first));
    words.push_back(b - a);
    for (std::size_t k = a; k < b; ++k) words.push_back(g.members[k].second);
    a = b;
  }
}

// Every rank's open groups (from word `head` of each rank's words on), joined through the
// ids they share: per group its value and its joined group's index (0 ... count - 1).
struct Joined {
  std::vector<std::uint64_t> value;
  std::vector<std::size_t> group;
  std::size_t count = 0;
};

Joined joinOpenGroups(const std::vector<std::vector<std::uint64_t>>& all, std::size_t head) {
  struct Group {
    std::size_t first, count; // its ids in `ids`
  };
  std::vector<Group> groups;
  std::vector<std::uint64_t> ids;
  Joined out;
  for (const std::vector<std::uint64_t>& w : all)
    for (std::size_t at = head; at < w.size();) {
      const std::size_t count = w[at + 1];
      out.value.push_back(w[at]);
      groups.push_back({ids.size(), count});
      ids.insert(ids.end(), w.begin() + static_cast<std::ptrdiff_t>(at + 2),
                 w.begin() + static_cast<std::ptrdiff_t>(at + 2 + count));
      at += 2 + count;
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
  // Each joined group numbered by its first appearance.
  std::vector<std::size_t> number(nodes.size(), nodes.size());
  for (const Group& g : groups) {
    std::size_t& k = number[joined.find(node(ids[g.first]))];
    if (k == nodes.size()) k = out.count++;
    out.group.push_back(k);
  }
  return out;
}

} // namespace

Observables Decomposition::observe(int root) const {
  ShareGroups g = shareGroups(*sys_, owned_, sendIndex_);
  const Observables& obs = g.obs;
  const std::size_t n = sys_->particles().size();
  std::vector<std::uint64_t> words(kHead, 0);
  words[kContacts] = obs.contacts;
  words[kWallContacts] = obs.wallContacts;
  words[kBonds] = obs.bonds;
  words[kOnWall] = obs.substrateContacts;
  for (std::size_t i = 0; i < n; ++i) {
    if (g.sets.find(i) != i || g.ownedIn[i] == 0 || g.open[i]) continue;
    ++words[kWhole];
    if (g.ownedIn[i] >= kBigCluster) ++words[kWholeBig];
    words[kLargest] = std::max<std::uint64_t>(words[kLargest], g.ownedIn[i]);
  }
  // Open groups with their owned counts.
  putOpenGroups(g, words, [&](std::size_t r) { return g.ownedIn[r]; });
  std::array<double, 2> eps{obs.largestEps, obs.largestActingEps};
  MPI_Reduce(rank_ == root ? MPI_IN_PLACE : eps.data(), eps.data(), 2, MPI_DOUBLE, MPI_MAX, root,
             comm_);
  const std::vector<std::vector<std::uint64_t>> all = detail::gatherPerRank(comm_, words, root);
  if (rank_ != root) return {};

  Observables out;
  out.largestEps = eps[0];
  out.largestActingEps = eps[1];
  for (const std::vector<std::uint64_t>& w : all) {
    out.contacts += w[kContacts];
    out.wallContacts += w[kWallContacts];
    out.bonds += w[kBonds];
    out.substrateContacts += w[kOnWall];
    out.clusters += w[kWhole];
    out.clustersAtLeast20 += w[kWholeBig];
    out.largestCluster = std::max<std::size_t>(out.largestCluster, w[kLargest]);
  }
  // The open groups of every rank, joined by the ids they share.
  const Joined j = joinOpenGroups(all, kHead);
  std::vector<std::uint64_t> size(j.count, 0);
  for (std::size_t k = 0; k < j.group.size(); ++k) size[j.group[k]] += j.value[k];
  for (const std::uint64_t sz : size) {
    ++out.clusters;
    if (sz >= kBigCluster) ++out.clustersAtLeast20;
    out.largestCluster = std::max<std::size_t>(out.largestCluster, sz);
  }
  return out;
}

bool Decomposition::anyFarRemovable(std::span<const Vec3> nozzles, double distance,
                                    bool inFlightOnly) const {
  const System& sys = *sys_;
  const ParticleStore& s = sys.particles();
  const std::size_t n = s.size();
  const PeriodicBox& box = sys.interactions().contacts().box();
  std::vector<std::uint8_t> far(n, 0);
  int any = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (owned_[i] && farFromAll(s.position(i), nozzles, distance, &box)) any = far[i] = 1;
  MPI_Allreduce(MPI_IN_PLACE, &any, 1, MPI_INT, MPI_MAX, comm_);
  if (!any || !inFlightOnly) return any != 0;
  // In flight: far, and in a group of contacts and bonds without a particle deposited
  // (touching a wall or bonded to one: depositFlags with gap 0, sim/deposit.hpp), the groups
  // joined over the ranks; each rank knows whether its own particles are deposited.
  ShareGroups g = shareGroups(sys, owned_, sendIndex_);
  const std::vector<std::uint8_t> deposited = depositedFlags(sys, 0.0, owned_);
  std::vector<std::uint8_t> held(n, 0), candidate(n, 0); // per group root
  for (std::size_t i = 0; i < n; ++i) {
    if (!owned_[i]) continue;
    const std::size_t r = g.sets.find(i);
    if (deposited[i]) held[r] = 1;
    if (far[i]) candidate[r] = 1;
  }
  // A group wholly here decides here; an open one is joined on rank 0, its words saying
  // whether it holds a deposited particle (bit 0) and a far one (bit 1).
  int removable = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (g.sets.find(i) == i && g.ownedIn[i] > 0 && !g.open[i] && candidate[i] && !held[i])
      removable = 1;
  std::vector<std::uint64_t> words{0};
  putOpenGroups(g, words, [&](std::size_t r) {
    return std::uint64_t{held[r]} | (std::uint64_t{candidate[r]} << 1);
  });
  const std::vector<std::vector<std::uint64_t>> all = detail::gatherPerRank(comm_, words, 0);
  if (rank_ == 0) {
    const Joined j = joinOpenGroups(all, 1);
    std::vector<std::uint64_t> flags(j.count, 0);
    for (std::size_t k = 0; k < j.group.size(); ++k) flags[j.group[k]] |= j.value[k];
    for (const std::uint64_t f : flags)
      if (f == 2) removable = 1; // a far particle, nothing deposited
  }
  MPI_Allreduce(MPI_IN_PLACE, &removable, 1, MPI_INT, MPI_MAX, comm_);
  return removable != 0;
}

std::pair<double, double> Decomposition::kineticEnergies() const {
  std::array<ExactSum, 2> sums;
  addKineticEnergies(sys_->particles(), owned_, sums[0], sums[1]);
  allreduce(comm_, sums);
  return {sums[0].value(), sums[1].value()};
}

} // namespace electrodem::parallel
