#include "sim/specimen/specimen_factory.hpp"

#include <cmath>
#include <stdexcept>

#include "sim/specimen/elastic_specimen.hpp"
#include "sim/specimen/granular_specimen.hpp"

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
  if (model == "elastic") return std::make_unique<ElasticSpecimen>(geometry, values);
  return std::make_unique<GranularSpecimen>(geometry, values);
}

}  // namespace pressrig::sim
