#include "sim/specimen/parameter_set.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace pressrig::sim {
namespace {

bool satisfies(double value, ParameterConstraint constraint) {
  if (std::isnan(value)) return false;
  switch (constraint) {
    case ParameterConstraint::positive: return value > 0.0;
    case ParameterConstraint::non_negative: return value >= 0.0;
    case ParameterConstraint::unit_interval: return value > 0.0 && value < 1.0;
    case ParameterConstraint::at_least_one: return value >= 1.0 && std::isfinite(value);
    case ParameterConstraint::poisson: return value > 0.0 && value < 0.5;
    case ParameterConstraint::packing: return value > 0.0 && value <= densest_packing;
    case ParameterConstraint::grain_modulus: return value > 0.0 && value <= 1e12;
  }
  return false;
}

const char* describe(ParameterConstraint constraint) {
  switch (constraint) {
    case ParameterConstraint::positive: return "> 0";
    case ParameterConstraint::non_negative: return ">= 0";
    case ParameterConstraint::unit_interval: return "in (0, 1)";
    case ParameterConstraint::at_least_one: return "finite and >= 1";
    case ParameterConstraint::poisson: return "in (0, 0.5)";
    case ParameterConstraint::packing: return "in (0, 0.74048], the densest packing of spheres (fcc)";
    case ParameterConstraint::grain_modulus:
      return "in (0, 1e12], above any grain material's (diamond: 4.8e11)";
  }
  return "valid";
}

}  // namespace

ParameterValues::ParameterValues(const std::string& model, const std::vector<ParameterSpec>& specs,
                                 const std::map<std::string, double>& overrides)
    : model_(model) {
  for (const auto& spec : specs) values_[spec.name] = spec.default_value;
  for (const auto& [name, value] : overrides) {
    if (values_.find(name) == values_.end()) {
      std::ostringstream message;
      message << model << ": unknown parameter '" << name << "' (known:";
      for (const auto& spec : specs) message << ' ' << spec.name;
      message << ')';
      throw std::invalid_argument(message.str());
    }
    values_[name] = value;
  }
  for (const auto& spec : specs) {
    const double value = values_[spec.name];
    if (!satisfies(value, spec.constraint)) {
      std::ostringstream message;
      message.precision(10);  // 0.9999999 must not read as 1
      message << model << ": parameter '" << spec.name << "' = " << value << " must be "
              << describe(spec.constraint) << " (" << spec.unit << ')';
      throw std::invalid_argument(message.str());
    }
  }
}

double ParameterValues::operator[](const std::string& name) const {
  const auto found = values_.find(name);
  if (found == values_.end()) throw std::logic_error(model_ + ": parameter '" + name + "' was never declared");
  return found->second;
}

}  // namespace pressrig::sim
