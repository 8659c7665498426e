#include "analysis/compaction.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "analysis/log_halves.hpp"

namespace pressrig::analysis {

double height_from_strain(double strain, double sample_height) {
  return sample_height * (1.0 - strain);
}

double cylinder_area(double diameter) {
  return std::numbers::pi * diameter * diameter / 4.0;
}

double volume_fraction(double mass, double density, double area, double height) {
  if (!(mass > 0.0) || !(density > 0.0) || !(area > 0.0) || !(height > 0.0)) return not_available;
  return mass / (density * area * height);
}

WindowAverages window_averages(std::span<const double> time, std::span<const double> value, double origin,
                               double window) {
  WindowAverages out;
  if (!(window > 0.0) || !std::isfinite(origin)) return out;
  const std::size_t n = std::min(time.size(), value.size());
  double t_last = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    if (std::isfinite(time[i])) t_last = std::max(t_last, time[i]);
  }
  long current = -1;
  double sum = 0.0;
  std::size_t count = 0;
  auto close = [&] {
    if (count == 0) return;
    const double window_end = origin + (static_cast<double>(current) + 1.0) * window;
    if (window_end - t_last > 0.5 * window) return;  // less than half covered: a partial last cycle
    out.t.push_back((static_cast<double>(current) + 0.5) * window);
    out.value.push_back(sum / static_cast<double>(count));
    out.count.push_back(count);
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(time[i]) || !std::isfinite(value[i]) || time[i] < origin) continue;
    const long k = static_cast<long>(std::floor((time[i] - origin) / window));
    if (k != current) {
      close();
      current = k;
      sum = 0.0;
      count = 0;
    }
    sum += value[i];
    ++count;
  }
  close();
  return out;
}

namespace {

// A window's one slope stands for a -ln t law only if the slope does not change across it: on the simulated
// ladder's higher rungs it doubles inside the window (still rising at the stage's end), which the fit alone
// reported as "ok".
void judge_constancy(const std::vector<double>& log_t, const std::vector<double>& y, LogSlope& fit) {
  const auto halves = compare_log_halves(log_t, y, 3);
  if (!halves) return;
  fit.early_slope = halves->early;
  fit.late_slope = halves->late;
  if (!halves->differ) return;
  char text[300];
  std::snprintf(text, sizeof text,
                "the slope changes across the window: b = %.3g from t = %.4g to %.4g s, %.3g from there to "
                "%.4g s; the height does not follow one logarithm there",
                halves->early.value, halves->t_from, halves->t_middle, halves->late.value, halves->t_to);
  fit.message = text;
}

}  // namespace

LogSlope fit_log_slope(std::span<const double> t, std::span<const double> value, double window_start) {
  LogSlope fit;
  fit.window_start = window_start;
  std::vector<double> log_t, y;
  const std::size_t n = std::min(t.size(), value.size());
  double window_end = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    if (!(t[i] > 0.0) || !(t[i] >= window_start) || !std::isfinite(t[i]) || !std::isfinite(value[i]))
      continue;
    log_t.push_back(std::log(t[i]));
    y.push_back(value[i]);
    window_end = std::max(window_end, t[i]);
  }
  fit.points = y.size();
  const bool distinct_times = !log_t.empty() && *std::max_element(log_t.begin(), log_t.end()) >
                                                    *std::min_element(log_t.begin(), log_t.end());
  if (fit.points < 3 || !distinct_times) {
    fit.message =
        "only " + std::to_string(fit.points) + " point(s) with distinct times in the window; need 3";
    return fit;
  }
  fit.window_end = window_end;
  const FallingLine line = fit_falling_line(log_t, y);
  fit.status = LogSlopeStatus::ok;
  fit.intercept = line.intercept;
  fit.slope = line.slope;
  fit.residual_rms = std::sqrt(line.cost / static_cast<double>(y.size()));
  judge_constancy(log_t, y, fit);
  return fit;
}

}  // namespace pressrig::analysis
