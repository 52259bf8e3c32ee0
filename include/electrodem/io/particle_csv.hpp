#pragma once
// The particles.csv reader (docs/scenario.md).
#include "electrodem/state/particles.hpp"
#include "electrodem/state/species.hpp"

#include <string_view>

namespace electrodem::io {

/// Parses particle CSV text (the format of particles.csv, docs/scenario.md: a header row of
/// column names, then one particle per row; '#' lines and blank lines skipped) and appends
/// one particle per row to `particles`, so "particle N" in a message counts the particles
/// already there. fileName names the CSV in messages ("<fileName>:<line>: ..."); species
/// names resolve against `species`; rows without a temperature column get
/// defaultTemperature. Throws ScenarioError on a bad header, row, cell or an empty CSV.
/// build() reads the particles.csv file and calls this; it touches no file itself.
void parseParticleCsv(std::string_view text, std::string_view fileName, const SpeciesTable& species,
                      double defaultTemperature, ParticleStore& particles);

} // namespace electrodem::io
