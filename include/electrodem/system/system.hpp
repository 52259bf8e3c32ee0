#pragma once
// The simulated system: particles, force field, interaction lists, contact history, time.
#include "electrodem/core/exact_sum.hpp"
#include "electrodem/force/force_field.hpp"

#include <cstdint>
#include <functional>
#include <initializer_list>
#include <span>
#include <vector>

namespace electrodem {

class System;

/// What a System spread over several processes needs of the steps (a domain decomposition,
/// parallel/decomposition.hpp): hooks at the start of a step and before every list update
/// (every force evaluation makes one), which of the local particles this process owns, and
/// the reductions whose results must be the same on every process. Without a hook the
/// System answers for itself (one process owns everything). Virtual calls per step or per
/// evaluation, none in the loops.

class ParallelHook {
public:
  virtual ~ParallelHook() = default;
  /// At the end of beginStep(): the particles may be redistributed (between two steps).
  virtual void beforeStep(System& sys) = 0;
  /// At the start of updateLists(): the copies of other processes' particles are refreshed
  /// and the lists rebuilt when one process's lists would rebuild.
  virtual void beforeListUpdate(System& sys) = 0;
  virtual bool owns(std::size_t i) const = 0;
  /// Whether `mine` holds on every process (collective).
  virtual bool allProcesses(bool mine) = 0;
  /// Every process's sums[k] becomes the sum of sums[k] over the processes (collective).
  virtual void reduceSums(std::span<ExactSum> sums) = 0;
};

class System {
public:
  System(ParticleStore particles, SpeciesTable species, ForceModel model,
         NeighborSettings neighbors = {});

  ParticleStore& particles() { return particles_; }
  const ParticleStore& particles() const { return particles_; }
  const ForceField& forceField() const { return forces_; }
  const Interactions& interactions() const { return lists_; }
  PairHistory& history() { return history_; }
  const PairHistory& history() const { return history_; }
  double time() const { return time_; }
  void setTime(double t) { time_ = t; }

  /// Call after changing particle data other than the integrated state (temperatures,
  /// charges, adding particles): re-derives per-particle law data.
  void refresh();
  /// The laws' per-particle data alone re-derived (charges or temperatures changed, the
  /// particles and positions did not): the lists stay.
  void refreshLawData() { forces_.prepare(particles_); }
  /// refresh() if particles were added since the last one (integrators call this per step).
  void ensurePrepared() {
    if (forces_.preparedCount() != particles_.size()) refresh();
  }
  /// The start of every step (integrators call it): ensurePrepared(), then particles that
  /// crossed a periodic face are wrapped back into the box, their image counts updated. The
  /// lists see the jump of a period and rebuild at their next update.
  void beginStep() {
    ensurePrepared();
    wrapPeriodic();
    if (hook_) hook_->beforeStep(*this);
  }
  /// Wraps centres outside [lo, hi] along the periodic axes back into the box.
  void wrapPeriodic();
  /// Replaces every particle, the contact history and the lists between force evaluations
  /// (a domain decomposition's redistribution): the store's particles (any ids), the history
  /// keyed by the new indices, and the lists rebuilt as the builds the states describe did
  /// (NeighborList::restore; a state's reference positions one per new particle). The time
  /// stays. A new particleGeneration(). Throws InvalidArgument, leaving the System as it
  /// was, for a particle whose species is not in the table or a state of the wrong size.
  void replaceParticles(ParticleStore particles, PairHistory history,
                        const NeighborListState& contacts, const NeighborListState& nearField);
  /// The parallel hook (null: none, a System of one process); not owned, must outlive its use.
  void setParallelHook(ParallelHook* hook) { hook_ = hook; }
  ParallelHook* parallelHook() const { return hook_; }
  /// Whether this process owns local particle i (always, without a hook): the steps' checks
  /// and sums count the owned particles only.
  bool owns(std::size_t i) const { return !hook_ || hook_->owns(i); }
  /// Whether `mine` holds on every process (mine itself without a hook). Collective.
  bool allProcesses(bool mine) { return hook_ ? hook_->allProcesses(mine) : mine; }
  /// For each k, values[k][i] (one per local particle) summed over the owned particles of
  /// every process into sums[k], exactly and rounded once (core/exact_sum.hpp): the bits do
  /// not depend on the particles' order, the thread count or the process count.
  /// Collective: one reduction for all k.
  void sumOwned(std::initializer_list<std::span<const double>> values, std::span<double> sums);
  /// Every process's sums[k] becomes their sum over the processes (nothing without a
  /// hook). Collective.
  void reduceSums(std::span<ExactSum> sums) {
    if (hook_) hook_->reduceSums(sums);
  }
  /// Rebuilds the chosen lists at the current positions (a parallel hook keeps the lists of
  /// all processes rebuilding together).
  void rebuildLists(bool contacts, bool nearField) {
    lists_.rebuild(particles_, contacts, nearField);
  }
  /// Removes the particles at `indices` (any order; each < the particle count and given once,
  /// else InvalidArgument) between steps: compacts every per-particle array of the store
  /// keeping the others' order (ParticleStore::remove), re-keys the contact history and drops
  /// the entries of removed particles (PairHistory::removeParticles), re-derives the force
  /// field's per-particle data and rebuilds the lists. The integrator must be told too
  /// (Integrator::particlesRemoved): removeParticles(System&, Integrator&, ...) in
  /// sim/run.hpp does both. Returns the removed indices, sorted.
  std::vector<std::size_t> removeParticles(std::span<const std::size_t> indices);
  /// Reorders the particles between steps (the particle at order[k] moves to k; a
  /// permutation of the indices, else InvalidArgument): every per-particle array of the store
  /// (ParticleStore::permute, ids included), the contact history's keys
  /// (PairHistory::permuteParticles), the force field's per-particle data, and the lists,
  /// rebuilt at their last build's reference positions (reordered alike), so that the next
  /// rebuild comes when it would have come without the reordering. The integrator must be
  /// told too (Integrator::particlesReordered): reorderParticles(System&, Integrator&, ...)
  /// in sim/run.hpp does both. Forces are then the same up to the order of their sums.
  void reorderParticles(std::span<const std::size_t> order);
  /// Appends particles between steps (a feed), validated first (ParticleStore::add:
  /// nothing is added when one is bad), with new ids after the largest one. The old
  /// particles keep their indices, so the contact history stays as it is; the force field's
  /// per-particle data is re-derived and the lists take the new particles in without a
  /// rebuild (NeighborList::update). Integrator::particlesAdded must be told too:
  /// addParticles(System&, Integrator&, ...) in sim/run.hpp does both. Returns the index of
  /// the first new particle.
  /// With `ids` (one per spec, increasing, above every id held: a snapshot's restore) the
  /// particles get those ids instead.
  std::size_t addParticles(std::span<const ParticleSpec> specs,
                           std::span<const std::uint64_t> ids = {});
  /// The first id addParticles() gave or gives: particles with smaller ids came with the
  /// System (its scenario), the others were added (Snapshot::added).
  std::uint64_t firstAddedId() const { return firstAddedId_; }
  /// Counts removeParticles() calls that removed something: data kept per particle outside
  /// the System can tell whether it is still for this particle set.
  std::uint64_t particleGeneration() const { return generation_; }
  /// Brings the interaction lists up to date with the current positions.
  void updateLists() {
    if (hook_) hook_->beforeListUpdate(*this);
    lists_.update(particles_);
    lists_.updateTree(particles_, forces_.nearFieldMeasures());
    forces_.updateCoulombTree(particles_, lists_.contacts().box());
  }
  /// The contact list updated alone, without the parallel hook: a System that is observed,
  /// never stepped (a distributed run's whole state), needs no other list.
  void updateContactList() { lists_.updateContacts(particles_); }
  /// Rebuilds the interaction lists as the builds the states describe did (checkpoints) and
  /// the tree at the current positions.
  void restoreLists(const NeighborListState& contacts, const NeighborListState& nearField) {
    lists_.restore(particles_, contacts, nearField);
    lists_.updateTree(particles_, forces_.nearFieldMeasures());
    forces_.updateCoulombTree(particles_, lists_.contacts().box());
  }
  /// Keeps the lists valid after particle i alone was moved (see Interactions).
  void updateListsAfterMove(std::size_t i) { lists_.updateAfterMove(particles_, i); }
  /// Force and moment on particle i at the current state (lists must be up to date); the
  /// near field reads nearFieldPositions when given (ForceField::forceOn).
  ParticleForce forceOn(std::size_t i, double dt, EvalPoint at,
                        std::span<const Vec3> nearFieldPositions = {}) const {
    return forces_.forceOn(i, particles_, lists_, history_, dt, at, nearFieldPositions);
  }
  /// Whether particle i has moved too far for one of the lists (Interactions::movedTooFar):
  /// read-only, so a parallel loop can ask it; updateListsAfterMove(i) then rebuilds.
  bool listsStaleAfterMove(std::size_t i) const {
    return lists_.movedTooFar(i, particles_.position(i));
  }
  /// The particles whose forces computeForces() must give (one flag per particle; empty, or
  /// another count than the particles': all): a domain decomposition's owned particles.
  /// The others' forces are then zero and their pairs among themselves not evaluated.
  void setActive(std::vector<std::uint8_t> active) { active_ = std::move(active); }
  /// Forces and moments on all particles; updates the lists first.
  void computeForces(double dt, EvalPoint at, std::vector<Vec3>& force, std::vector<Vec3>& moment);
  /// Records bonds and springs of the current (accepted) state.
  /// afterForces: nothing changed since computeForces(dt, Trial), whose pair results are
  /// then reused (ForceField::commitHistory).
  void commitHistory(double dt, bool afterForces = false) {
    forces_.commitHistory(particles_, lists_, history_, dt, afterForces);
  }

private:
  ParticleStore particles_;
  ForceField forces_;
  Interactions lists_;
  PairHistory history_;
  double time_ = 0.0;
  std::uint64_t generation_ = 0;
  std::uint64_t firstAddedId_ = 0;
  ParallelHook* hook_ = nullptr;
  std::vector<std::uint8_t> active_; ///< setActive()
};

} // namespace electrodem
