#pragma once
// Test support: the implicit solver options the physics tests run under (issue 11). ctest runs
// every physics test once per variant (tests/CMakeLists.txt sets ELECTRODEM_TEST_SOLVER), so
// each analytic or conservation check holds for each solver option without a copied test.
//
// ELECTRODEM_TEST_SOLVER is a '+'-separated list of options applied to the library's defaults:
//   paper         the paper's solver: Gauss-Seidel, plain sweeps, no predictor, (C.5)
//   gauss_seidel, jacobi, coloured      the sweep ordering
//   anderson, plain                     the acceleration
//   explicit, extrapolated, start       the predictor
//   pi                                  the PI step rule
// Unset or empty: the library's defaults. An unknown option fails loudly.
#include "electrodem/integrate/implicit_staggered.hpp"

#include <cstdlib>
#include <stdexcept>
#include <string>

namespace electrodem::test_support {

inline ImplicitParams testImplicitParams() {
  ImplicitParams p;
  const char* env = std::getenv("ELECTRODEM_TEST_SOLVER");
  const std::string spec = env ? env : "";
  std::size_t at = 0;
  while (at < spec.size()) {
    const std::size_t end = std::min(spec.find('+', at), spec.size());
    const std::string o = spec.substr(at, end - at);
    at = end + 1;
    if (o == "paper") {
      p.ordering = SweepOrdering::GaussSeidel;
      p.acceleration = Acceleration::None;
      p.predictor = Predictor::None;
      p.control.rule = StepRule::Paper;
    } else if (o == "gauss_seidel") {
      p.ordering = SweepOrdering::GaussSeidel;
    } else if (o == "jacobi") {
      p.ordering = SweepOrdering::Jacobi;
    } else if (o == "coloured") {
      p.ordering = SweepOrdering::Coloured;
    } else if (o == "anderson") {
      p.acceleration = Acceleration::Anderson;
    } else if (o == "plain") {
      p.acceleration = Acceleration::None;
    } else if (o == "explicit") {
      p.predictor = Predictor::Explicit;
    } else if (o == "extrapolated") {
      p.predictor = Predictor::Extrapolated;
    } else if (o == "start") {
      p.predictor = Predictor::None;
    } else if (o == "pi") {
      p.control.rule = StepRule::PI;
    } else {
      throw std::invalid_argument("ELECTRODEM_TEST_SOLVER: unknown option \"" + o + "\" in \"" +
                                  spec + "\"");
    }
  }
  return p;
}

} // namespace electrodem::test_support
