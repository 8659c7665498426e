#include "analysis/sliding_correlation.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <utility>

#include "analysis/levenberg_marquardt.hpp"

namespace pressrig::analysis {

namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

// A contact named by its two grain ids, the smaller first: a run that sorts its grains by cell may record a
// pair as (i, j) in one snapshot and (j, i) in the next. A wall contact keeps (grain, -(wall + 1)).
using ContactKey = std::pair<std::int64_t, std::int64_t>;

ContactKey key_of(std::int64_t i, std::int64_t j) {
  return j >= 0 && j < i ? ContactKey{j, i} : ContactKey{i, j};
}

struct Snapshot {
  std::uint64_t step = 0;
  double time = 0.0;
  std::vector<std::pair<ContactKey, std::int8_t>> states;  // sorted by key; +1 sliding, -1 sticking
};

std::vector<Snapshot> split_by_step(const ContactColumns& c) {
  const std::size_t rows = c.step.size();
  if (c.time.size() != rows || c.i.size() != rows || c.j.size() != rows || c.sliding.size() != rows)
    return {};
  std::vector<Snapshot> snapshots;
  for (std::size_t row = 0; row < rows; ++row) {
    if (snapshots.empty() || c.step[row] != snapshots.back().step) {
      if (!snapshots.empty() && c.step[row] < snapshots.back().step) return {};
      snapshots.push_back({c.step[row], c.time[row], {}});
    }
    snapshots.back().states.push_back(
        {key_of(c.i[row], c.j[row]), c.sliding[row] ? std::int8_t{1} : std::int8_t{-1}});
  }
  for (Snapshot& s : snapshots)
    std::sort(s.states.begin(), s.states.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
  return snapshots;
}

// Leaves out every contact whose key occurs more than once in its snapshot; returns how many were.
std::size_t drop_ambiguous(Snapshot& snapshot) {
  auto& states = snapshot.states;
  const std::size_t before = states.size();
  std::size_t kept = 0;
  for (std::size_t k = 0; k < states.size();) {
    std::size_t end = k + 1;
    while (end < states.size() && states[end].first == states[k].first) ++end;
    if (end == k + 1) states[kept++] = states[k];
    k = end;
  }
  states.resize(kept);
  return before - kept;
}

CorrelationPoint correlate(const Snapshot& at_wait, const Snapshot& later) {
  double products = 0.0, sum_wait = 0.0, sum_later = 0.0;
  std::size_t both = 0, sliding_then = 0, sliding_still = 0, sliding_later = 0;
  auto a = at_wait.states.begin(), b = later.states.begin();
  while (a != at_wait.states.end() && b != later.states.end()) {
    if (a->first < b->first) {
      ++a;
    } else if (b->first < a->first) {
      ++b;
    } else {
      products += a->second * b->second;
      sum_wait += a->second;
      sum_later += b->second;
      sliding_then += a->second > 0;
      sliding_still += a->second > 0 && b->second > 0;
      sliding_later += b->second > 0;
      ++both;
      ++a;
      ++b;
    }
  }
  CorrelationPoint point;
  point.lag = later.time - at_wait.time;
  point.contacts = both;
  if (both == 0) {
    point.plain = point.normalized = point.persistence = point.sliding_fraction = nan;
    return point;
  }
  const double n = static_cast<double>(both);
  point.persistence =
      sliding_then ? static_cast<double>(sliding_still) / static_cast<double>(sliding_then) : nan;
  point.sliding_fraction = static_cast<double>(sliding_later) / n;
  point.plain = products / n;
  const double mean_wait = sum_wait / n, mean_later = sum_later / n;
  // a +-1 variable's variance is 1 - mean^2: zero when every matched contact slides, or none does
  const double variance = (1.0 - mean_wait * mean_wait) * (1.0 - mean_later * mean_later);
  point.normalized = variance > 0.0 ? (point.plain - mean_wait * mean_later) / std::sqrt(variance) : nan;
  return point;
}

}  // namespace

std::vector<SlidingCorrelation> sliding_correlations(const ContactColumns& contacts, double perturbation_time,
                                                     std::size_t min_sliding) {
  std::vector<Snapshot> snapshots = split_by_step(contacts);
  std::vector<std::size_t> ambiguous;
  for (Snapshot& snapshot : snapshots) ambiguous.push_back(drop_ambiguous(snapshot));
  std::vector<SlidingCorrelation> out;
  for (std::size_t w = 0; w + 1 < snapshots.size(); ++w) {
    const Snapshot& wait = snapshots[w];
    SlidingCorrelation c;
    c.waiting_time = wait.time - perturbation_time;
    c.step = wait.step;
    c.contacts = wait.states.size();
    c.ambiguous = ambiguous[w];
    for (const auto& state : wait.states) c.sliding += state.second > 0;
    c.sliding_fraction = c.contacts ? static_cast<double>(c.sliding) / static_cast<double>(c.contacts) : nan;
    if (c.sliding < min_sliding) {
      c.fit.message = too_few_sliding_message(c.sliding);
      out.push_back(std::move(c));
      continue;
    }
    std::vector<double> lags, values;
    for (std::size_t later = w; later < snapshots.size(); ++later) {
      c.points.push_back(correlate(wait, snapshots[later]));
      lags.push_back(c.points.back().lag);
      values.push_back(c.points.back().normalized);
    }
    c.fit = c.sliding >= min_sliding_contacts_to_fit
                ? fit_stretched_exponential(lags, values)
                : StretchedExponentialFit{.message = too_few_sliding_message(c.sliding)};
    out.push_back(std::move(c));
  }
  return out;
}

std::string too_few_sliding_message(std::size_t sliding) {
  const std::string count = sliding == 0   ? "no contact slides"
                            : sliding == 1 ? "only 1 contact slides"
                                           : "only " + std::to_string(sliding) + " contacts slide";
  return count + " at t_w, too few to fit (at least " + std::to_string(min_sliding_contacts_to_fit) + ")";
}

StretchedExponentialFit fit_stretched_exponential(std::span<const double> lag, std::span<const double> c) {
  StretchedExponentialFit fit;
  std::vector<double> t, y;
  for (std::size_t k = 0; k < lag.size() && k < c.size(); ++k)
    if (lag[k] > 0.0 && std::isfinite(lag[k]) && std::isfinite(c[k])) {
      t.push_back(lag[k]);
      y.push_back(c[k]);
    }
  fit.points = t.size();
  if (t.size() < 3) {
    fit.message = "fewer than 3 later snapshots where the correlation is defined (some contacts must slide)";
    return fit;
  }
  // Start from beta = 1 and the time at which c first falls below 1/e (interpolated linearly, from c = 1 at
  // t = 0 when the first point is below it already), or, when it never does, from the exponential through the
  // last point.
  double tau = 0.0;
  for (std::size_t k = 0; k < t.size() && tau == 0.0; ++k)
    if (y[k] < std::exp(-1.0)) {
      const double t0 = k ? t[k - 1] : 0.0, y0 = k ? y[k - 1] : 1.0;
      const double share = (y0 - std::exp(-1.0)) / (y0 - y[k]);
      tau = t0 + share * (t[k] - t0);
    }
  if (tau == 0.0) {
    if (!(y.back() > 0.0 && y.back() < 1.0)) {
      fit.message = "the correlation does not decay over the lags recorded";
      return fit;
    }
    tau = t.back() / -std::log(y.back());
  }
  const auto evaluate = [&](const Eigen::VectorXd& p, Eigen::VectorXd& residual, Eigen::MatrixXd& jacobian) {
    const double log_tau = p[0], beta = p[1];
    residual.resize(static_cast<Eigen::Index>(t.size()));
    jacobian.resize(static_cast<Eigen::Index>(t.size()), 2);
    for (std::size_t k = 0; k < t.size(); ++k) {
      const auto row = static_cast<Eigen::Index>(k);
      const double log_ratio = std::log(t[k]) - log_tau;
      const double x = std::exp(beta * log_ratio);  // (t / tau)^beta
      const double model = std::exp(-x);
      residual[row] = model - y[k];
      jacobian(row, 0) = model * x * beta;        // d model / d ln tau
      jacobian(row, 1) = -model * x * log_ratio;  // d model / d beta
    }
  };
  const LmResult result = levenberg_marquardt(evaluate, Eigen::Vector2d(std::log(tau), 1.0));
  const double beta = result.parameters[1];
  if (!result.converged || !std::isfinite(result.parameters[0]) || !(beta > 0.0 && beta < 10.0)) {
    fit.message = "no stretched exponential fits these points (the minimisation did not converge)";
    return fit;
  }
  const double fitted_tau = std::exp(result.parameters[0]);
  // Resolved only if the fitted curve is still above 1 % at the first lag, and not so stretched that it is a
  // plateau (beta below 0.2 spreads its decay over decades of t).
  if (std::exp(-std::pow(t.front() / fitted_tau, beta)) < 0.01 || beta < 0.2) {
    char text[200];
    std::snprintf(
        text, sizeof text,
        "not resolved: the best fit (tau_f %.3g s, beta %.3g) has decayed by the first lag (%.3g s), or "
        "flattens to a plateau; record contacts more often",
        fitted_tau, beta, t.front());
    fit.message = text;
    return fit;
  }
  const Eigen::VectorXd errors = standard_errors(result.jacobian, result.cost);
  fit.fitted = true;
  fit.tau = fitted_tau;
  fit.tau_error = fit.tau * errors[0];  // from the error of ln tau
  fit.beta = beta;
  fit.beta_error = errors[1];
  fit.rms_residual = std::sqrt(result.cost / static_cast<double>(t.size()));
  fit.beyond_lags = fit.tau > t.back();
  return fit;
}

}  // namespace pressrig::analysis
