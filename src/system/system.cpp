#include "electrodem/system/system.hpp"

#include "electrodem/core/error.hpp"

#include <algorithm>
#include <cmath>

namespace electrodem {

System::System(ParticleStore particles, SpeciesTable species, ForceModel model,
               NeighborSettings neighbors)
    : particles_(std::move(particles)), forces_(model, std::move(species)),
      lists_(nearFieldRange(model), neighbors) {
  for (std::size_t i = 0; i < particles_.size(); ++i)
    require(particles_.species(i) < forces_.species().size(),
            ("particle " + std::to_string(i) + ": species").c_str(), particles_.species(i),
            "an id of the system's species table");
  firstAddedId_ = particles_.nextId();
  wrapPeriodic(); // centres given outside the box along a periodic axis start wrapped
  refresh();
  // Pairs that start above eps_crit are bonded from the first step (a checkpoint's restore
  // replaces this history with its own).
  forces_.bondInitialOverlaps(particles_, lists_, history_);
}

void System::refresh() {
  forces_.prepare(particles_);
  updateLists();
}

std::vector<std::size_t> System::removeParticles(std::span<const std::size_t> indices) {
  std::vector<std::size_t> removed(indices.begin(), indices.end());
  std::sort(removed.begin(), removed.end());
  for (std::size_t k = 0; k < removed.size(); ++k) {
    require(removed[k] < particles_.size(), "index of a particle to remove", removed[k],
            detail::concat("< the particle count ", particles_.size()).c_str());
    require(k == 0 || removed[k] != removed[k - 1], "index of a particle to remove", removed[k],
            "each index at most once");
  }
  if (removed.empty()) return removed;
  particles_.remove(removed);
  history_.removeParticles(removed);
  ++generation_;
  refresh(); // the lists rebuild: the particle count changed
  return removed;
}

void System::reorderParticles(std::span<const std::size_t> order) {
  NeighborListState contacts = lists_.contacts().state(), near = lists_.nearField().state();
  particles_.permute(order); // checks the permutation first
  history_.permuteParticles(order);
  permuteInto(contacts.reference, order);
  permuteInto(near.reference, order);
  // Not a new generation: the particles are the same, and what reports by id (outputs, the
  // Python arrays) sees no change.
  forces_.prepare(particles_);
  restoreLists(contacts, near);
}

std::size_t System::addParticles(std::span<const ParticleSpec> specs,
                                 std::span<const std::uint64_t> ids) {
  const std::size_t first = particles_.size();
  require(ids.empty() || ids.size() == specs.size(), "id count of particles to add", ids.size(),
          detail::concat("none or one per particle, ", specs.size()).c_str());
  if (specs.empty()) return first;
  {
    ParticleStore check; // all or none: a bad spec throws before the store changes
    for (const ParticleSpec& p : specs) check.add(p, forces_.species());
    std::uint64_t next = particles_.nextId();
    for (const std::uint64_t id : ids) {
      require(id >= next, "id of a particle to add", id,
              detail::concat(">= ", next, " (increasing, above every id held)").c_str());
      next = id + 1;
    }
  }
  for (std::size_t k = 0; k < specs.size(); ++k) {
    if (!ids.empty()) particles_.setNextId(ids[k]);
    particles_.add(specs[k], forces_.species());
  }
  refresh(); // the lists insert the new particles (no rebuild unless periodic)
  return first;
}

void System::sumOwned(std::initializer_list<std::span<const double>> values,
                      std::span<double> sums) {
  require(sums.size() == values.size(), "number of sums", sums.size(),
          detail::concat("one per values span, ", values.size()).c_str());
  std::vector<ExactSum> exact(values.size());
  std::size_t k = 0;
  for (const std::span<const double> v : values) {
    require(v.size() == particles_.size(), "values to sum", v.size(),
            detail::concat("one per local particle, ", particles_.size()).c_str());
    for (std::size_t i = 0; i < v.size(); ++i)
      if (owns(i)) exact[k].add(v[i]);
    ++k;
  }
  if (hook_) hook_->reduceSums(exact);
  for (k = 0; k < exact.size(); ++k) sums[k] = exact[k].value();
}

void System::wrapPeriodic() {
  const PeriodicBox& box = lists_.contacts().box();
  if (!box.any()) return;
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    Vec3& r = particles_.position(i);
    double* c[3] = {&r.x, &r.y, &r.z};
    for (int a = 0; a < 3; ++a) {
      if (!box.axes[static_cast<std::size_t>(a)]) continue;
      const double lo = PeriodicBox::component(box.lo, a), hi = PeriodicBox::component(box.hi, a);
      if (*c[a] >= lo && *c[a] <= hi) continue; // a closed interval: no flip-flop at hi
      const double l = box.length(a);
      const double k = std::floor((*c[a] - lo) / l);
      if (!std::isfinite(k) || std::abs(k) > 1e9)
        throw SolverError(detail::concat("particle ", particles_.id(i), " at ", *c[a],
                                         " along the periodic axis ", "xyz"[a],
                                         " is beyond any image of its box"),
                          FailureKind::NonFinite);
      *c[a] -= k * l;
      particles_.image(i)[static_cast<std::size_t>(a)] += static_cast<std::int32_t>(k);
    }
  }
}

void System::replaceParticles(ParticleStore particles, PairHistory history,
                              const NeighborListState& contacts,
                              const NeighborListState& nearField) {
  for (std::size_t i = 0; i < particles.size(); ++i)
    require(particles.species(i) < forces_.species().size(),
            ("particle " + std::to_string(i) + ": species").c_str(), particles.species(i),
            "an id of the system's species table");
  for (const NeighborListState* st : {&contacts, &nearField})
    require(st->reference.empty() || st->reference.size() == particles.size(),
            "neighbour list reference position count", st->reference.size(),
            detail::concat("none or one per particle, ", particles.size()).c_str());
  particles_ = std::move(particles);
  history_ = std::move(history);
  ++generation_;
  forces_.prepare(particles_);
  restoreLists(contacts, nearField);
}

void System::computeForces(double dt, EvalPoint at, std::vector<Vec3>& force,
                           std::vector<Vec3>& moment) {
  updateLists();
  const bool someInactive = active_.size() == particles_.size();
  forces_.forcesOnAll(particles_, lists_, history_, dt, at, force, moment,
                      someInactive ? std::span<const std::uint8_t>(active_)
                                   : std::span<const std::uint8_t>{});
}

} // namespace electrodem
