#pragma once
// Advancing a system to a given time, landing on it exactly (§12.10).
#include "electrodem/integrate/integrator.hpp"
#include "electrodem/sim/system.hpp"

#include <functional>

namespace electrodem {

using StepObserver = std::function<void(const System&, const StepRecord&)>;

/// Steps until sys.time() == tEnd; calls observer after every accepted step.
/// Returns the number of accepted steps.
std::size_t advanceTo(System& sys, Integrator& integrator, double tEnd,
                      const StepObserver& observer = {});

} // namespace electrodem
