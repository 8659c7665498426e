// `granular`: a phenomenological model of the glass-bead column of Brujic et al. (PRL 95, 128001, 2005).
//
//   elastic strain  e_e = e - e_p             (e = compression / fill height, e_p from CompactionLaw)
//   skeleton stress s   = Y e_e^(3/2)         (HertzSkeleton, Y from effective-medium theory)
//   stress          sigma = Boltzmann superposition of s over RelaxationSpectrum, clamped at >= 0
//   force           = sigma * area; 0 when e_e <= 0 (platen off the packing)
// The compaction is driven by this tick's stress travel, solved implicitly (linearised; see step()).
// Equations and parameter choices: docs/specimen-models.md. Lifecycle and threading as SpecimenModel.
#pragma once

#include <algorithm>

#include <vector>

#include "sim/specimen/compaction_law.hpp"
#include "sim/specimen/hertz_skeleton.hpp"
#include "sim/specimen/parameter_set.hpp"
#include "sim/specimen/relaxation_spectrum.hpp"
#include "sim/specimen/specimen_model.hpp"

namespace pressrig::sim {

const std::vector<ParameterSpec>& granular_specimen_parameters();

class GranularSpecimen final : public SpecimenModel {
 public:
  GranularSpecimen(const frame::SpecimenGeometry& geometry, const ParameterValues& parameters);

  double step(double compression, double dt) override;
  double tangent_stiffness() const override { return stiffness_; }
  const frame::SpecimenGeometry& geometry() const override { return geometry_; }
  double height() const override { return std::min(geometry_.height - compression_, rest_height()); }
  double rest_height() const override { return geometry_.height * (1.0 - compaction_.plastic_strain()); }
  double volume_fraction() const override;
  std::string name() const override { return "granular"; }
  bool broken() const override { return false; }

  const RelaxationSpectrum& spectrum() const { return spectrum_; }
  const CompactionLaw& compaction() const { return compaction_; }
  double skeleton_stress() const { return skeleton_stress_; }

 private:
  frame::SpecimenGeometry geometry_;
  HertzSkeleton skeleton_;
  RelaxationSpectrum spectrum_;
  CompactionLaw compaction_;
  double initial_volume_fraction_;
  double stiffness_per_modulus_;  // area / height
  double compression_ = 0.0;
  double skeleton_stress_ = 0.0;
  double stiffness_ = 0.0;
};

}  // namespace pressrig::sim
