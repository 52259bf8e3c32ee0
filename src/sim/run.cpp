// Advancing a system to a given time (§12.10), removing particles between steps, and the run
// loop.
#include "electrodem/sim/run.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/neighbor/cell_order.hpp"
#include "electrodem/sim/deposit.hpp"
#include "electrodem/sim/domain.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <limits>
#include <string>
#include <system_error>
#include <tuple>
#include <utility>

namespace electrodem {

namespace {

// An observer's work on the observing process of a distributed run, agreed on: its failure
// ends the run on every process (rethrown there, PeerAbort on the others, which wait for
// the decision).
template <class Work>
void observedEverywhere(RunDistribution& dist, bool observing, const char* what, Work&& work) {
  StepDecision d;
  std::exception_ptr error;
  if (observing) try {
      work();
    } catch (...) {
      error = std::current_exception();
      d.abort = true;
    }
  dist.share(d);
  if (error) std::rethrow_exception(error);
  if (d.abort) throw PeerAbort(std::string("the observing process failed to write ") + what);
}

} // namespace

std::vector<std::size_t> removeParticles(System& sys, Integrator& integrator,
                                         std::span<const std::size_t> indices) {
  std::vector<std::size_t> removed = sys.removeParticles(indices);
  integrator.particlesRemoved(removed);
  return removed;
}

void reorderParticles(System& sys, Integrator& integrator, std::span<const std::size_t> order) {
  sys.reorderParticles(order);
  integrator.particlesReordered(order);
}

void sortByCell(System& sys, Integrator& integrator) {
  const std::vector<std::size_t> order = cellOrder(sys.particles(), sortCellSize(sys.particles()));
  if (std::is_sorted(order.begin(), order.end())) return; // already in cell order
  reorderParticles(sys, integrator, order);
}

std::size_t addParticles(System& sys, Integrator& integrator, std::span<const ParticleSpec> specs,
                         std::span<const std::uint64_t> ids) {
  const std::size_t first = sys.addParticles(specs, ids);
  integrator.particlesAdded(specs.size());
  return first;
}

std::size_t advanceTo(System& sys, Integrator& integrator, double tEnd,
                      const StepObserver& observer) {
  require(std::isfinite(tEnd) && tEnd >= sys.time(), "end time", tEnd,
          detail::concat("finite and >= the current time ", sys.time()).c_str());
  std::size_t steps = 0;
  while (sys.time() < tEnd) {
    const StepRecord rec = integrator.step(sys, tEnd);
    ++steps;
    if (observer) observer(sys, rec);
  }
  return steps;
}

double outputTime(std::size_t k, double interval) {
  const double binary = static_cast<double>(k) * interval;
  if (k == 0 || !std::isfinite(binary) || interval <= 0.0) return binary;
  // The interval's shortest digits, "d.ddde-XX": the decimal D * 10^E the scenario gave.
  char in[40];
  const auto [inEnd, inErr] =
      std::to_chars(in, in + sizeof in, interval, std::chars_format::scientific);
  if (inErr != std::errc()) return binary;
  char digits[24];
  std::size_t n = 0;
  const char* p = in;
  for (; p != inEnd && *p != 'e'; ++p)
    if (*p >= '0' && *p <= '9') digits[n++] = *p;
  int exponent = 0;
  if (p == inEnd || std::from_chars(p + 1 + (p[1] == '+'), inEnd, exponent).ec != std::errc())
    return binary;
  // More digits than a double holds for sure (DBL_DIG): not a decimal anyone wrote but a
  // quotient (the default duration / 7), whose binary multiples stay as they were.
  if (n > static_cast<std::size_t>(std::numeric_limits<double>::digits10)) return binary;
  exponent -= static_cast<int>(n) - 1;
  // k * D by hand, digit by digit from the right (no allocation; carry < k, so no overflow).
  char product[64];
  char* const e = product + sizeof product - 8; // the exponent after the digits
  std::size_t at = sizeof product - 8;
  std::uint64_t carry = 0;
  for (std::size_t i = n; i-- > 0;) {
    const std::uint64_t v = static_cast<std::uint64_t>(digits[i] - '0') * k + carry;
    product[--at] = static_cast<char>('0' + v % 10);
    carry = v / 10;
  }
  for (; carry > 0; carry /= 10) product[--at] = static_cast<char>('0' + carry % 10);
  *e = 'e';
  const auto [expEnd, expErr] = std::to_chars(e + 1, product + sizeof product, exponent);
  if (expErr != std::errc()) return binary;
  double t = 0.0;
  const auto [tEnd, tErr] = std::from_chars(product + at, expEnd, t);
  return tErr == std::errc() && tEnd == expEnd && std::isfinite(t) ? t : binary;
}

namespace {

/// Thrown by the step observer to leave advanceTo at a stop request.
struct StopRequested {};

} // namespace

RunLoop::RunLoop(System& sys, Integrator& integrator, RunSchedule schedule, RunObservers observers,
                 RunCounters counters, std::size_t framesWritten, double lastFrameTime,
                 RunDistribution* distribution)
    : sys_(sys), integ_(integrator), schedule_(schedule), obs_(std::move(observers)),
      counters_(std::move(counters)), frames_(framesWritten), lastFrameTime_(lastFrameTime),
      removing_(schedule.domain && schedule.domain->onExit == OnExit::Remove),
      farRemoving_(schedule.domain && schedule.domain->removesFar()),
      wallStart_(std::chrono::steady_clock::now()), dist_(distribution) {
  require(schedule_.seriesEvery >= 1, "the series interval (steps)", schedule_.seriesEvery, ">= 1");
  require(std::isfinite(schedule_.duration) && schedule_.duration >= 0.0, "the duration",
          schedule_.duration, "finite and >= 0");
  require(std::isfinite(schedule_.outputInterval) && schedule_.outputInterval > 0.0,
          "the output interval", schedule_.outputInterval, "finite and > 0");
  require(std::isfinite(schedule_.checkpointSimSeconds) && schedule_.checkpointSimSeconds >= 0.0,
          "the checkpoint interval (simulated seconds)", schedule_.checkpointSimSeconds,
          "finite and >= 0 (0: none)");
  require(std::isfinite(schedule_.checkpointWallSeconds) && schedule_.checkpointWallSeconds >= 0.0,
          "the checkpoint interval (wall seconds)", schedule_.checkpointWallSeconds,
          "finite and >= 0 (0: none)");
  require(!farRemoving_ || (schedule_.feeds && !schedule_.feeds->empty()), "far_distance",
          schedule_.domain ? schedule_.domain->farDistance : 0.0,
          "infinite (off) without a feed: the distance is measured from the feeds' nozzles");
  require(!farRemoving_ || schedule_.domain->farEvery >= 1, "far_every",
          farRemoving_ ? schedule_.domain->farEvery : 0, ">= 1");
  if (schedule_.checkpointSimSeconds > 0) nextCkTime_ = nextCheckpointTime(sys_.time());
  lastCkWall_ = wall();
  keepsCopies_ = schedule_.domain || !integ_.keepsStateOnFailure();
  if (keepsCopies_) keep();
  // A resumed state (the scenario's builder checked the initial one; with removal nothing
  // outside is kept).
  if (!dist_) {
    if (schedule_.domain && !removing_) checkDomain(sys_, *schedule_.domain);
    return;
  }
  StepDecision d;
  if (observing() && schedule_.domain && !removing_) try {
      checkDomain(target(), *schedule_.domain);
    } catch (const SolverError& e) {
      d.failed = true;
      d.kind = e.kind();
      d.message = e.what();
    }
  dist_->share(d);
  if (d.failed) throw SolverError(d.message, d.kind);
}

double RunLoop::wall() const {
  if (obs_.wall) return obs_.wall();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - wallStart_).count();
}

double RunLoop::nextCheckpointTime(double t) const {
  const double every = schedule_.checkpointSimSeconds;
  double next = (std::floor(t / every) + 1.0) * every;
  if (!(next > t)) next = t + every; // t / interval beyond a double's range
  if (!(next > t)) next = std::nextafter(t, std::numeric_limits<double>::infinity());
  return next;
}

// Distributed, the copy is every process's piece of the state (no gather; collective), put
// together only when a failure restores it.
void RunLoop::keep() {
  Snapshot state;
  if (dist_)
    keptPiece_ = dist_->capturePiece(state); // state: the scalars
  else
    state = capture(sys_, integ_, schedule_.charging != nullptr);
  if (!observing()) return;
  lastGood_ = Kept{std::move(state), counters_, obs_.mark ? obs_.mark() : 0, {}};
  if (schedule_.feeds)
    for (const Feed& f : *schedule_.feeds) lastGood_->feeds.push_back(f.state());
}

// [[feed]]: after the step [t0, t]; the new particles enter before the step's series row,
// which counts them. Appending needs no kept copy: restore() removes what it did not hold.
void RunLoop::feed(double t0) {
  System& sys = target();
  const double t1 = sys.time();
  for (Feed& f : *schedule_.feeds) {
    const FeedBatch b = f.draw(t0, t1, sys.particles(), sys.forceField().model().walls,
                               &sys.interactions().contacts().box());
    if (b.particles.empty()) continue;
    const std::size_t first = addParticles(sys, targetIntegrator(), b.particles);
    if (!dist_) continue;
    decision_.added.insert(decision_.added.end(), b.particles.begin(), b.particles.end());
    for (std::size_t i = first; i < sys.particles().size(); ++i)
      decision_.addedIds.push_back(sys.particles().id(i));
  }
}

void RunLoop::frame() {
  if (!dist_) {
    if (obs_.frame) obs_.frame(sys_, frames_);
  } else {
    observedEverywhere(*dist_, observing(), "a frame", [&] {
      if (obs_.frame) obs_.frame(target(), frames_);
    });
  }
  ++frames_;
  lastFrameTime_ = sys_.time();
}

// on_exit = "remove": the particles outside after an accepted step go, counted as lost.
bool RunLoop::removeLeavers() {
  return remove(allOutside(target().particles(), *schedule_.domain), false);
}

// [domain] far_distance: particles farther than the distance from
// every nozzle (at the step's end) go. The distance test is O(N F); the deposited test (a
// contact-graph pass, analyze()) is paid only when some particle is far, and only every
// farEvery-th step.
bool RunLoop::removeFar() {
  const DomainBox& d = *schedule_.domain;
  const System& sys = target();
  std::vector<Vec3> nozzles;
  for (const Feed& f : *schedule_.feeds) nozzles.push_back(f.nozzlePosition(sys.time()));
  const PeriodicBox& box = sys.interactions().contacts().box();
  std::vector<std::size_t> gone = allFarFrom(sys.particles(), nozzles, d.farDistance, &box);
  if (gone.empty()) return false;
  if (d.farRemoves == FarRemoval::InFlight) {
    // In flight: not attached to a wall through contacts and bonds (touching it, gap 0).
    const std::vector<std::uint8_t> attached = depositFlags(sys, analyze(sys), 0.0).attached;
    std::erase_if(gone, [&](std::size_t i) { return attached[i] != 0; });
  }
  return remove(std::move(gone), true);
}

bool RunLoop::remove(std::vector<std::size_t> gone, bool far) {
  // A non-finite centre is not removed: it is a numerical failure (the next list build says so).
  System& sys = target();
  std::erase_if(gone, [&](std::size_t i) { return !isFinite(sys.particles().position(i)); });
  if (gone.empty()) return false;
  std::vector<std::uint64_t> ids;
  ids.reserve(gone.size());
  for (const std::size_t i : gone) {
    ids.push_back(sys.particles().id(i));
    if (counters_.lostIds.size() < kLostIdsKept) counters_.lostIds.push_back(ids.back());
  }
  counters_.lost += gone.size();
  if (far) counters_.lostFar += gone.size();
  removeParticles(sys, targetIntegrator(), gone);
  if (dist_) decision_.removed.insert(decision_.removed.end(), ids.begin(), ids.end());
  if (obs_.removed) obs_.removed(ids, far);
  return true;
}

bool RunLoop::changeParticles(const StepRecord& rec) {
  // Before the step is counted: the last good state, its checkpoint and its series row are
  // those of the previous step. The particles that left go before the step's row, which
  // counts them.
  bool removed = removing_ && removeLeavers();
  if (farRemoving_ && (counters_.steps + 1) % schedule_.domain->farEvery == 0)
    removed = removeFar() || removed;
  if (schedule_.feeds) feed(rec.t - rec.dt);
  if (schedule_.domain && !removing_) checkDomain(target(), *schedule_.domain);
  return removed;
}

void RunLoop::countStep(const StepRecord& rec) {
  ++counters_.steps;
  counters_.restarts += static_cast<std::size_t>(rec.restarts);
  lastDt_ = rec.dt;
}

void RunLoop::afterStep(const StepRecord& rec) {
  if (dist_) return afterDistributedStep(rec);
  // The step's charging, over the particles that took the step (before a feed adds any).
  if (schedule_.charging) advanceCharges(*schedule_.charging, sys_, rec.dt);
  const bool removed = changeParticles(rec);
  // After the run's first step and every sortEvery-th after it: the step's particles, the
  // fed ones included, in cell order; before the series row and the checkpoint, which then
  // hold the new order (a resume continues from it).
  if (schedule_.sortEvery > 0 && counters_.steps % schedule_.sortEvery == 0)
    sortByCell(sys_, integ_);
  countStep(rec);
  observeStep(rec, removed);
}

bool RunLoop::needsWholeState() {
  if (!obs_.impacts) return true;
  const DomainBox* d = schedule_.domain;
  if (!d) return false;
  // With every particle inside, a [domain] removes nothing and fails nothing; far from the
  // print, only on the steps that look (removeFar) and find a particle to remove (a far one
  // deposited, or attached to the deposit, stays).
  if (farRemoving_ && (counters_.steps + 1) % d->farEvery == 0) {
    std::vector<Vec3> nozzles;
    for (const Feed& f : *schedule_.feeds) nozzles.push_back(f.nozzlePosition(sys_.time()));
    if (dist_->anyFarRemovable(nozzles, d->farDistance, d->farRemoves == FarRemoval::InFlight))
      return true;
  }
  return dist_->anyOutside(*d);
}

// [[feed]] on a distributed step that removed nothing: the feeds draw on the observing
// process against the particles that may block their exits, gathered from their owners (a
// draw reads no other: ExitReach::mayBlock), in the order one process draws, each feed against
// the particles inserted before it too; the ids are those one process gives. Every process
// then inserts them.
void RunLoop::feedReduced(double t0) {
  const double t1 = sys_.time();
  const PeriodicBox& box = sys_.interactions().contacts().box();
  std::vector<ExitReach> exits;
  for (const Feed& f : *schedule_.feeds) exits.push_back(f.exitReach(t1));
  std::vector<Vec3> centres;
  std::vector<double> radii;
  dist_->gatherNearExits(exits, box, centres, radii);
  decision_ = StepDecision{};
  if (observing()) {
    std::uint64_t next = dist_->nextId();
    for (Feed& f : *schedule_.feeds) {
      const FeedBatch b = f.draw(t0, t1, centres, radii, sys_.forceField().model().walls, &box);
      for (const ParticleSpec& p : b.particles) {
        centres.push_back(p.position);
        radii.push_back(p.radius);
        decision_.added.push_back(p);
        decision_.addedIds.push_back(next++);
      }
    }
    // The rest was inside: only the new particles can have left an erroring [domain].
    if (schedule_.domain && !removing_ && !decision_.added.empty()) try {
        ParticleStore added;
        for (std::size_t k = 0; k < decision_.added.size(); ++k) {
          added.setNextId(decision_.addedIds[k]);
          added.add(decision_.added[k], sys_.forceField().species());
        }
        checkDomain(added, t1, *schedule_.domain);
      } catch (const SolverError& e) {
        decision_.failed = true;
        decision_.kind = e.kind();
        decision_.message = e.what();
      }
  }
  dist_->share(decision_);
  if (decision_.changes()) dist_->apply(decision_);
  if (decision_.failed) throw SolverError(decision_.message, decision_.kind);
}

void RunLoop::refreshWhole(bool exact) {
  dist_->refresh(exact);
  wholeCurrent_ = true;
}

// The observing process runs the single process's logic on the whole state, which it has
// just brought up to date; every process then applies its decision to its local System.
void RunLoop::afterDistributedStep(const StepRecord& local) {
  if (!needsWholeState()) return afterReducedStep(local);
  refreshWhole(false);
  // The step's energies are the local store's (ghosts in, other ranks' particles out): those
  // of the whole state, summed as one process sums them, before the particles change.
  StepRecord rec = local;
  if (observing()) {
    rec.kineticTranslational = translationalKineticEnergy(target().particles());
    rec.kineticRotational = rotationalKineticEnergy(target().particles());
  }
  decision_ = StepDecision{};
  std::exception_ptr error;
  if (observing()) {
    bool removed = false;
    try {
      removed = changeParticles(rec);
    } catch (const SolverError& e) {
      decision_.failed = true;
      decision_.kind = e.kind();
      decision_.message = e.what();
    }
    if (!decision_.failed) {
      countStep(rec);
      error = observeForAll([&] { observeStep(rec, removed); });
    }
  }
  dist_->share(decision_);
  if (!observing() && !decision_.failed) countStep(rec);
  if (decision_.changes()) dist_->apply(decision_);
  finishDistributedStep(error);
}

// No particle changes and no observer reads the whole state: what a series row and the
// impacts need is reduced over the processes (bit for bit one process's), and the whole state
// is gathered only for the outputs that read it (frames, checkpoints, the kept copy).
void RunLoop::afterReducedStep(const StepRecord& local) {
  dist_->skipRefresh();
  wholeCurrent_ = false;
  StepRecord rec = local;
  // Before the feeds insert, as one process sums them.
  std::tie(rec.kineticTranslational, rec.kineticRotational) = dist_->kineticEnergies();
  // Once no feed draws (past their stop), no process needs the exits' neighbourhoods.
  const double t0 = rec.t - rec.dt, t1 = sys_.time();
  if (schedule_.feeds && std::any_of(schedule_.feeds->begin(), schedule_.feeds->end(),
                                     [&](const Feed& f) { return !f.drawsNothing(t0, t1); }))
    feedReduced(t0);
  countStep(rec);
  std::optional<Observables> reduced;
  if (counters_.steps % schedule_.seriesEvery == 0) reduced = dist_->observe();
  const std::vector<Impact> impacts = dist_->impacts();
  decision_ = StepDecision{};
  std::exception_ptr error;
  if (observing())
    error = observeForAll([&] {
      obs_.impacts(impacts);
      observeStep(rec, false, reduced ? &*reduced : nullptr);
    });
  dist_->share(decision_);
  finishDistributedStep(error);
}

std::exception_ptr RunLoop::observeForAll(const std::function<void()>& observers) {
  try {
    observers();
  } catch (const StopRequested&) {
    decision_.stop = true;
  } catch (...) {
    decision_.abort = true;
    return std::current_exception();
  }
  return {};
}

void RunLoop::finishDistributedStep(std::exception_ptr error) {
  if (error) std::rethrow_exception(error);
  if (decision_.abort) throw PeerAbort("the observing process failed to write an output");
  if (decision_.failed) throw SolverError(decision_.message, decision_.kind);
  // A due checkpoint is written in pieces by every process where the observers can
  // (RunObservers::checkpointPiece), and the kept copy is kept in pieces, from the processes'
  // shares; a stop's checkpoint (the driver's) reads the exact whole state.
  const bool pieces = decision_.checkpoint && obs_.checkpointPiece && obs_.checkpointPieces;
  const bool whole = decision_.checkpoint && !pieces;
  if (whole || decision_.stop) refreshWhole(true);
  if (decision_.stop) throw StopRequested{};
  if (pieces) checkpointInPieces();
  if (decision_.keep) keep();
  if (!whole) return;
  observedEverywhere(*dist_, observing(), "a checkpoint", [&] {
    if (obs_.checkpoint) obs_.checkpoint(target());
  });
}

// Every process writes its piece; the observing process then writes the checkpoint that
// lists them, once it knows each was written.
void RunLoop::checkpointInPieces() {
  Snapshot head;
  const SnapshotPiece piece = dist_->capturePiece(head);
  PieceDigest mine;
  try {
    mine = obs_.checkpointPiece(piece);
  } catch (const std::exception& e) { // reported by the observing process: not written
    mine = PieceDigest{};
  }
  const std::vector<PieceDigest> all = dist_->gatherDigests(mine);
  observedEverywhere(*dist_, observing(), "a checkpoint",
                     [&] { obs_.checkpointPieces(head, all); });
}

void RunLoop::observeStep(const StepRecord& rec, bool removed, const Observables* reduced) {
  System& sys = target();
  if (obs_.step) obs_.step(sys, rec);
  if (counters_.steps % schedule_.seriesEvery == 0) { // the observables cost a contact pass
    const Observables obs = reduced ? *reduced : observe(sys);
    if (obs_.seriesRow) obs_.seriesRow(counters_.steps, rec, obs, counters_.lost);
    ++counters_.seriesRows;
    // Only overlaps a contact law acts on: with particle_contacts = false spheres pass
    // through each other by design.
    if (obs.largestActingEps > 0.5 && !counters_.warnedEps) {
      counters_.warnedEps = true;
      // With the likely cause and what to change: the overlap eps grows as the impact
      // energy over the contact's stiffness (docs/model.md §2), so a stiffer contact or a
      // slower impact keeps it small.
      char msg[480];
      std::snprintf(msg, sizeof msg,
                    "warning: largest overlap eps = %.4g exceeds 0.5 at t = %.4g s: particles "
                    "interpenetrate, the contact law is being overwhelmed; the impacts are too "
                    "fast for the contact stiffness: raise the species' stiffness "
                    "(species.kp0, or species.youngs for Hertz), or slow the impacts (a weaker "
                    "[electric] E or near field, more [drag]%s); with velocity Verlet, also a "
                    "smaller integrator.dt",
                    obs.largestEps, rec.t,
                    sys_.forceField().model().coulomb.enabled
                        ? ", smaller charges under [coulomb]: the paper's qbar gives coulombs"
                        : "");
      if (obs_.warning) obs_.warning(msg);
    }
  }
  // After the step's row, so that a checkpoint holds it and the resumed run does not.
  if (obs_.stopRequested && obs_.stopRequested()) throw StopRequested{};
  const bool simDue = schedule_.checkpointSimSeconds > 0 && sys_.time() >= nextCkTime_;
  const bool wallDue = schedule_.checkpointWallSeconds > 0 &&
                       wall() - lastCkWall_ >= schedule_.checkpointWallSeconds;
  if (simDue || wallDue) {
    if (dist_) { // written once the whole state is exact (afterDistributedStep)
      decision_.checkpoint = true;
    } else if (obs_.checkpoint) {
      obs_.checkpoint(sys);
    }
    lastCkWall_ = wall();
    require(!farRemoving_ || (schedule_.feeds && !schedule_.feeds->empty()), "far_distance",
            schedule_.domain ? schedule_.domain->farDistance : 0.0,
            "infinite (off) without a feed: the distance is measured from the feeds' nozzles");
    require(!farRemoving_ || schedule_.domain->farEvery >= 1, "far_every",
            farRemoving_ ? schedule_.domain->farEvery : 0, ">= 1");
    if (schedule_.checkpointSimSeconds > 0) nextCkTime_ = nextCheckpointTime(sys_.time());
  }
  if (lastGood_ && (removed || counters_.steps % kKeepEvery == 0)) {
    if (dist_)
      decision_.keep = true;
    else
      keep();
  }
}

RunLoop::Outcome RunLoop::advance() {
  const StepObserver observer = [this](const System&, const StepRecord& rec) { afterStep(rec); };
  try {
    if (frames_ == 0) frame();
    // Until the frame at the end time is written (a resumed run may stand at the end time
    // with that frame still to write).
    while (lastFrameTime_ < schedule_.duration) {
      double tFrame = std::min(outputTime(frames_, schedule_.outputInterval), schedule_.duration);
      // A frame time a rounding short of the end is the end: 7 * (0.993 / 7) is
      // 0.9929999999999999, which gave a frame there and one 1e-16 s later at 0.993. A
      // scenario's frames are at least duration / 10000 apart, far more than this.
      if (schedule_.duration - tFrame <=
          4 * std::numeric_limits<double>::epsilon() * schedule_.duration)
        tFrame = schedule_.duration;
      advanceTo(sys_, integ_, tFrame, observer);
      if (dist_ && !wholeCurrent_) refreshWhole(false); // the frame reads the whole state
      frame();
      // Never older than the last frame (distributed: every process keeps its piece).
      if (keepsCopies_) keep();
    }
  } catch (const SolverError& e) {
    // What the state shows where the failure left it, then back to the kept state. A
    // distributed failure is every process's (the integrators' checks and the decisions
    // are agreed): the whole state is gathered where the failure left it; the processes
    // that do not observe are done.
    const double dt = integ_.currentDt();
    if (dist_) refreshWhole(true);
    // The kept pieces put together on the observing process (collective).
    if (dist_ && keepsCopies_) {
      Snapshot whole = dist_->gatherPieces(keptPiece_, lastGood_ ? lastGood_->state : Snapshot{});
      if (lastGood_) lastGood_->state = std::move(whole);
    }
    System& sys = target();
    if (!observing()) {
      failure_ = Failure{{}, e.what(), false};
      return Outcome::Failed;
    }
    Failure f{diagnose(sys, e.kind(), schedule_.domain, dt), {}, false};
    if (lastGood_) { // back to the kept state, its counters and the observers' mark
      restore(lastGood_->state, sys, targetIntegrator());
      rankAtLastGoodState(f.diagnosis, sys, dt);
      counters_ = lastGood_->counters;
      for (std::size_t k = 0; k < lastGood_->feeds.size(); ++k)
        (*schedule_.feeds)[k].restore(lastGood_->feeds[k]);
      if (obs_.rewound) obs_.rewound(lastGood_->mark, counters_);
      f.restoredKept = true;
    }
    f.report = failureReport(f.diagnosis, e.what());
    failure_ = std::move(f);
    return Outcome::Failed;
  } catch (const StopRequested&) {
    return Outcome::Stopped;
  }
  return Outcome::Finished;
}

} // namespace electrodem
