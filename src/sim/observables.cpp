#include "electrodem/sim/observables.hpp"

#include "electrodem/core/disjoint_sets.hpp"
#include "electrodem/geometry/contact_geometry.hpp"
#include "electrodem/system/system.hpp"

#include <algorithm>
#include <numeric>
#include <optional>

namespace electrodem {

namespace {

/// True when the list covers every pair with d < R_i + R_j at the current positions.
bool listIsCurrent(const NeighborList& list, const ParticleStore& s) {
  for (std::size_t i = 0; i < s.size(); ++i)
    if (list.movedTooFar(i, s.position(i))) return false;
  return true;
}

} // namespace

namespace {

// The counting pass of analyze() and observeShare() over the particles with counted[i] != 0
// (all when empty): each pair and pair bond from its lower particle, the wall contacts and
// wall bonds of each counted particle; every edge (contact or bond) into `sets`; the counts
// per particle when asked.
void countPass(const System& sys, std::span<const std::uint8_t> counted, Observables& obs,
               DisjointSets& sets, std::vector<std::uint32_t>* contactCount,
               std::vector<std::uint32_t>* bondCount) {
  const ParticleStore& s = sys.particles();
  const std::size_t n = s.size();
  auto isCounted = [&](std::size_t i) { return counted.empty() || counted[i] != 0; };
  auto add = [](std::vector<std::uint32_t>* c, std::size_t i) {
    if (c) ++(*c)[i];
  };

  // Particle-particle contacts from the contact list (range R_i + R_j plus skin).
  const NeighborList* list = &sys.interactions().contacts();
  std::optional<NeighborList> own;
  if (n > 0 && !listIsCurrent(*list, s)) {
    NeighborSettings st;
    st.periodic = list->box();
    own.emplace(CutoffRule{.radiusFactor = 1.0, .fixed = 0.0}, st);
    own->build(s);
    list = &*own;
  }
  const bool contactsAct = sys.forceField().model().contacts;
  for (std::size_t i = 0; i < n; ++i) {
    if (!isCounted(i)) continue;
    const auto partners = list->neighbors(i);
    for (std::size_t k = 0; k < partners.size(); ++k) {
      const std::uint32_t j = partners[k];
      if (j <= i) continue;
      const Vec3 rj = s.position(j) + list->partnerShift(list->entryBegin(i) + k);
      // Most entries are within the skin only: rejected before pairGeometry's square root and
      // division, with the margin ForceField's pair loop uses (its decision, d > R_i + R_j).
      const double sumR = s.radius(i) + s.radius(j);
      if (norm2(rj - s.position(i)) > sumR * sumR * (1.0 + 1e-12)) continue;
      const ContactGeometry g = pairGeometry(s.position(i), s.radius(i), rj, s.radius(j));
      if (!(g.delta > 0.0)) continue;
      ++obs.contacts;
      add(contactCount, i);
      add(contactCount, j);
      obs.largestEps = std::max(obs.largestEps, g.eps);
      if (contactsAct) obs.largestActingEps = std::max(obs.largestActingEps, g.eps);
      sets.unite(i, j);
    }
  }

  // Walls.
  const auto& walls = sys.forceField().model().walls;
  for (std::size_t i = 0; i < n; ++i) {
    if (!isCounted(i)) continue;
    bool onWall = false;
    for (const Wall& w : walls)
      forEachWallContact(s.position(i), s.radius(i), w, [&](const WallContact& c) {
        ++obs.wallContacts;
        add(contactCount, i);
        obs.largestEps = std::max(obs.largestEps, c.g.eps);
        obs.largestActingEps = std::max(obs.largestActingEps, c.g.eps);
        onWall = true;
      });
    if (onWall) ++obs.substrateContacts;
  }

  // Bonds from the history (a pair's entry is in its lower particle's row).
  const PairHistory& h = sys.history();
  if (h.mayHoldBonds())
    for (std::size_t i = 0; i < std::min(n, h.rowCount()); ++i) {
      if (!isCounted(i)) continue;
      const auto partners = h.partners(i);
      const auto entries = h.entries(i);
      for (std::size_t e = 0; e < partners.size(); ++e) {
        const std::size_t j = partners[e];
        if (!entries[e].bonded || j >= n) continue;
        ++obs.bonds;
        add(bondCount, i);
        add(bondCount, j);
        sets.unite(i, j);
      }
    }
  for (const auto& [key, entry] : h.walls()) {
    if (!entry.bonded) continue;
    const auto i = static_cast<std::size_t>(key >> 32);
    if (i >= n || !isCounted(i)) continue;
    ++obs.bonds;
    add(bondCount, i);
  }
}

} // namespace

Observables observeShare(const System& sys, std::span<const std::uint8_t> counted,
                         DisjointSets& sets) {
  Observables obs;
  countPass(sys, counted, obs, sets, nullptr, nullptr);
  return obs;
}

StateAnalysis analyze(const System& sys) {
  const ParticleStore& s = sys.particles();
  const std::size_t n = s.size();
  StateAnalysis a;
  Observables& obs = a.summary;
  a.contactCount.assign(n, 0);
  a.bondCount.assign(n, 0);
  DisjointSets sets(n);
  countPass(sys, {}, obs, sets, &a.contactCount, &a.bondCount);

  // Label clusters in order of their lowest particle id (the lowest index unless the store
  // was sorted by cell), so labels do not depend on the store's order.
  constexpr auto kUnset = static_cast<std::uint32_t>(-1);
  std::vector<std::uint32_t> rootLabel(n, kUnset);
  a.clusters.id.resize(n);
  const std::vector<std::size_t> byId = s.idsIncrease() ? std::vector<std::size_t>{} : s.idOrder();
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = byId.empty() ? k : byId[k];
    const std::size_t r = sets.find(i);
    if (rootLabel[r] == kUnset) {
      rootLabel[r] = static_cast<std::uint32_t>(a.clusters.sizes.size());
      a.clusters.sizes.push_back(0);
    }
    a.clusters.id[i] = rootLabel[r];
    ++a.clusters.sizes[rootLabel[r]];
  }
  obs.clusters = a.clusters.sizes.size();
  for (const std::size_t sz : a.clusters.sizes) {
    if (sz >= kBigCluster) ++obs.clustersAtLeast20;
    obs.largestCluster = std::max(obs.largestCluster, sz);
  }
  return a;
}

Observables observe(const System& sys) {
  return analyze(sys).summary;
}

ClusterInfo clusterIds(const System& sys) {
  return std::move(analyze(sys).clusters);
}

} // namespace electrodem
