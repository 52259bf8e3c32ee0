#pragma once
// Advancing a system to a given time, landing on it exactly (§12.10).
#include "electrodem/integrate/integrator.hpp"
#include "electrodem/sim/system.hpp"

#include <functional>
#include <span>
#include <vector>

namespace electrodem {

using StepObserver = std::function<void(const System&, const StepRecord&)>;

/// Removes particles between steps from the System (System::removeParticles) and tells the
/// integrator (Integrator::particlesRemoved); returns the removed indices, sorted.
std::vector<std::size_t> removeParticles(System& sys, Integrator& integrator,
                                         std::span<const std::size_t> indices);

/// Steps until sys.time() == tEnd; calls observer after every accepted step.
/// Returns the number of accepted steps.
std::size_t advanceTo(System& sys, Integrator& integrator, double tEnd,
                      const StepObserver& observer = {});

} // namespace electrodem
