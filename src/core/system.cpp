#include "electrodem/sim/system.hpp"

#include "electrodem/core/error.hpp"
#include "electrodem/sim/run.hpp"

#include <cmath>

namespace electrodem {

System::System(ParticleStore particles, SpeciesTable species, ForceModel model,
               NeighborSettings neighbors)
    : particles_(std::move(particles)), forces_(model, std::move(species)),
      lists_(model, neighbors) {
  for (std::size_t i = 0; i < particles_.size(); ++i)
    require(particles_.species(i) < forces_.species().size(),
            ("particle " + std::to_string(i) + ": species").c_str(), particles_.species(i),
            "an id of the system's species table");
  refresh();
  // Pairs that start above eps_crit are bonded from the first step (a checkpoint's restore
  // replaces this history with its own).
  forces_.bondInitialOverlaps(particles_, lists_, history_);
}

void System::refresh() {
  forces_.prepare(particles_);
  updateLists();
}

void System::computeForces(double dt, EvalPoint at, std::vector<Vec3>& force,
                           std::vector<Vec3>& moment) {
  updateLists();
  forces_.forcesOnAll(particles_, lists_, history_, dt, at,
                      slots_.current(lists_.contacts(), history_) ? &slots_ : nullptr, force,
                      moment);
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

} // namespace electrodem
