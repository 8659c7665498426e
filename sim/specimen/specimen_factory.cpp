#include "sim/specimen/specimen_factory.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "sim/specimen/elastic_specimen.hpp"
#include "sim/specimen/granular_specimen.hpp"
#include "sim/specimen/hertz_skeleton.hpp"

namespace pressrig::sim {
namespace {

void check_geometry(const std::string& model, const frame::SpecimenGeometry& geometry) {
  const auto bad = [](double value) { return !(value > 0.0) || !std::isfinite(value); };
  if (bad(geometry.height))
    throw std::invalid_argument("make_specimen(" + model + "): geometry.height must be finite and > 0 (m)");
  if (bad(geometry.area))
    throw std::invalid_argument("make_specimen(" + model + "): geometry.area must be finite and > 0 (m^2)");
}

}  // namespace

std::vector<std::string> specimen_model_names() { return {"elastic", "granular"}; }

const std::vector<ParameterSpec>& specimen_parameters(const std::string& model) {
  if (model == "elastic") return elastic_specimen_parameters();
  if (model == "granular") return granular_specimen_parameters();
  throw std::invalid_argument("make_specimen: unknown specimen model '" + model + "' (known: elastic, granular)");
}

std::unique_ptr<SpecimenModel> make_specimen(const std::string& model, const frame::SpecimenGeometry& geometry,
                                             const std::map<std::string, double>& overrides) {
  const auto& specs = specimen_parameters(model);
  check_geometry(model, geometry);
  const ParameterValues values(model, specs, overrides);
  // Each value in its range can still combine into a skeleton no frame presses: a coordination number of 1e5
  // at 1e12 Pa took 7.5 kN in the first tick, and 1e308 Pa made Y = inf. Y is bounded by what diamond grains
  // at the densest packing with 12 contacts each would give.
  const double modulus = effective_medium_modulus(values["shear_modulus"], values["poisson_ratio"],
                                                  values["volume_fraction"], values["coordination_number"]);
  if (!(modulus <= max_skeleton_modulus)) {
    std::ostringstream message;
    message.precision(3);
    message << model
            << ": shear_modulus, poisson_ratio, volume_fraction and coordination_number give a skeleton "
            << "modulus Y = " << modulus << " Pa, above " << max_skeleton_modulus
            << " Pa (diamond grains at the densest packing, 12 contacts each)";
    throw std::invalid_argument(message.str());
  }
  if (model == "elastic") return std::make_unique<ElasticSpecimen>(geometry, values);
  const double densest_strain = 1.0 - values["volume_fraction"] / densest_packing;
  if (values["irreversible_strain"] + values["reversible_strain"] >= densest_strain) {
    std::ostringstream message;
    message.precision(6);
    message << model << ": irreversible_strain + reversible_strain = "
            << values["irreversible_strain"] + values["reversible_strain"]
            << " would compact the packing past the densest one (from volume_fraction "
            << values["volume_fraction"] << ", below " << densest_strain << ")";
    throw std::invalid_argument(message.str());
  }
  return std::make_unique<GranularSpecimen>(geometry, values);
}

}  // namespace pressrig::sim
