#include "sim/specimen/granular_specimen.hpp"

#include <algorithm>
#include <cmath>

namespace pressrig::sim {
namespace {

RelaxationLaw relaxation_law(const ParameterValues& p) {
  return {p["A"], p["B"], p["C"], p["tau1"], p["tau_max"], p["modes_per_decade"]};
}

CompactionParameters compaction_parameters(const ParameterValues& p) {
  return {p["compaction_log_strain"], p["compaction_rate"], p["irreversible_strain"], p["irreversible_stress"],
          p["reversible_strain"],     p["reversible_stress"], p["reversible_rate"], p["travel_threshold"]};
}

}  // namespace

const std::vector<ParameterSpec>& granular_specimen_parameters() {
  using C = ParameterConstraint;
  static const std::vector<ParameterSpec> specs = {
      {"shear_modulus", 29e9, "Pa", "grain shear modulus G (glass)", C::grain_modulus},
      {"poisson_ratio", 0.2, "1", "grain Poisson ratio nu", C::poisson},
      {"volume_fraction", 0.6, "1", "solid volume fraction at the fill height", C::packing},
      {"coordination_number", 6.0, "1", "mean contacts per grain Z", C::positive},
      {"A", 0.9, "1", "relaxation: A in A + B exp(-t/tau1) - C ln t", C::unit_interval},
      {"B", 0.09, "1", "relaxation: amplitude of the fast (single-grain) mode", C::non_negative},
      {"C", 2e-3, "1", "relaxation: slope of the logarithmic (collective) part", C::positive},
      {"tau1", 1.4, "s", "relaxation: fast relaxation time", C::positive},
      {"tau_max", 1e6, "s", "relaxation: slowest logarithmic mode", C::positive},
      {"modes_per_decade", 4.0, "1", "relaxation: logarithmic modes per decade of time", C::at_least_one},
      {"compaction_log_strain", 1e-3, "1", "compaction: strain per e-fold of stress travel (e_c)",
       C::positive},
      {"compaction_rate", 1.8e-14, "1/Pa", "compaction: irreversible rate r (0: none)", C::non_negative},
      {"irreversible_strain", 0.02, "1", "compaction: irreversible strain at the plateau (D_irr)",
       C::non_negative},
      {"irreversible_stress", 1e6, "Pa", "compaction: stress scale of the irreversible plateau", C::positive},
      {"reversible_strain", 6e-3, "1", "compaction: reversible strain scale (D_rev)", C::non_negative},
      {"reversible_stress", 2e6, "Pa", "compaction: stress scale of the reversible branch", C::positive},
      {"reversible_rate", 2e-8, "1/Pa", "compaction: reversible relaxation per stress travel (0: none)",
       C::non_negative},
      {"travel_threshold", 2e4, "Pa", "compaction: play half-width; stress jitter below it does not compact",
       C::non_negative},
  };
  return specs;
}

GranularSpecimen::GranularSpecimen(const frame::SpecimenGeometry& geometry, const ParameterValues& parameters)
    : geometry_(geometry),
      skeleton_{effective_medium_modulus(parameters["shear_modulus"], parameters["poisson_ratio"],
                                         parameters["volume_fraction"], parameters["coordination_number"])},
      spectrum_(relaxation_law(parameters), "granular"),
      compaction_(compaction_parameters(parameters)),
      initial_volume_fraction_(parameters["volume_fraction"]),
      stiffness_per_modulus_(geometry.area / geometry.height) {}

// Compaction and skeleton stress are coupled: s = Y (e - e_p)^(3/2) with e_p driven by this tick's stress
// travel. Feeding the law the previous tick's stress (explicit) is a fixed-point iteration whose gain is
// Y' de_p/dxi; on a packing loaded past its stress history that is ~5 (1 MPa, first loading), so in position
// or strain control every tick overshoots the last, the swings outgrow the play and the load collapses to 0
// while the platen advances. Instead the travel is solved implicitly, linearised about the trial stress s*
// (elastic at the old e_p): travel = travel(s*) / (1 + Y' de_p/dxi). Exact for loading; on unloading it damps
// the compaction feedback (ratio Y'k / (1 + Y'k) < 1 per tick) instead of letting it run away.
double GranularSpecimen::step(double compression, double dt) {
  compression_ = compression;
  const double strain = compression / geometry_.height;
  const double trial_elastic = strain - compaction_.plastic_strain();
  const double trial_stress = skeleton_.stress(trial_elastic);
  double driving_stress = trial_stress;
  if (const double trial_travel = compaction_.travel_towards(trial_stress); trial_travel != 0.0) {
    CompactionLaw probe = compaction_;  // value type: a copy, no allocation
    const double per_travel =
        std::abs(probe.update(trial_stress) - compaction_.plastic_strain()) / std::abs(trial_travel);
    const double feedback = skeleton_.tangent_modulus(trial_elastic) * per_travel;
    driving_stress = trial_stress - trial_travel * feedback / (1.0 + feedback);
  }
  const double plastic = compaction_.update(driving_stress);
  const double elastic_strain = strain - plastic;
  skeleton_stress_ = skeleton_.stress(elastic_strain);
  const double stress = spectrum_.update(skeleton_stress_, dt);
  if (elastic_strain <= 0.0) {
    stiffness_ = 0.0;
    return 0.0;
  }
  stiffness_ = skeleton_.tangent_modulus(elastic_strain) * stiffness_per_modulus_;
  return std::max(0.0, stress) * geometry_.area;
}

double GranularSpecimen::volume_fraction() const {
  return initial_volume_fraction_ * geometry_.height / height();
}

}  // namespace pressrig::sim
