// make_specimen: builds a specimen model by name; the one place the CLI and the simulated press learn which
// models exist and what parameters they take.
//
// Configuration time only (may throw std::invalid_argument naming the model and the offending key or value);
// thread-safe (no shared mutable state).
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "drivers/frame_types.hpp"
#include "sim/specimen/parameter_set.hpp"
#include "sim/specimen/specimen_model.hpp"

namespace pressrig::sim {

std::vector<std::string> specimen_model_names();  // {"elastic", "granular"}

// Parameter specs (name, default, unit, description) of a model; throws for an unknown model.
const std::vector<ParameterSpec>& specimen_parameters(const std::string& model);

std::unique_ptr<SpecimenModel> make_specimen(const std::string& model, const frame::SpecimenGeometry& geometry,
                                             const std::map<std::string, double>& overrides = {});

}  // namespace pressrig::sim
