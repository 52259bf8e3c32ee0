#include "electrodem/sim/snapshot.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/sim/system.hpp"

#include <algorithm>
#include <cmath>

namespace electrodem {

namespace {

std::vector<HistoryEntry> sortedEntries(const PairHistory::Map& m) {
  std::vector<HistoryEntry> out;
  out.reserve(m.size());
  for (const auto& [key, h] : m) out.push_back({key, h.bonded, h.spring});
  std::sort(out.begin(), out.end(),
            [](const HistoryEntry& a, const HistoryEntry& b) { return a.key < b.key; });
  return out;
}

void fill(PairHistory::Map& m, const std::vector<HistoryEntry>& entries) {
  m.clear();
  m.reserve(entries.size());
  for (const HistoryEntry& e : entries) m[e.key] = ContactHistory{e.bonded, e.spring};
}

} // namespace

Snapshot capture(const System& sys, const Integrator& integ) {
  Snapshot snap;
  const ParticleStore& s = sys.particles();
  snap.time = sys.time();
  snap.positions.assign(s.positions().begin(), s.positions().end());
  snap.velocities.assign(s.velocities().begin(), s.velocities().end());
  snap.angularVelocities.assign(s.angularVelocities().begin(), s.angularVelocities().end());
  snap.pairs = sortedEntries(sys.history().pairs());
  snap.walls = sortedEntries(sys.history().walls());
  snap.contacts = sys.interactions().contacts().state();
  snap.nearField = sys.interactions().nearField().state();
  snap.integrator = integ.state();
  return snap;
}

void restore(const Snapshot& snap, System& sys, Integrator& integ) {
  ParticleStore& s = sys.particles();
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
  sys.setTime(snap.time);
  fill(sys.history().pairs(), snap.pairs);
  fill(sys.history().walls(), snap.walls);
  sys.ensurePrepared();
  sys.restoreLists(snap.contacts, snap.nearField);
  integ.restore(snap.integrator);
}

} // namespace electrodem
