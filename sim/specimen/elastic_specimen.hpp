// `elastic`: a reversible Hertzian granular column, stress = Y * strain^(3/2), no dissipation, no memory.
//
// Lifecycle and threading as SpecimenModel. Built by make_specimen("elastic", ...); see
// elastic_specimen_parameters() for the parameter list. Optionally breaks (stress above break_stress) so
// the frame's break detection can be exercised.
#pragma once

#include <algorithm>

#include <vector>

#include "sim/specimen/hertz_skeleton.hpp"
#include "sim/specimen/parameter_set.hpp"
#include "sim/specimen/specimen_model.hpp"

namespace pressrig::sim {

const std::vector<ParameterSpec>& elastic_specimen_parameters();

class ElasticSpecimen final : public SpecimenModel {
 public:
  ElasticSpecimen(const frame::SpecimenGeometry& geometry, const ParameterValues& parameters);

  double step(double compression, double dt) override;
  double tangent_stiffness() const override { return stiffness_; }
  const frame::SpecimenGeometry& geometry() const override { return geometry_; }
  double height() const override { return std::min(geometry_.height - compression_, rest_height()); }
  double rest_height() const override { return geometry_.height; }
  double volume_fraction() const override;
  std::string name() const override { return "elastic"; }
  bool broken() const override { return broken_; }

  double modulus() const { return skeleton_.modulus; }

 private:
  frame::SpecimenGeometry geometry_;
  HertzSkeleton skeleton_;
  double initial_volume_fraction_;
  double break_stress_;
  double compression_ = 0.0;
  double stiffness_ = 0.0;
  bool broken_ = false;
};

}  // namespace pressrig::sim
