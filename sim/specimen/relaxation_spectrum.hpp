// RelaxationSpectrum: Boltzmann superposition of a skeleton stress history over a Prony series.
//
// Normalised relaxation function (t in s):
//   R(t) = 1 - B (1 - exp(-t/tau1)) - C sum_k w_k (1 - exp(-t/tau_k))
// with one mode at tau1 and log-uniformly spaced modes tau_k (n per decade, weight w_k = ln(10)/n) from
// about tau_min up to tau_max. The grid starts half a spacing above ln(tau_min) + gamma (Euler's constant),
// which makes sum_k w_k (1 - exp(-t/tau_k)) = ln(t/tau_min) to better than 1e-6 for
// 5 tau_min < t << tau_max; with ln(1/tau_min) = (1 - A - B)/C this is the paper's
//   R(t) = A + B exp(-t/tau1) - C ln t.
// The stress is sigma(t) = R_inf s(t) + sum_m c_m h_m(t), h_m the history of skeleton-stress increments
// filtered by exp(-t/tau_m): h_m <- h_m exp(-dt/tau_m) + ds, with the decay factors precomputed for the
// tick's dt. Lifecycle: configured once, then update() per tick (no allocation; one exp per mode only when dt
// changes, which the frame's fixed servo rate makes once); single-threaded.
#pragma once

#include <cstddef>
#include <vector>

namespace pressrig::sim {

struct RelaxationLaw {
  double A = 0.9;
  double B = 0.09;
  double C = 2e-3;
  double tau1 = 1.4;      // s
  double tau_max = 1e6;   // s, slowest logarithmic mode
  double modes_per_decade = 4.0;

  double tau_min() const;                  // exp(-(1 - A - B)/C)
  double paper_form(double t) const;       // A + B exp(-t/tau1) - C ln t
};

class RelaxationSpectrum {
 public:
  // Throws std::invalid_argument (prefixed with `model`) when the law cannot be represented.
  RelaxationSpectrum(const RelaxationLaw& law, const char* model);

  // The exact relaxation function of the discrete spectrum (for tests and documentation).
  double relaxation(double t) const;
  std::size_t mode_count() const { return taus_.size(); }

  // Feeds the skeleton stress at this tick; returns the relaxed stress.
  double update(double skeleton_stress, double dt) {
    if (dt != dt_) set_time_step(dt);
    const double increment = skeleton_stress - last_skeleton_stress_;
    last_skeleton_stress_ = skeleton_stress;
    // Four partial sums break the add dependency chain; the order is fixed, so results stay deterministic.
    double sum[4] = {0.0, 0.0, 0.0, 0.0};
    const std::size_t n = history_.size();
    for (std::size_t m = 0; m < n; ++m) {
      history_[m] = history_[m] * decay_[m] + increment;
      sum[m & 3u] += weights_[m] * history_[m];
    }
    return equilibrium_fraction_ * skeleton_stress + ((sum[0] + sum[1]) + (sum[2] + sum[3]));
  }

 private:
  void set_time_step(double dt);

  std::vector<double> taus_;
  std::vector<double> weights_;  // c_m: B for tau1, C w_k for the logarithmic modes
  std::vector<double> decay_;
  std::vector<double> history_;
  double equilibrium_fraction_ = 1.0;  // R_inf = 1 - sum c_m
  double last_skeleton_stress_ = 0.0;
  double dt_ = -1.0;
};

}  // namespace pressrig::sim
