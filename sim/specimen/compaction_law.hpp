// CompactionLaw: the permanent (plastic) strain a granular column accumulates under stress excursions.
//
// Driving variable: the skeleton-stress travel xi = integral |dp| (Pa) of the stress seen through a play
// (backlash) of half-width w: p follows s only once s is more than w away from it. Every excursion, whether a
// cycle, a ramp or a release, shakes the packing; quiet holds do not compact it, and neither does the servo's
// jitter around a held setpoint, whose travel (summed over 1e6 ticks of a relaxation hold) would otherwise
// compact a packing as much as a real excursion.
//
// Irreversible part e_i: an activated, log-time approach to an equilibrium set by the highest stress the
// packing has ever carried, s_hist:
//   e_eq(s_hist) = D_irr (1 - exp(-s_hist / s_irr))                         (plateau at large amplitude)
//   de_i/dxi    = r (exp((e_eq - e_i)/e_c) - 1)                             (no compaction at e_i >= e_eq)
// Far from equilibrium e_i = e_c ln(1 + xi/xi*) with xi* = e_c / (r exp(e_eq/e_c)): linear at first, then
// logarithmic in the number of cycles, so the cycle-averaged height falls as -ln t. In u = exp(-(e_eq -
// e_i)/e_c) the law is linear, du/dxi = (r/e_c)(1 - u), which is integrated per tick as
// u <- u + (1 - u) k dxi with k = r/e_c (exact to O((k dxi)^2), and k dxi << 1 at servo rates); e_i is advanced by e_c ln(u_new/u_old), with a series for the usual tiny
// ratios. A rise of s_hist rescales u by exp(-de_eq/e_c) (the only exp calls, and only while s_hist rises).
//
// Reversible part e_r: relaxes, per unit stress travel, towards a stress-dependent density:
//   de_r/dxi = k_r (D_rev s/(s + s_rev) - e_r)
// Averaged over a cycle between 0 and 2 s_a this settles at a value that grows with the amplitude s_a, and
// falls again when the amplitude is lowered: the reversible branch, retraced on every pass once e_i has
// reached its plateau.
//
// Lifecycle: configured once, update() once per tick by the owning specimen; single-threaded, no allocation.
#pragma once

#include <algorithm>

namespace pressrig::sim {

struct CompactionParameters {
  double log_strain = 1e-3;            // e_c, strain per e-fold of stress travel
  double rate = 1.8e-14;               // r, 1/Pa
  double irreversible_strain = 0.02;   // D_irr
  double irreversible_stress = 1e6;    // s_irr, Pa
  double reversible_strain = 6e-3;     // D_rev
  double reversible_stress = 2e6;      // s_rev, Pa
  double reversible_rate = 2e-8;       // k_r, 1/Pa
  double travel_threshold = 2e4;       // w, Pa: stress jitter below it does not compact
};

class CompactionLaw {
 public:
  explicit CompactionLaw(const CompactionParameters& parameters);

  // Feeds this tick's skeleton stress (Pa); returns the total plastic strain e_i + e_r.
  double update(double skeleton_stress);

  double irreversible_strain() const { return irreversible_; }
  double reversible_strain() const { return reversible_; }
  double plastic_strain() const { return irreversible_ + reversible_; }
  double history_max_stress() const { return history_max_; }
  // The signed stress travel update(skeleton_stress) would register (0 inside the play); does not change
  // state.
  double travel_towards(double skeleton_stress) const {
    return std::clamp(played_stress_, skeleton_stress - parameters_.travel_threshold,
                      skeleton_stress + parameters_.travel_threshold) -
           played_stress_;
  }

 private:
  void raise_history(double stress);

  CompactionParameters parameters_;
  double irreversible_ = 0.0;
  double reversible_ = 0.0;
  double activation_ = 1.0;       // u = exp(-(e_eq - e_i)/e_c), in (0, 1]
  double history_max_ = 0.0;
  double history_saturation_ = 1.0;  // exp(-s_hist / s_irr)
  double played_stress_ = 0.0;  // p: the skeleton stress seen through the play
};

}  // namespace pressrig::sim
