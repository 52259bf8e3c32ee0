#pragma once
// Test support: the implicit solver options the physics tests run under. ctest runs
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

#include <algorithm>
#include <cstdlib>
#include <iterator>
#include <stdexcept>
#include <string>
#include <utility>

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
    using Set = void (*)(ImplicitParams&);
    static const std::pair<const char*, Set> kOptions[] = {
        {"paper",
         [](ImplicitParams& q) {
           q.ordering = SweepOrdering::GaussSeidel;
           q.acceleration = Acceleration::None;
           q.predictor = Predictor::None;
           q.control.rule = StepRule::Paper;
         }},
        {"gauss_seidel", [](ImplicitParams& q) { q.ordering = SweepOrdering::GaussSeidel; }},
        {"jacobi", [](ImplicitParams& q) { q.ordering = SweepOrdering::Jacobi; }},
        {"coloured", [](ImplicitParams& q) { q.ordering = SweepOrdering::Coloured; }},
        {"anderson", [](ImplicitParams& q) { q.acceleration = Acceleration::Anderson; }},
        {"plain", [](ImplicitParams& q) { q.acceleration = Acceleration::None; }},
        {"explicit", [](ImplicitParams& q) { q.predictor = Predictor::Explicit; }},
        {"extrapolated", [](ImplicitParams& q) { q.predictor = Predictor::Extrapolated; }},
        {"start", [](ImplicitParams& q) { q.predictor = Predictor::None; }},
        {"pi", [](ImplicitParams& q) { q.control.rule = StepRule::PI; }},
    };
    const auto* hit = std::find_if(std::begin(kOptions), std::end(kOptions),
                                   [&](const auto& opt) { return o == opt.first; });
    if (hit == std::end(kOptions))
      throw std::invalid_argument("ELECTRODEM_TEST_SOLVER: unknown option \"" + o + "\" in \"" +
                                  spec + "\"");
    hit->second(p);
  }
  return p;
}

} // namespace electrodem::test_support
