#include "sim/specimen/elastic_specimen.hpp"

#include <limits>

namespace pressrig::sim {

const std::vector<ParameterSpec>& elastic_specimen_parameters() {
  static const std::vector<ParameterSpec> specs = {
      {"shear_modulus", 29e9, "Pa", "grain shear modulus G (glass)", ParameterConstraint::grain_modulus},
      {"poisson_ratio", 0.2, "1", "grain Poisson ratio nu", ParameterConstraint::poisson},
      {"volume_fraction", 0.6, "1", "solid volume fraction phi at the fill height",
       ParameterConstraint::packing},
      {"coordination_number", 6.0, "1", "mean contacts per grain Z", ParameterConstraint::positive},
      {"break_stress", std::numeric_limits<double>::infinity(), "Pa",
       "stress above which the specimen is reported broken (inf: never)", ParameterConstraint::positive},
  };
  return specs;
}

ElasticSpecimen::ElasticSpecimen(const frame::SpecimenGeometry& geometry, const ParameterValues& parameters)
    : geometry_(geometry),
      skeleton_{effective_medium_modulus(parameters["shear_modulus"], parameters["poisson_ratio"],
                                         parameters["volume_fraction"], parameters["coordination_number"])},
      initial_volume_fraction_(parameters["volume_fraction"]),
      break_stress_(parameters["break_stress"]) {}

double ElasticSpecimen::step(double compression, double /*dt*/) {
  compression_ = compression;
  if (broken_) {
    stiffness_ = 0.0;
    return 0.0;
  }
  const double strain = compression / geometry_.height;
  const double stress = skeleton_.stress(strain);
  if (stress > break_stress_) {
    broken_ = true;
    stiffness_ = 0.0;
    return 0.0;
  }
  stiffness_ = skeleton_.tangent_modulus(strain) * geometry_.area / geometry_.height;
  return stress * geometry_.area;
}

double ElasticSpecimen::volume_fraction() const {
  return initial_volume_fraction_ * geometry_.height / height();
}

}  // namespace pressrig::sim
