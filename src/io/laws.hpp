#pragma once
// The law registry: the keys of the laws and of their per-species and per-pair
// parameters, declared in laws.cpp. Read it to add a law.
#include "electrodem/force/force_model.hpp"
#include "electrodem/state/species.hpp"

#include "schema_reader.hpp"

#include <vector>

namespace electrodem::io::schema {

/// [contact]: the contact laws chosen by name, each with its keys (on the ForceModel).
const std::vector<Field<ForceModel>>& contactFields();
/// [[species]] after `name`: the material parameters (the laws' per-species values).
const std::vector<Field<Species>>& speciesFields();
/// [[species_pairs]] after `between`: the per-pair parameters (PairParams).
const std::vector<Field<PairParams>>& pairFields();

} // namespace electrodem::io::schema
