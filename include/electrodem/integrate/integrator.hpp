#pragma once
// Integrators advance a System by one accepted step, never past a time limit (so output
// times and the end time are hit exactly, §12.10).
#include "electrodem/integrate/step_record.hpp"

namespace electrodem {

class System;

class Integrator {
public:
  virtual ~Integrator() = default;
  /// Advances by one accepted step of size <= tLimit - time; returns its record.
  virtual StepRecord step(System& sys, double tLimit) = 0;
  /// Step size the next step will try (before shortening to tLimit).
  virtual double currentDt() const = 0;
};

} // namespace electrodem
