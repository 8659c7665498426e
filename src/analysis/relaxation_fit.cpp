#include "analysis/relaxation_fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>
#include <utility>
#include <vector>

#include "analysis/levenberg_marquardt.hpp"
#include "analysis/log_binning.hpp"
#include "analysis/log_halves.hpp"

namespace pressrig::analysis {
namespace {

struct Series {
  Eigen::VectorXd t, y;
};

struct LinearFit {
  Eigen::VectorXd coefficients;
  double cost = std::numeric_limits<double>::infinity();
  bool valid = false;
};

LinearFit linear_least_squares(const Eigen::MatrixXd& design, const Eigen::VectorXd& y) {
  LinearFit fit;
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(design);
  if (qr.rank() < design.cols()) return fit;
  fit.coefficients = qr.solve(y);
  fit.cost = (design * fit.coefficients - y).squaredNorm();
  fit.valid = fit.coefficients.allFinite() && std::isfinite(fit.cost);
  return fit;
}

// y = A - C ln t: linear; columns (1, -ln t).
Eigen::MatrixXd log_design(const Eigen::VectorXd& t) {
  Eigen::MatrixXd design(t.size(), 2);
  design.col(0).setOnes();
  design.col(1) = -t.array().log();
  return design;
}

Eigen::MatrixXd three_term_design(const Eigen::VectorXd& t, double tau) {
  Eigen::MatrixXd design(t.size(), 3);
  design.col(0).setOnes();
  design.col(1) = (-t.array() / tau).exp();
  design.col(2) = -t.array().log();
  return design;
}

// Parameters (A, B, C, ln tau1): ln tau1 keeps tau1 positive and makes the problem better scaled.
void evaluate_model(const Series& s, const Eigen::VectorXd& p, Eigen::VectorXd& residual,
                    Eigen::MatrixXd& jacobian) {
  const double tau = std::exp(p(3));
  const Eigen::ArrayXd decay = (-s.t.array() / tau).exp();
  const Eigen::ArrayXd log_t = s.t.array().log();
  residual = (p(0) + p(1) * decay - p(2) * log_t).matrix() - s.y;
  jacobian.resize(s.t.size(), 4);
  jacobian.col(0).setOnes();
  jacobian.col(1) = decay.matrix();
  jacobian.col(2) = (-log_t).matrix();
  jacobian.col(3) = (p(1) * decay * s.t.array() / tau).matrix();
}

double rms(double cost, Eigen::Index n) {
  return std::sqrt(cost / static_cast<double>(n));
}

// A fit that resolves nothing: no estimate stands, and `why` says what failed.
void mark_degenerate(RelaxationFit& fit, std::string why) {
  fit.status = RelaxationFitStatus::degenerate;
  fit.exponential_resolved = false;
  fit.A = fit.B = fit.C = fit.tau1 = fit.early_C = fit.late_C = Estimate{};
  fit.halves_from = fit.halves_split = not_available;
  fit.message = std::move(why);
}

void fit_log_only(const Series& s, RelaxationFit& fit, const std::string& why) {
  const Eigen::MatrixXd design = log_design(s.t);
  const LinearFit linear = linear_least_squares(design, s.y);
  if (!linear.valid) {
    mark_degenerate(fit, "the points do not constrain A - C ln t (fewer than two distinct times)");
    return;
  }
  const Eigen::VectorXd errors = standard_errors(design, linear.cost);
  fit.status = RelaxationFitStatus::log_only;
  fit.exponential_resolved = false;
  fit.A = {linear.coefficients(0), errors(0)};
  fit.C = {linear.coefficients(1), errors(1)};
  fit.B = {};
  fit.tau1 = {};
  fit.residual_rms = rms(linear.cost, s.t.size());
  fit.message = why + "; fitted A - C ln t instead";
}

// Start for LM: the tau1 on a log grid over the data's time range whose linear (A, B, C) fit is best.
bool grid_start(const Series& s, int grid_points, Eigen::VectorXd& start) {
  const double lo = std::log(s.t.minCoeff());
  const double hi = std::log(s.t.maxCoeff());
  double best_cost = std::numeric_limits<double>::infinity();
  const int n = std::max(grid_points, 2);
  for (int i = 0; i < n; ++i) {
    const double tau = std::exp(lo + (hi - lo) * i / (n - 1));
    const LinearFit linear = linear_least_squares(three_term_design(s.t, tau), s.y);
    if (linear.valid && linear.cost < best_cost) {
      best_cost = linear.cost;
      start.resize(4);
      start << linear.coefficients(0), linear.coefficients(1), linear.coefficients(2), std::log(tau);
    }
  }
  return std::isfinite(best_cost);
}

std::string number(double value) {
  std::ostringstream text;
  text.precision(3);
  text << value;
  return text.str();
}

// The points of `s` with t in [from, to].
Series points_between(const Series& s, double from, double to) {
  std::vector<Eigen::Index> kept;
  for (Eigen::Index i = 0; i < s.t.size(); ++i)
    if (s.t(i) >= from && s.t(i) <= to) kept.push_back(i);
  Series part;
  part.t.resize(static_cast<Eigen::Index>(kept.size()));
  part.y.resize(static_cast<Eigen::Index>(kept.size()));
  for (std::size_t k = 0; k < kept.size(); ++k) {
    part.t(static_cast<Eigen::Index>(k)) = s.t(kept[k]);
    part.y(static_cast<Eigen::Index>(k)) = s.y(kept[k]);
  }
  return part;
}

// One law has one slope: C on each half (in ln t) of the part of the hold from `from` on, with the fitted
// exponential B exp(-t/tau1) taken out (B = 0 for none; at 5 tau1 its tail still slopes by more than C). A
// day-long hold on the simulated specimen steepens from C = 2.05e-3 in its first decades to 3.65e-3 in its
// last (the stress before the step still relaxing), and its fit said "ok" with a C 25 % above the first
// decades' and a standard error thirty times smaller than that. Returns "C = a from t = .. to .. s, b from
// there to .. s" when the halves differ, else "".
std::string judge_log_slope(const Series& s, double from, double B, double tau, int bins_per_decade,
                            RelaxationFit& fit) {
  std::vector<double> log_t, y;
  for (Eigen::Index i = 0; i < s.t.size(); ++i)
    if (s.t(i) >= from) {
      log_t.push_back(std::log(s.t(i)));
      y.push_back(s.y(i) - (B != 0.0 ? B * std::exp(-s.t(i) / tau) : 0.0));
    }
  // 0.4 of a decade a half, 8 points at the default 20 a decade, and never fewer: with 3, the halves' errors
  // rest on one degree of freedom, and a pure log law differed in 2 % of noise seeds.
  const auto min_points_per_half =
      static_cast<std::size_t>(std::max(8.0, std::ceil(0.4 * static_cast<double>(bins_per_decade))));
  const auto halves = compare_log_halves(log_t, y, min_points_per_half, true);
  if (!halves) return "";
  fit.early_C = halves->early;
  fit.late_C = halves->late;
  fit.halves_from = halves->t_from;
  fit.halves_split = halves->t_middle;
  if (!halves->differ) return "";
  return "C = " + number(halves->early.value) + " from t = " + number(halves->t_from) + " to " +
         number(halves->t_middle) + " s, " + number(halves->late.value) + " from there to " +
         number(halves->t_to) + " s";
}

std::string slope_changes(const std::string& halves) {
  return "the log law's slope changes across the hold (" + halves + "): the fitted C averages over them";
}

// The four-parameter law on `s` by Levenberg-Marquardt from the grid's best start; nothing without a start.
std::optional<LmResult> fit_four_parameters(const Series& s, int grid_points) {
  Eigen::VectorXd start;
  if (!grid_start(s, grid_points, start)) return std::nullopt;
  return levenberg_marquardt(
      [&s](const Eigen::VectorXd& p, Eigen::VectorXd& r, Eigen::MatrixXd& j) { evaluate_model(s, p, r, j); },
      start);
}

// Whether the exponential of a fit (tau1 = tau +- tau_error) is as long as the hold rather than a mode: the
// law fitted on the hold's first half resolves a tau1 of its own, inside that half's times, well below
// the whole's and beyond their errors. A fast mode the hold cut short keeps its tau1, or resolves nothing
// in a first half shorter than itself (a 2 s hold at tau1 = 1.4 s: 0.17 s, before the first point; a 3 s
// hold 0.20 s, at it).
bool tau_follows_the_hold(const Series& s, double tau, double tau_error, const RelaxationFitOptions& options,
                          double& half_tau) {
  const double t_first = s.t.minCoeff(), half_end = 0.5 * s.t.maxCoeff();
  const Series half = points_between(s, t_first, half_end);
  if (static_cast<std::size_t>(half.t.size()) < options.min_points_exponential) return false;
  const auto lm = fit_four_parameters(half, options.tau_grid_points);
  if (!lm || !lm->converged || !std::isfinite(lm->cost)) return false;
  half_tau = std::exp(lm->parameters(3));
  const double half_tau_error = half_tau * standard_errors(lm->jacobian, lm->cost)(3);
  // Well inside the half's times: a first half shorter than the mode put its "tau1" at its first point.
  return half_tau >= 2.0 * t_first && half_tau <= 0.5 * half_end &&
         half_tau_error < options.max_tau_relative_error * half_tau && half_tau < 0.7 * tau &&
         tau - half_tau > 3.0 * std::hypot(tau_error, half_tau_error);
}

}  // namespace

std::string to_string(RelaxationFitStatus status) {
  switch (status) {
    case RelaxationFitStatus::ok: return "ok";
    case RelaxationFitStatus::log_only: return "log_only";
    case RelaxationFitStatus::too_few_points: return "too_few_points";
    case RelaxationFitStatus::degenerate: return "degenerate";
  }
  return "unknown";
}

double relaxation_model(double t, double A, double B, double C, double tau1) {
  return A + B * std::exp(-t / tau1) - C * std::log(t);
}

namespace {

RelaxationFit fit_law(std::span<const double> t, std::span<const double> ratio,
                      const RelaxationFitOptions& options) {
  RelaxationFit fit;
  const std::size_t n_input = std::min(t.size(), ratio.size());
  std::size_t first_kept = 0;  // t is ascending: the early points are a prefix
  for (std::size_t i = 0; i < n_input; ++i) {
    const bool usable = t[i] > 0.0 && std::isfinite(t[i]) && std::isfinite(ratio[i]);
    (usable ? fit.usable_samples : fit.rejected_samples) += 1;
    if (t[i] < options.min_time) {
      first_kept = i + 1;
      if (usable) ++fit.early_samples;
    }
  }
  const std::size_t kept = n_input - first_kept;
  const BinnedSeries binned =
      log_bin(t.subspan(first_kept, kept), ratio.subspan(first_kept, kept), options.bins_per_decade);
  fit.points = binned.t.size();
  if (fit.points < options.min_points_log || fit.points < 3) {
    fit.status = RelaxationFitStatus::too_few_points;
    std::ostringstream text;
    text << "only " << fit.points << " log-spaced point(s) from " << fit.usable_samples
         << " usable sample(s) (" << fit.rejected_samples << " rejected: NaN or t <= 0; " << fit.early_samples
         << " before t = " << number(options.min_time) << " s); need at least "
         << std::max<std::size_t>(options.min_points_log, 3);
    fit.message = text.str();
    return fit;
  }
  Series s;
  s.t = Eigen::Map<const Eigen::VectorXd>(binned.t.data(), static_cast<Eigen::Index>(binned.t.size()));
  s.y =
      Eigen::Map<const Eigen::VectorXd>(binned.value.data(), static_cast<Eigen::Index>(binned.value.size()));
  fit.t_first = s.t.minCoeff();
  fit.t_last = s.t.maxCoeff();
  // Where the one-slope check starts: 5 min_time (analyze_run's step duration) after the step, since the log
  // law's slope after a ramp of duration T is still the ramp's near T (a pure log law after the slow
  // step's 21.7 s ramp gives halves 1.16 apart from 22 s on).
  const double log_law_from = std::max(fit.t_first, 5.0 * options.min_time);

  if (fit.points < options.min_points_exponential) {
    fit_log_only(s, fit, "too few points (" + std::to_string(fit.points) + ") for the four-parameter fit");
    return fit;
  }
  const auto four = fit_four_parameters(s, options.tau_grid_points);
  if (!four) {
    fit_log_only(s, fit, "no start for the exponential term (the time range is too narrow)");
    return fit;
  }
  const LmResult& lm = *four;
  const Eigen::VectorXd errors = standard_errors(lm.jacobian, lm.cost);
  const double B = lm.parameters(1);
  const double tau = std::exp(lm.parameters(3));
  const double tau_error = tau * errors(3);  // delta method from ln tau1

  std::string why;
  if (!lm.converged || !std::isfinite(lm.cost)) {
    why = "the four-parameter fit did not converge";
  } else if (B < -options.min_significance * errors(1)) {  // a rise, not a relaxation: the law does not fit
    why = "exponential term rejected: B = " + number(B) + " +- " + number(errors(1)) +
          " is negative, beyond " + number(options.min_significance) +
          " standard errors (the data rise where the law's exponential decays)";
  } else if (!(B > options.min_significance * errors(1))) {
    why = "exponential term not resolved: B = " + number(B) + " +- " + number(errors(1)) + " is within " +
          number(options.min_significance) + " standard errors of 0";
  } else if (!(B > options.min_exponential_amplitude)) {
    // a flat hold read without noise (a coarse load cell) fits exactly, every standard error 0
    why = "exponential term not resolved: B = " + number(B) + " is below " +
          number(options.min_exponential_amplitude) + " of Ds(0)";
  } else if (!(fit.t_first <= options.max_first_time_over_tau * tau &&
               fit.t_last >= options.min_last_time_over_tau * tau)) {
    why = "exponential term not resolved: tau1 = " + number(tau) +
          " s does not decay inside the fitted range " + number(fit.t_first) + " .. " + number(fit.t_last) +
          " s (need t_first <= " + number(options.max_first_time_over_tau) +
          " tau1 and t_last >= " + number(options.min_last_time_over_tau) + " tau1)";
  } else if (!(tau_error < options.max_tau_relative_error * tau)) {
    why = "exponential term not resolved: tau1 = " + number(tau) + " +- " + number(tau_error) +
          " s is undetermined";
  }
  if (!why.empty()) {
    fit_log_only(s, fit, why);
    // A log law that misses what the exponential catches is no description of a hold either: a hold cut
    // before its fast mode died out (3 s against tau1 = 1.4 s) fitted it as C = 0.027 +- 0.0007, twelve
    // times the whole hold's. Where the ramp took the fast mode (relaxation-slow), the two scatter alike.
    const double exponential_rms = rms(lm.cost, s.t.size());
    // (Below the smallest exponential amplitude that counts, both describe the data: a flat hold.)
    if (fit.status == RelaxationFitStatus::log_only && lm.converged && std::isfinite(lm.cost) &&
        fit.residual_rms > options.min_exponential_amplitude &&
        fit.residual_rms > options.max_log_rms_over_exponential_rms * exponential_rms) {
      // (the advice only where the hold ended too soon for a decaying fast mode)
      bool cut_short = B > 0.0 && fit.t_last < options.min_last_time_over_tau * tau;
      // A fast mode keeps its tau1 in the hold's first half. An exponential that fits a log law's changing
      // slope is as long as the hold, whatever the hold: a slow step held 24 h gave tau1 = 2.35e4 s, held
      // 40 h 3.07e4 s, and the advice to hold 5 tau1 chased itself.
      std::string follows;
      double half_tau = not_available;
      if (cut_short && tau_follows_the_hold(s, tau, tau_error, options, half_tau)) {
        cut_short = false;
        const std::string slope = judge_log_slope(s, log_law_from, 0.0, tau, options.bins_per_decade, fit);
        follows = "; tau1 follows the hold's length (" + number(half_tau) +
                  " s over its first half), so a longer hold does not resolve it: the exponential fits a log "
                  "law whose slope changes across the hold" +
                  (slope.empty() ? std::string() : " (" + slope + ")");
      }
      mark_degenerate(
          fit,
          "no relaxation law resolved: " + why + ", and the log law alone scatters " +
              number(fit.residual_rms / exponential_rms) + " times more than with the exponential (rms " +
              number(fit.residual_rms) + " against " + number(exponential_rms) + ")" +
              (cut_short ? "; a hold of 5 tau1 or more (tau1 about " + number(tau) + " s) resolves it" : "") +
              follows);
    } else if (fit.status == RelaxationFitStatus::log_only) {
      const std::string slope = judge_log_slope(s, log_law_from, 0.0, tau, options.bins_per_decade, fit);
      if (!slope.empty()) fit.message += "; " + slope_changes(slope);
    }
    return fit;
  }
  fit.status = RelaxationFitStatus::ok;
  fit.exponential_resolved = true;
  fit.A = {lm.parameters(0), errors(0)};
  fit.B = {B, errors(1)};
  fit.C = {lm.parameters(2), errors(2)};
  fit.tau1 = {tau, tau_error};
  fit.residual_rms = rms(lm.cost, s.t.size());
  // From 5 tau1, where the exponential left is small enough to take out, and 5 step durations.
  const std::string slope = judge_log_slope(s, std::max(log_law_from, options.min_last_time_over_tau * tau),
                                            B, tau, options.bins_per_decade, fit);
  if (!slope.empty()) fit.message = slope_changes(slope);
  return fit;
}

}  // namespace

RelaxationFit fit_relaxation(std::span<const double> t, std::span<const double> ratio,
                             const RelaxationFitOptions& options) {
  RelaxationFit fit = fit_law(t, ratio, options);
  const bool fitted = fit.status == RelaxationFitStatus::ok || fit.status == RelaxationFitStatus::log_only;
  if (fitted && fit.residual_rms > options.max_residual_rms) {
    // A step at the load cell's noise floor, or a hold the law does not describe: A, B and C would say
    // nothing.
    mark_degenerate(
        fit, "no relaxation resolved: the ratio scatters about the law by rms " + number(fit.residual_rms) +
                 " of Ds(0), more than " + number(options.max_residual_rms) +
                 ": the law does not describe these data (a step at the noise floor of the stress, or "
                 "a hold that is not a relaxation)");
  }
  return fit;
}

}  // namespace pressrig::analysis
