#include "electrodem/integrate/implicit_staggered.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/core/parallel.hpp"
#include "electrodem/system/system.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>

namespace electrodem {

// ---------------------------------------------------------------- implicit phi-scheme

void validate(const ImplicitParams& p) {
  require(std::isfinite(p.phi) && p.phi >= 0.0 && p.phi <= 1.0, "phi", p.phi, "in [0, 1]");
  validate(p.anderson);
  validate(p.control);
}

ImplicitStaggered::ImplicitStaggered(ImplicitParams p)
    : p_(p), controller_((validate(p), p.control)), dt_(p.control.dtInitial), mixer_(p.anderson) {}

void ImplicitStaggered::restore(const IntegratorState& st) {
  require(std::isfinite(st.dt) && st.dt > 0.0, "restored step size dt", st.dt, "finite and > 0");
  require(std::isfinite(st.controllerMemory) && st.controllerMemory >= 0.0,
          "restored step-controller memory", st.controllerMemory, "finite and >= 0");
  require(st.force.size() == st.moment.size(), "restored predictor moment count", st.moment.size(),
          detail::concat("the predictor force count ", st.force.size()).c_str());
  require(std::isfinite(st.forceDt) && st.forceDt >= 0.0, "restored predictor step size",
          st.forceDt, "finite and >= 0");
  dt_ = st.dt;
  previousError_ = st.controllerMemory;
  fPrev_ = st.force;
  mPrev_ = st.moment;
  dtPrev_ = st.forceDt;
}

void ImplicitStaggered::particlesRemoved(std::span<const std::size_t> removed) {
  if (removed.empty()) return;
  eraseIndices(fPrev_, removed);
  eraseIndices(mPrev_, removed);
  colouring_ = Colouring{};
}

void ImplicitStaggered::particlesAdded(std::size_t count) {
  if (count == 0) return;
  // No previous start force for the new particles: one step without extrapolation.
  fPrev_.clear();
  mPrev_.clear();
  colouring_ = Colouring{};
}

void ImplicitStaggered::particlesReordered(std::span<const std::size_t> order) {
  // The extrapolated predictor's start forces go with their particles (a cache of the
  // particle count's size only: one that is not is dropped at the next step anyway).
  if (fPrev_.size() == order.size()) permuteInto(fPrev_, order);
  if (mPrev_.size() == order.size()) permuteInto(mPrev_, order);
  colouring_ = Colouring{};
}

namespace {

/// (3.5), guarded: a non-finite sum is a diverged sweep (infinite error: step() restarts
/// with a smaller dt, and the dt floor, not the sweep, decides when to give up); nothing
/// moved and nothing changed counts as converged.
double sweepError(double changed, double moved) {
  if (!std::isfinite(changed) || !std::isfinite(moved))
    return std::numeric_limits<double>::infinity();
  if (moved == 0.0) return changed == 0.0 ? 0.0 : std::numeric_limits<double>::infinity();
  return changed / moved;
}

// (3.5) from the per-particle terms, summed exactly over the owned particles.
double sweepError(System& sys, std::span<const double> changed, std::span<const double> moved) {
  std::array<double, 2> sums{};
  sys.sumOwned({changed, moved}, sums);
  return sweepError(sums[0], sums[1]);
}

} // namespace

void ImplicitStaggered::PhiUpdate::storeInto(ParticleStore& s, std::size_t i) const {
  s.position(i) = r;
  s.velocity(i) = v;
  s.angularVelocity(i) = w;
}

Vec3 ImplicitStaggered::positionFrom(std::size_t i, const Vec3& v, double dt) const {
  return r0_[i] + dt * (p_.phi * v + (1.0 - p_.phi) * v0_[i]); // (3.2)
}

ImplicitStaggered::PhiUpdate ImplicitStaggered::phiUpdate(const ParticleStore& s, std::size_t i,
                                                          const Vec3& f, const Vec3& m,
                                                          double dt) const {
  const double phi = p_.phi;
  PhiUpdate u;
  u.v = v0_[i] + (dt / s.mass(i)) * (phi * f + (1.0 - phi) * f0_[i]); // (3.1)
  u.r = positionFrom(i, u.v, dt);
  u.w = w0_[i] + (dt / s.inertia(i)) * (phi * m + (1.0 - phi) * m0_[i]);
  return u;
}

bool ImplicitStaggered::predict(System& sys, double dt) const {
  auto& s = sys.particles();
  const bool extrapolate =
      p_.predictor == Predictor::Extrapolated && dtPrev_ > 0.0 && fPrev_.size() == s.size();
  const double ratio = extrapolate ? dt / dtPrev_ : 0.0;
  bool finite = true;
  for (std::size_t i = 0; i < s.size(); ++i) {
    // (3.1)-(3.2) with F^{L+1} replaced by its estimate.
    const Vec3 f = extrapolate ? f0_[i] + ratio * (f0_[i] - fPrev_[i]) : f0_[i];
    const Vec3 m = extrapolate ? m0_[i] + ratio * (m0_[i] - mPrev_[i]) : m0_[i];
    const PhiUpdate u = phiUpdate(s, i, f, m, dt);
    if (!u.finite() && sys.owns(i)) {
      finite = false; // an overflowing force: the sweeps start from r^L instead
      break;
    }
    u.storeInto(s, i);
  }
  return sys.allProcesses(finite); // every process starts from r^L, or none
}

void ImplicitStaggered::pack(const System& sys, std::vector<double>& x) const {
  const auto& s = sys.particles();
  x.resize(6 * s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Vec3& v = s.velocity(i);
    const Vec3 w = s.radius(i) * s.angularVelocity(i);
    double* xi = x.data() + 6 * i;
    xi[0] = v.x, xi[1] = v.y, xi[2] = v.z, xi[3] = w.x, xi[4] = w.y, xi[5] = w.z;
  }
}

void ImplicitStaggered::unpack(System& sys, const std::vector<double>& x, double dt) const {
  auto& s = sys.particles();
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double* xi = x.data() + 6 * i;
    const Vec3 v{xi[0], xi[1], xi[2]};
    s.velocity(i) = v;
    s.position(i) = positionFrom(i, v, dt); // r follows v
    s.angularVelocity(i) = (1.0 / s.radius(i)) * Vec3{xi[3], xi[4], xi[5]};
  }
}

void ImplicitStaggered::saveStartState(const System& sys) {
  const auto& s = sys.particles();
  r0_.assign(s.positions().begin(), s.positions().end());
  v0_.assign(s.velocities().begin(), s.velocities().end());
  w0_.assign(s.angularVelocities().begin(), s.angularVelocities().end());
}

void ImplicitStaggered::restoreStartState(System& sys) const {
  auto& s = sys.particles();
  std::copy(r0_.begin(), r0_.end(), s.positions().begin());
  std::copy(v0_.begin(), v0_.end(), s.velocities().begin());
  std::copy(w0_.begin(), w0_.end(), s.angularVelocities().begin());
}

void ImplicitStaggered::startForces(System& sys, double dt) {
  // F^L with the dt of this attempt (the stick law contains dt, §12.3).
  sys.computeForces(dt, EvalPoint::Start, f0_, m0_);
}

double ImplicitStaggered::sweep(System& sys, double dt) {
  switch (p_.ordering) {
  case SweepOrdering::Jacobi:
    return sweepJacobi(sys, dt);
  case SweepOrdering::Coloured:
    return sweepColoured(sys, dt);
  case SweepOrdering::GaussSeidel:
    break;
  }
  return sweepGaussSeidel(sys, dt);
}

double ImplicitStaggered::sweepJacobi(System& sys, double dt) {
  auto& s = sys.particles();
  const std::size_t n = s.size();
  sys.computeForces(dt, EvalPoint::Trial, fk_, mk_); // all from the previous iterate (parallel)
  // The updates are independent; the error sums are exact (sumOwned), so that w_K depends
  // on neither the particles' order, nor the thread count, nor the process count.
  changed_.resize(n);
  moved_.resize(n);
  bool finite = true;
  for (std::size_t i = 0; i < n; ++i) {
    const PhiUpdate u = phiUpdate(s, i, fk_[i], mk_[i], dt);
    if (!u.finite() && sys.owns(i)) {
      finite = false;
      break;
    }
    changed_[i] = norm(u.r - s.position(i));
    moved_[i] = norm(u.r - r0_[i]);
    u.storeInto(s, i);
  }
  if (!sys.allProcesses(finite)) return std::numeric_limits<double>::infinity();
  return sweepError(sys, changed_, moved_);
}

double ImplicitStaggered::sweepGaussSeidel(System& sys, double dt) {
  auto& s = sys.particles();
  double changed = 0.0, moved = 0.0;
  sys.updateLists(); // positions moved in the previous sweep: keep the lists valid
  for (std::size_t i = 0; i < s.size(); ++i) {
    // §12.1: particle i's force from its own previous iterate and the others' latest.
    const ParticleForce f = sys.forceOn(i, dt, EvalPoint::Trial);
    const PhiUpdate u = phiUpdate(s, i, f.force, f.moment, dt);
    // Diverged to overflow or NaN: stop before the non-finite state reaches the lists (a cell
    // build cannot bin it); step() restores the start state and restarts with a smaller dt.
    if (!u.finite()) return std::numeric_limits<double>::infinity();
    changed += norm(u.r - s.position(i));
    moved += norm(u.r - r0_[i]);
    u.storeInto(s, i);
    sys.updateListsAfterMove(i); // the next particle's force must see every contact
  }
  return sweepError(changed, moved);
}

void ImplicitStaggered::updateColouring(const System& sys) {
  // The graph is the union of the lists the force reads neighbours from; an all-pairs near
  // field would make it complete, so it is left out (sweepColoured copies the positions).
  const Interactions& lists = sys.interactions();
  const std::array<const NeighborList*, 2> graph{
      &lists.contacts(), lists.usesNearFieldList() ? &lists.nearField() : nullptr};
  if (!colouring_.current(sys.particles().size(), graph))
    colouring_.build(sys.particles().size(), graph);
}

double ImplicitStaggered::sweepColoured(System& sys, double dt) {
  auto& s = sys.particles();
  const std::size_t n = s.size();
  sys.updateLists(); // as Gauss-Seidel: positions moved in the previous sweep
  updateColouring(sys);
  // All-pairs near field: every particle reads every other one, so it reads the positions at
  // the sweep's start (the near field alone is then Jacobi-like; same fixed point).
  std::span<const Vec3> nearPos;
  if (sys.interactions().nearFieldAllPairs()) {
    rNear_.assign(s.positions().begin(), s.positions().end());
    nearPos = rNear_;
  }
  done_.assign(n, 0);
  changed_.resize(n);
  moved_.resize(n);
  // One pass per list build: colours in order, each colour's particles in parallel (no two
  // share a list entry, so none reads what another writes: the result does not depend on the
  // thread count). A particle that moved past the skin ends the pass after its colour; the
  // lists are rebuilt and recoloured as Gauss-Seidel's updateListsAfterMove would, and the
  // particles not yet done continue in the new colour order. Within the colour that moved too
  // far a pair may be missed for this sweep only; the next sweep sees it.
  for (;;) {
    // The first colour after which the pass must stop (a particle past the skin, or a
    // non-finite update), set by any thread. A flag would not do: a thread that has read
    // "go on" after colour c could set it in colour c + 1 before a slower thread reads it
    // after c, and the two would then leave at different colours and hang (seen under load).
    // Colour c only ever writes c, and c + 1 is reached only if c did not stop.
    constexpr std::size_t kNever = std::numeric_limits<std::size_t>::max();
    std::atomic<std::size_t> stopAfter{kNever};
    std::atomic<bool> bad{false};
    const std::size_t colours = colouring_.colourCount();
#pragma omp parallel if (worthThreads(s.size()))
    for (std::size_t c = 0; c < colours; ++c) {
      const auto members = colouring_.members(c);
#pragma omp for schedule(static)
      for (std::size_t k = 0; k < members.size(); ++k) {
        const std::size_t i = members[k];
        if (done_[i]) continue;
        const ParticleForce f = sys.forceOn(i, dt, EvalPoint::Trial, nearPos);
        const PhiUpdate u = phiUpdate(s, i, f.force, f.moment, dt);
        // Non-finite: never written, so it cannot reach the lists (see sweepGaussSeidel).
        if (!u.finite()) {
          bad.store(true, std::memory_order_relaxed);
          stopAfter.store(c, std::memory_order_relaxed);
          continue;
        }
        changed_[i] = norm(u.r - s.position(i));
        moved_[i] = norm(u.r - r0_[i]);
        u.storeInto(s, i);
        done_[i] = 1;
        if (sys.listsStaleAfterMove(i)) stopAfter.store(c, std::memory_order_relaxed);
      }
      // After the loop's barrier every thread sees colour c's writes: all leave together.
      if (stopAfter.load(std::memory_order_relaxed) <= c) break;
    }
    if (bad) return std::numeric_limits<double>::infinity();
    if (stopAfter == kNever) break;
    ++colouredRebuilds_;
    for (std::size_t i = 0; i < n; ++i) sys.updateListsAfterMove(i); // serial, index order
    updateColouring(sys);
  }
  // (3.5) summed exactly: w_K does not depend on the thread count (as Jacobi's).
  return sweepError(sys, changed_, moved_);
}

// The Anderson step from x_k (iterate_) and G(x_k) (image_): the state becomes the mixed
// iterate, or stays G(x_k). Each process mixes its own particles (ghosts too: they are
// overwritten before they are read); the dot products count the owned ones, exactly, and are
// reduced over the processes, so the weights and the outcome are one process's.
void ImplicitStaggered::mix(System& sys, double dt, bool reset) {
  const std::size_t n = sys.particles().size();
  if (reset) mixer_.reset(iterate_.size(), 6);
  AndersonReduction reduction;
  if (sys.parallelHook()) {
    counted_.resize(n);
    for (std::size_t i = 0; i < n; ++i) counted_[i] = sys.owns(i) ? 1 : 0;
    reduction.counted = counted_;
    reduction.reduce = [&](std::span<ExactSum> sums) { sys.reduceSums(sums); };
  }
  AndersonMixer::Outcome o = mixer_.next(iterate_, image_, reduction);
  if (o == AndersonMixer::Outcome::Plain) return;
  // A mixing step that overflowed (a huge weight on finite images) is not used on any
  // process: the sweep's own image goes on, as the plain iteration would.
  bool finite = true;
  for (std::size_t i = 0; i < n && finite; ++i)
    if (sys.owns(i))
      for (std::size_t c = 0; c < 6; ++c) finite = finite && std::isfinite(iterate_[6 * i + c]);
  if (sys.allProcesses(finite)) unpack(sys, iterate_, dt);
}

StepRecord ImplicitStaggered::step(System& sys, double tLimit) {
  const double t0 = sys.time();
  const double remaining = tLimit - t0;
  require(remaining > 0.0, "time limit minus current time", remaining, "> 0");
  sys.beginStep();
  saveStartState(sys);
  const bool anderson = p_.acceleration == Acceleration::Anderson;
  StepRecord rec;
  for (;;) {
    // §12.10: shorten the step to land exactly on tLimit.
    const bool shortened = landsOnLimit(dt_, remaining);
    const double dt = shortened ? remaining : dt_;
    startForces(sys, dt);
    if (p_.predictor != Predictor::None && !predict(sys, dt)) restoreStartState(sys);
    bool resetMixer = anderson; // at the attempt's first mixing, for the whole state's size
    double w0 = 0.0, wK = 0.0;
    SweepDecision decision = SweepDecision::Continue;
    int K = 0;
    while (decision == SweepDecision::Continue) {
      ++K;
      if (anderson) pack(sys, iterate_);
      wK = sweep(sys, dt);
      if (K == 1) w0 = wK;
      // Non-finite error: the state is no longer usable; restart at once (shrink() then falls
      // back to fallbackReduction since (C.5) gives no finite factor).
      decision = std::isfinite(wK) ? controller_.decide(wK, K) : SweepDecision::Restart;
      if (anderson && decision == SweepDecision::Continue) {
        // The sweep took x_k to G(x_k) (the state now); start the next one from the mixed
        // iterate instead. w_K above is the plain sweep's error of x_k, so acceptance and
        // (C.5) judge the converged map, whatever the mixing did.
        pack(sys, image_);
        mix(sys, dt, resetMixer);
        resetMixer = false;
      }
    }
    if (decision == SweepDecision::Accept) {
      if (p_.predictor == Predictor::Extrapolated) {
        // The next step's startForces() overwrites f0_, m0_: keep these by swapping.
        std::swap(fPrev_, f0_);
        std::swap(mPrev_, m0_);
        dtPrev_ = dt;
      }
      const double factor = controller_.acceptFactor(w0, wK, K, previousError_);
      previousError_ = controller_.errorEstimate(w0, wK, K);
      sys.setTime(shortened ? tLimit : t0 + dt);
      sys.updateLists();
      sys.commitHistory(dt);
      // A step shortened only to land on tLimit says little about the proper size: keep the
      // previous proposal unless the rule asks for a reduction.
      const double proposal = controller_.grow(dt, factor);
      dt_ = (shortened && factor >= 1.0) ? std::max(dt_, proposal) : proposal;
      rec.t = sys.time();
      rec.dt = dt;
      rec.sweeps = K;
      rec.error = wK;
      rec.kineticTranslational = translationalKineticEnergy(sys.particles());
      rec.kineticRotational = rotationalKineticEnergy(sys.particles());
      rec.nextDt = dt_;
      return rec;
    }
    // Restart from t with a smaller step, by (C.5) under either rule.
    restoreStartState(sys);
    dt_ = controller_.shrink(dt, controller_.lambda(w0, wK, K), wK, t0);
    previousError_ = 0.0;
    rec.restarts += 1;
  }
}

} // namespace electrodem
