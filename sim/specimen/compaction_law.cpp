#include "sim/specimen/compaction_law.hpp"

#include <algorithm>
#include <cmath>

namespace pressrig::sim {

CompactionLaw::CompactionLaw(const CompactionParameters& parameters) : parameters_(parameters) {}

void CompactionLaw::raise_history(double stress) {
  const double saturation = std::exp(-stress / parameters_.irreversible_stress);
  const double equilibrium_rise = parameters_.irreversible_strain * (history_saturation_ - saturation);
  // Floored so that a huge first load on a loose packing cannot underflow u to 0.
  activation_ = std::max(1e-300, activation_ * std::exp(-equilibrium_rise / parameters_.log_strain));
  history_saturation_ = saturation;
  history_max_ = stress;
}

double CompactionLaw::update(double skeleton_stress) {
  const double played = std::clamp(played_stress_, skeleton_stress - parameters_.travel_threshold,
                                   skeleton_stress + parameters_.travel_threshold);
  const double travel = std::abs(played - played_stress_);
  // The irreversible part counts loading travel only, twice: a symmetric cycle compacts the packing as much
  // as its whole travel would, but an unloading does not. Driven by unloading too, its feedback in strain
  // control (more compaction, so less stress, so more travel) has a gain of Y' de_i/dxi, about 5 on a fresh
  // packing: the continuous law then has no solution, and 3 s into a slow unloading the load fell from
  // 1679 N to 0 within 15 ms.
  const double loading_travel = 2.0 * std::max(played - played_stress_, 0.0);
  played_stress_ = played;
  if (skeleton_stress > history_max_) raise_history(skeleton_stress);
  if (travel == 0.0) return plastic_strain();

  // Irreversible: exact update of the linear law in u, then e_i follows u logarithmically.
  const double shaken = std::min(1.0, parameters_.rate / parameters_.log_strain * loading_travel);
  const double old_activation = activation_;
  activation_ += (1.0 - activation_) * shaken;
  const double ratio = (activation_ - old_activation) / old_activation;  // >= 0 since u <= 1
  const double log_ratio = ratio < 1e-4 ? ratio * (1.0 - 0.5 * ratio) : std::log1p(ratio);
  irreversible_ += parameters_.log_strain * log_ratio;

  // Reversible: first-order relaxation towards the stress-dependent density.
  const double target = parameters_.reversible_strain * skeleton_stress /
                        (skeleton_stress + parameters_.reversible_stress);
  const double pull = std::min(1.0, parameters_.reversible_rate * travel);
  reversible_ += pull * (target - reversible_);
  return plastic_strain();
}

}  // namespace pressrig::sim
