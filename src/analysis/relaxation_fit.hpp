// Fit of a stress-relaxation hold to Ds(t)/Ds(0) = A + B exp(-t/tau1) - C ln t (Brujic et al. 2005, eq. 2).
//
// Lifecycle: stateless pure functions, safe from any thread. t is in s from the end of the step strain, the
// ratio is the differential stress over its value at the end of the step. Never throws: too few points,
// non-finite data or a degenerate series give a status and a message instead.
//
// Method: the points are thinned to log-spaced bins (log_binning.hpp) so that each decade weighs the same;
// a grid over tau1 with linear least squares in (A, B, C) gives the start; Levenberg-Marquardt refines
// (A, B, C, ln tau1); standard errors come from the Jacobian at the optimum with the residual variance. When
// the exponential is not resolved (a slow step: B ~ 0 or tau1 undetermined) the two-parameter A - C ln t fit
// is reported instead, with status log_only and a message saying why.
#pragma once

#include <cstddef>
#include <limits>
#include <span>
#include <string>

namespace pressrig::analysis {

inline constexpr double not_available = std::numeric_limits<double>::quiet_NaN();

struct Estimate {
  double value = not_available;
  double standard_error = not_available;
};

enum class RelaxationFitStatus {
  ok,              // four-parameter fit, exponential resolved
  log_only,        // two-parameter A - C ln t fit; B and tau1 are not available
  too_few_points,  // fewer than min_points_log usable points
  degenerate,      // the points do not constrain even A and C (e.g. a single distinct time)
};

std::string to_string(RelaxationFitStatus);

struct RelaxationFitOptions {
  // Points with t < min_time are left out: right after a step of finite duration T the response still
  // follows the ramp, not the step law (whose -C ln t diverges as t -> 0); analyze_run sets it to T.
  double min_time = 0.0;  // s
  int bins_per_decade = 20;
  std::size_t min_points_exponential = 8;  // fewer binned points: only the log fit is tried
  std::size_t min_points_log = 4;
  // The exponential counts as resolved only when B > min_significance * se(B), se(tau1) <
  // max_tau_relative_error * tau1, and it decays inside the hold: the first point is at most
  // max_first_time_over_tau tau1 (the term is still visible there) and the last at least
  // min_last_time_over_tau tau1 (it has died out, so it is not confused with a slow drift of the baseline).
  double min_significance = 3.0;
  double min_exponential_amplitude = 1e-6;  // of Ds(0): below it B is round-off, whatever its standard error
  // A log-only fit whose rms is more than this many times the four-parameter fit's misses a fast mode the
  // hold holds but does not resolve: degenerate, not log_only (a hold cut short; the shipped slow relaxation,
  // whose ramp took the fast mode, gives 1.75, holds of 1-3 s at tau1 = 1.4 s 14-24).
  double max_log_rms_over_exponential_rms = 4.0;
  double max_tau_relative_error = 0.5;
  double max_first_time_over_tau = 3.0;
  double min_last_time_over_tau = 5.0;
  int tau_grid_points = 60;
  // A fit whose ratio scatters about the law by more than this rms (of Ds(0)) resolves nothing: a step at
  // the noise floor of the stress. Status degenerate (the paper's fits scatter by 1e-4).
  double max_residual_rms = 0.1;
};

struct RelaxationFit {
  RelaxationFitStatus status = RelaxationFitStatus::too_few_points;
  bool exponential_resolved = false;
  Estimate A, B, C, tau1;               // tau1 in s; B and tau1 NaN unless exponential_resolved
  double residual_rms = not_available;  // of the ratio over the fitted (binned) points
  std::size_t points = 0;               // binned points fitted
  std::size_t usable_samples = 0;       // input samples with finite values and t > 0
  std::size_t rejected_samples = 0;     // input samples with NaN/inf or t <= 0
  std::size_t early_samples = 0;        // usable samples left out because t < min_time
  double t_first = not_available;       // s, first and last fitted time
  double t_last = not_available;
  // C on each half (split at the middle in ln t) of the part of the hold the log law alone describes: from 5
  // min_time on (analyze_run's step duration), and from 5 tau1 on with the fitted exponential taken out when
  // it is resolved; each when it has 0.4 of a decade's bins (8 at the default 20) or more, and only for a fit
  // that stands. A hold that follows the law has one C, and
  // `message` says when they differ (analysis/log_halves.hpp).
  Estimate early_C, late_C;
  double halves_from = not_available;   // s, where the first half starts
  double halves_split = not_available;  // s, where the first half ends
  // Why the fallback or failure happened; for a fit that stands (ok, log_only), also that its C is an average
  // over halves whose slopes differ. Empty for an ok fit of a hold that follows the law.
  std::string message;
};

// `t` ascending. Spans of unequal length are truncated to the shorter.
RelaxationFit fit_relaxation(std::span<const double> t, std::span<const double> ratio,
                             const RelaxationFitOptions& options = {});

// The model, for plotting and for generating test data.
double relaxation_model(double t, double A, double B, double C, double tau1);

}  // namespace pressrig::analysis
