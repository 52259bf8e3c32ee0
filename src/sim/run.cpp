// Advancing a system to a given time (§12.10) and removing particles between steps.
#include "electrodem/sim/run.hpp"

#include "electrodem/core/error.hpp"

#include <cmath>

namespace electrodem {

std::vector<std::size_t> removeParticles(System& sys, Integrator& integrator,
                                         std::span<const std::size_t> indices) {
  std::vector<std::size_t> removed = sys.removeParticles(indices);
  integrator.particlesRemoved(removed);
  return removed;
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
