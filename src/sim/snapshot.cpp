#include "electrodem/sim/snapshot.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/sim/run.hpp"
#include "electrodem/sim/system.hpp"

#include <algorithm>
#include <cmath>

namespace electrodem {

namespace {

std::vector<HistoryEntry> sortedEntries(const PairHistory::Map& m) {
  std::vector<HistoryEntry> out;
  out.reserve(m.size());
  for (const auto& [key, h] : m)
    out.push_back({.key = key, .bonded = h.bonded, .spring = h.spring});
  std::sort(out.begin(), out.end(),
            [](const HistoryEntry& a, const HistoryEntry& b) { return a.key < b.key; });
  return out;
}

/// The pair entries, in key order already (the history's rows).
std::vector<HistoryEntry> pairEntries(const PairHistory& h) {
  std::vector<HistoryEntry> out;
  out.reserve(h.pairCount());
  h.forEachPair([&](std::uint64_t key, const ContactHistory& e) {
    out.push_back({.key = key, .bonded = e.bonded, .spring = e.spring});
  });
  return out;
}

void fill(PairHistory::Map& m, const std::vector<HistoryEntry>& entries) {
  m.clear();
  m.reserve(entries.size());
  for (const HistoryEntry& e : entries)
    m[e.key] = ContactHistory{.bonded = e.bonded, .spring = e.spring};
}

} // namespace

Snapshot capture(const System& sys, const Integrator& integ) {
  Snapshot snap;
  const ParticleStore& s = sys.particles();
  snap.time = sys.time();
  snap.positions.assign(s.positions().begin(), s.positions().end());
  snap.velocities.assign(s.velocities().begin(), s.velocities().end());
  snap.angularVelocities.assign(s.angularVelocities().begin(), s.angularVelocities().end());
  snap.ids.assign(s.ids().begin(), s.ids().end());
  snap.images.assign(s.images().begin(), s.images().end());
  snap.nextId = s.nextId();
  // The added particles are the store's last ones: ids only grow and removal keeps order.
  std::size_t firstAdded = s.size();
  while (firstAdded > 0 && s.id(firstAdded - 1) >= sys.firstAddedId()) --firstAdded;
  for (std::size_t i = firstAdded; i < s.size(); ++i) {
    ParticleSpec p;
    p.radius = s.radius(i);
    p.species = s.species(i);
    p.charge = s.charge(i);
    p.sign = s.sign(i);
    p.temperature = s.temperature(i);
    p.mass = s.mass(i);
    snap.added.push_back(p);
  }
  snap.pairs = pairEntries(sys.history());
  snap.walls = sortedEntries(sys.history().walls());
  snap.contacts = sys.interactions().contacts().state();
  snap.nearField = sys.interactions().nearField().state();
  snap.integrator = integ.state();
  return snap;
}

void restore(const Snapshot& snap, System& sys, Integrator& integ) {
  ParticleStore& s = sys.particles();
  if (snap.idsRecorded) {
    require(snap.images.size() == snap.ids.size(), "snapshot image count", snap.images.size(),
            detail::concat("the snapshot's id count ", snap.ids.size()).c_str());
    // The particles of sys the snapshot no longer holds: its ids are sys's in order, with
    // the removed ones left out.
    std::vector<std::size_t> gone;
    std::size_t k = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (k < snap.ids.size() && s.id(i) == snap.ids[k])
        ++k;
      else
        gone.push_back(i);
    }
    // The snapshot's particles beyond those: added by a feed, appended from `added`.
    const std::size_t n = snap.ids.size(), extra = n - k;
    require(extra <= snap.added.size() && snap.added.size() <= n, "snapshot particle id",
            k < n ? snap.ids[k] : 0,
            "the ids of the system's particles, in their order, some left out, then particles "
            "a feed added (a snapshot of this scenario's run)");
    if (!gone.empty()) removeParticles(sys, integ, gone);
    if (extra > 0) {
      std::vector<ParticleSpec> specs(snap.added.end() - static_cast<std::ptrdiff_t>(extra),
                                      snap.added.end());
      for (std::size_t e = 0; e < extra; ++e) {
        require(snap.positions.size() == n && snap.velocities.size() == n &&
                    snap.angularVelocities.size() == n,
                "snapshot particle count", snap.positions.size(),
                detail::concat("the snapshot's id count ", n).c_str());
        specs[e].position = snap.positions[k + e];
        specs[e].velocity = snap.velocities[k + e];
        specs[e].angularVelocity = snap.angularVelocities[k + e];
      }
      addParticles(sys, integ, specs, std::span<const std::uint64_t>(snap.ids).subspan(k, extra));
    }
  }
  // 0 is also "not recorded" (format 4 and before), except when no particle is left: then it
  // is the truth (a print's first state), and the ids the feed gave since are given again.
  if (snap.nextId > 0 || s.size() == 0) s.setNextId(snap.nextId);
  const std::size_t n = s.size();
  require(snap.positions.size() == n && snap.velocities.size() == n &&
              snap.angularVelocities.size() == n,
          "snapshot particle count", snap.positions.size(),
          detail::concat("the scenario's particle count ", n).c_str());
  require(std::isfinite(snap.time) && snap.time >= 0.0, "snapshot time", snap.time,
          "finite and >= 0");
  std::copy(snap.positions.begin(), snap.positions.end(), s.positions().begin());
  std::copy(snap.velocities.begin(), snap.velocities.end(), s.velocities().begin());
  std::copy(snap.angularVelocities.begin(), snap.angularVelocities.end(),
            s.angularVelocities().begin());
  if (snap.images.empty())
    std::fill(s.images().begin(), s.images().end(), ImageCount{0, 0, 0});
  else
    std::copy(snap.images.begin(), snap.images.end(), s.images().begin());
  sys.setTime(snap.time);
  {
    std::vector<std::pair<std::uint64_t, ContactHistory>> pairs;
    pairs.reserve(snap.pairs.size());
    for (const HistoryEntry& e : snap.pairs)
      pairs.emplace_back(e.key, ContactHistory{.bonded = e.bonded, .spring = e.spring});
    sys.history().assignPairs(pairs); // checks the keys: increasing, a < b
  }
  fill(sys.history().walls(), snap.walls);
  sys.history().recheckBonds(); // a run without bonds keeps its kernel without them
  sys.ensurePrepared();
  sys.restoreLists(snap.contacts, snap.nearField);
  integ.restore(snap.integrator);
}

} // namespace electrodem
