#include "electrodem/sim/snapshot.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/sim/run.hpp"
#include "electrodem/system/system.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>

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

/// Makes sys hold the snapshot's particles in its order: those of sys it does not hold are
/// removed, those it holds beyond sys's (a feed added them) are appended from `added`, and
/// the store is reordered to the snapshot's order when a sort by cell left them in another.
void matchParticles(const Snapshot& snap, System& sys, Integrator& integ) {
  const ParticleStore& s = sys.particles();
  const std::size_t n = snap.ids.size();
  require(snap.images.size() == n, "snapshot image count", snap.images.size(),
          detail::concat("the snapshot's id count ", n).c_str());
  std::unordered_map<std::uint64_t, std::size_t> slot; // id -> snapshot index
  slot.reserve(n);
  for (std::size_t k = 0; k < n; ++k)
    require(slot.emplace(snap.ids[k], k).second, "snapshot particle id", snap.ids[k],
            "each id once");
  // The particles of sys the snapshot no longer holds.
  std::vector<std::size_t> gone;
  std::vector<unsigned char> held(n, 0);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto it = slot.find(s.id(i));
    if (it == slot.end())
      gone.push_back(i);
    else
      held[it->second] = 1;
  }
  // The snapshot's particles sys lacks: added by a feed, each described by `added`, which
  // lists the added particles (ids >= firstAddedId) in the snapshot's order. A snapshot whose
  // ids increase (every one before the store could be reordered) lists them last.
  std::vector<std::size_t> addedAt; // snapshot indices of the added particles
  for (std::size_t k = 0; k < n; ++k)
    if (snap.ids[k] >= sys.firstAddedId()) addedAt.push_back(k);
  if (addedAt.size() != snap.added.size() && snap.added.size() <= n &&
      std::is_sorted(snap.ids.begin(), snap.ids.end())) {
    addedAt.resize(snap.added.size());
    for (std::size_t m = 0; m < addedAt.size(); ++m) addedAt[m] = n - snap.added.size() + m;
  }
  std::vector<std::size_t> specOf(n, n); // snapshot index -> index into added (n: none)
  if (addedAt.size() == snap.added.size())
    for (std::size_t m = 0; m < addedAt.size(); ++m) specOf[addedAt[m]] = m;
  std::vector<std::size_t> extra;
  for (std::size_t k = 0; k < n; ++k) {
    if (held[k]) continue;
    require(specOf[k] < n, "snapshot particle id", snap.ids[k],
            "the ids of the system's particles, some left out, and of particles a feed added "
            "(a snapshot of this scenario's run)");
    extra.push_back(k);
  }
  if (!extra.empty())
    require(snap.positions.size() == n && snap.velocities.size() == n &&
                snap.angularVelocities.size() == n,
            "snapshot particle count", snap.positions.size(),
            detail::concat("the snapshot's id count ", n).c_str());
  // Everything checked: now sys changes.
  if (!gone.empty()) removeParticles(sys, integ, gone);
  if (!extra.empty()) {
    std::sort(extra.begin(), extra.end(),
              [&](std::size_t a, std::size_t b) { return snap.ids[a] < snap.ids[b]; });
    std::vector<ParticleSpec> specs;
    std::vector<std::uint64_t> ids;
    for (const std::size_t k : extra) {
      ParticleSpec p = snap.added[specOf[k]];
      p.position = snap.positions[k];
      p.velocity = snap.velocities[k];
      p.angularVelocity = snap.angularVelocities[k];
      specs.push_back(p);
      ids.push_back(snap.ids[k]);
    }
    addParticles(sys, integ, specs, ids);
  }
  // sys now holds exactly the snapshot's ids; put them in its order.
  std::vector<std::size_t> order(n);
  bool same = true;
  {
    std::unordered_map<std::uint64_t, std::size_t> index; // id -> index in sys
    index.reserve(n);
    for (std::size_t i = 0; i < s.size(); ++i) index.emplace(s.id(i), i);
    for (std::size_t k = 0; k < n; ++k) {
      order[k] = index.at(snap.ids[k]);
      same = same && order[k] == k;
    }
  }
  if (!same) reorderParticles(sys, integ, order);
}

} // namespace

Snapshot mergePieces(Snapshot head, std::span<const SnapshotPiece> pieces) {
  // The particles of every piece, in id order: (id, piece, index in it).
  struct At {
    std::uint64_t id;
    std::size_t piece, k;
  };
  std::vector<At> order;
  bool nearRefs = false, caches = false;
  for (std::size_t p = 0; p < pieces.size(); ++p) {
    const SnapshotPiece& q = pieces[p];
    const std::size_t n = q.ids.size();
    const bool near = !q.nearReferences.empty(), cached = !q.forces.empty();
    require(q.positions.size() == n && q.velocities.size() == n &&
                q.angularVelocities.size() == n && q.images.size() == n &&
                q.contactReferences.size() == n && q.nearReferences.size() == (near ? n : 0) &&
                q.forces.size() == (cached ? n : 0) && q.moments.size() == (cached ? n : 0) &&
                q.added.size() == q.addedIds.size(),
            "checkpoint piece arrays", p, "one entry per particle of the piece in each");
    if (n == 0) continue;
    if (order.empty()) { // the first piece with particles decides for the others
      nearRefs = near;
      caches = cached;
    }
    require(near == nearRefs && cached == caches, "checkpoint piece", p,
            "near-field references and integrator caches in every piece or in none");
    for (std::size_t k = 0; k < n; ++k) order.push_back({q.ids[k], p, k});
  }
  std::sort(order.begin(), order.end(), [](const At& a, const At& b) { return a.id < b.id; });
  for (std::size_t k = 1; k < order.size(); ++k)
    require(order[k].id != order[k - 1].id, "particle id in checkpoint pieces", order[k].id,
            "held by one piece once");
  const auto indexOf = [&](std::uint64_t id) {
    const auto it = std::lower_bound(order.begin(), order.end(), id,
                                     [](const At& a, std::uint64_t v) { return a.id < v; });
    require(it != order.end() && it->id == id, "particle id of a checkpoint piece's history", id,
            "an id one of the pieces holds");
    return static_cast<std::size_t>(it - order.begin());
  };
  Snapshot s = std::move(head);
  s.positions.clear();
  s.velocities.clear();
  s.angularVelocities.clear();
  s.ids.clear();
  s.images.clear();
  s.added.clear();
  s.pairs.clear();
  s.walls.clear();
  s.contacts.reference.clear();
  if (nearRefs) s.nearField.reference.clear();
  s.integrator.force.clear();
  s.integrator.moment.clear();
  for (const At& a : order) {
    const SnapshotPiece& q = pieces[a.piece];
    s.ids.push_back(a.id);
    s.positions.push_back(q.positions[a.k]);
    s.velocities.push_back(q.velocities[a.k]);
    s.angularVelocities.push_back(q.angularVelocities[a.k]);
    s.images.push_back(q.images[a.k]);
    s.contacts.reference.push_back(q.contactReferences[a.k]);
    if (nearRefs) s.nearField.reference.push_back(q.nearReferences[a.k]);
    if (caches) {
      s.integrator.force.push_back(q.forces[a.k]);
      s.integrator.moment.push_back(q.moments[a.k]);
    }
  }
  std::vector<std::pair<std::uint64_t, ParticleSpec>> added;
  for (const SnapshotPiece& q : pieces) {
    for (std::size_t k = 0; k < q.added.size(); ++k) added.emplace_back(q.addedIds[k], q.added[k]);
    for (const SnapshotPiece::Pair& e : q.pairs)
      s.pairs.push_back(
          {PairHistory::pairKey(indexOf(e.lowId), indexOf(e.highId)), e.bonded, e.spring});
    for (const SnapshotPiece::WallEntry& w : q.walls)
      s.walls.push_back(
          {(static_cast<std::uint64_t>(indexOf(w.id)) << 32) | w.lowKey, w.bonded, w.spring});
  }
  std::sort(added.begin(), added.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [id, spec] : added) s.added.push_back(spec);
  const auto byKey = [](const HistoryEntry& x, const HistoryEntry& y) { return x.key < y.key; };
  std::sort(s.pairs.begin(), s.pairs.end(), byKey);
  std::sort(s.walls.begin(), s.walls.end(), byKey);
  for (std::size_t k = 1; k < s.pairs.size(); ++k)
    require(s.pairs[k].key != s.pairs[k - 1].key, "pair key in checkpoint pieces", s.pairs[k].key,
            "each pair in one piece once");
  return s;
}

Snapshot capture(const System& sys, const Integrator& integ, bool charges) {
  Snapshot snap;
  const ParticleStore& s = sys.particles();
  snap.time = sys.time();
  snap.positions.assign(s.positions().begin(), s.positions().end());
  snap.velocities.assign(s.velocities().begin(), s.velocities().end());
  snap.angularVelocities.assign(s.angularVelocities().begin(), s.angularVelocities().end());
  snap.ids.assign(s.ids().begin(), s.ids().end());
  snap.images.assign(s.images().begin(), s.images().end());
  snap.nextId = s.nextId();
  // The added particles, in store order: the last ones unless the store was reordered.
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.id(i) < sys.firstAddedId()) continue;
    ParticleSpec p;
    p.radius = s.radius(i);
    p.species = s.species(i);
    p.charge = s.charge(i);
    p.sign = s.sign(i);
    p.temperature = s.temperature(i);
    p.mass = s.mass(i);
    snap.added.push_back(p);
  }
  if (charges) snap.charges.assign(s.charges().begin(), s.charges().end());
  snap.pairs = pairEntries(sys.history());
  snap.walls = sortedEntries(sys.history().walls());
  snap.contacts = sys.interactions().contacts().state();
  snap.nearField = sys.interactions().nearField().state();
  snap.integrator = integ.state();
  return snap;
}

namespace {

void restoreHistory(const Snapshot& snap, System& sys) {
  std::vector<std::pair<std::uint64_t, ContactHistory>> pairs;
  pairs.reserve(snap.pairs.size());
  for (const HistoryEntry& e : snap.pairs)
    pairs.emplace_back(e.key, ContactHistory{.bonded = e.bonded, .spring = e.spring});
  sys.history().assignPairs(pairs); // checks the keys: increasing, a < b
  fill(sys.history().walls(), snap.walls);
  sys.history().recheckBonds(); // a run without bonds keeps its kernel without them
}

} // namespace

bool restoreMotion(const Snapshot& snap, System& sys, Integrator& integ) {
  ParticleStore& s = sys.particles();
  const std::size_t n = s.size();
  if (snap.ids.size() != n || snap.positions.size() != n || snap.velocities.size() != n ||
      snap.angularVelocities.size() != n || snap.images.size() != n ||
      !std::equal(snap.ids.begin(), snap.ids.end(), s.ids().begin()))
    return false;
  std::copy(snap.positions.begin(), snap.positions.end(), s.positions().begin());
  std::copy(snap.velocities.begin(), snap.velocities.end(), s.velocities().begin());
  std::copy(snap.angularVelocities.begin(), snap.angularVelocities.end(),
            s.angularVelocities().begin());
  std::copy(snap.images.begin(), snap.images.end(), s.images().begin());
  const bool charges = snap.charges.size() == n;
  if (charges)
    for (std::size_t i = 0; i < n; ++i) s.setCharge(i, snap.charges[i]);
  sys.setTime(snap.time);
  restoreHistory(snap, sys);
  if (charges) sys.refreshLawData();
  sys.ensurePrepared();
  sys.updateContactList();
  integ.restore(snap.integrator);
  return true;
}

void restore(const Snapshot& snap, System& sys, Integrator& integ) {
  ParticleStore& s = sys.particles();
  if (snap.idsRecorded) matchParticles(snap, sys, integ);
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
  if (!snap.charges.empty()) {
    require(snap.charges.size() == n, "snapshot charge count", snap.charges.size(),
            detail::concat("none or one per particle, ", n).c_str());
    for (std::size_t i = 0; i < n; ++i) s.setCharge(i, snap.charges[i]);
    sys.refreshLawData();
  }
  sys.setTime(snap.time);
  restoreHistory(snap, sys);
  sys.ensurePrepared();
  sys.restoreLists(snap.contacts, snap.nearField);
  integ.restore(snap.integrator);
}

} // namespace electrodem
