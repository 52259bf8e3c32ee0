#pragma once
// What the fuzz targets share: how a finding ends the run (the target's name, what, the
// detail, then abort: libFuzzer keeps the input), and the species the particle readers'
// targets resolve names and indices against.
#include "electrodem/state/species.hpp"

#include <cstdio>
#include <cstdlib>
#include <string>

namespace electrodem::fuzz {

[[noreturn]] inline void finding(const char* target, const std::string& what,
                                 const std::string& detail) {
  std::fprintf(stderr, "%s: %s: %s\n", target, what.c_str(), detail.c_str());
  std::abort();
}

/// "binder" (index 0) and "functionalizing" (1, density 5000 kg/m^3).
inline SpeciesTable readerSpecies() {
  SpeciesTable t;
  Species a;
  a.name = "binder";
  t.add(a);
  Species b;
  b.name = "functionalizing";
  b.density = 5000.0;
  t.add(b);
  return t;
}

} // namespace electrodem::fuzz
