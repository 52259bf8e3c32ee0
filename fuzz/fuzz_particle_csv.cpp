// libFuzzer target: arbitrary bytes through the particle CSV reader (particles.csv,
// io::parseParticleCsv), then what build() does next with the particles: charges and the
// initial-overlap neighbour search (docs/bad_input.md).
//
// Findings: a crash, a sanitizer report, a hang (-timeout), or any exception other than
// electrodem::InvalidArgument (ScenarioError derives from it).
#include "electrodem/io/particle_csv.hpp"
#include "electrodem/io/scenario.hpp"
#include "electrodem/neighbor/neighbor_list.hpp"
#include "fuzz_common.hpp"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <string_view>
#include <typeinfo>

namespace {

using namespace electrodem;

[[noreturn]] void finding(const std::string& what, const std::string& detail) {
  fuzz::finding("fuzz_particle_csv", what, detail);
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const SpeciesTable species = fuzz::readerSpecies();
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  ParticleStore particles;
  try {
    io::parseParticleCsv(text, "fuzz.csv", species, 300.0, particles);
  } catch (const InvalidArgument&) {
    return 0; // rejected with a message: the expected outcome for bad input
  } catch (const std::exception& e) {
    finding("parseParticleCsv threw " + std::string(typeid(e).name()), e.what());
  }
  try {
    assignCharges(particles, ChargeRule::PerUnitArea, 100.0);
    // As build()'s initial-overlap check: contact range, automatic skin.
    NeighborList list(CutoffRule{.radiusFactor = 1.0, .fixed = 0.0}, NeighborSettings{});
    list.build(particles);
  } catch (const InvalidArgument&) {
    return 0;
  } catch (const std::exception& e) {
    finding("after the CSV: " + std::string(typeid(e).name()), e.what());
  }
  return 0;
}
