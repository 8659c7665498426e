// Compaction analysis: cycle-averaged height, its -ln t decay, and the volume fraction of a released packing.
//
// Lifecycle: stateless pure functions, safe from any thread; never throw. Heights come from the strain
// channel: height = sample height * (1 - strain), the strain being the specimen's shortening over its gauge
// length (the initial fill height). Times are in s from the start of the cycle stage.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "analysis/relaxation_fit.hpp"  // Estimate, not_available

namespace pressrig::analysis {

double height_from_strain(double strain, double sample_height);
double cylinder_area(double diameter);
// mass / (density * area * height); NaN when mass, density, area or height is not positive.
double volume_fraction(double mass, double density, double area, double height);

struct WindowAverages {
  std::vector<double> t;      // s since `origin`, centre of each window
  std::vector<double> value;  // mean over the window
  std::vector<std::size_t> count;
};

// Means of `value` over consecutive windows [origin + k w, origin + (k + 1) w), k = 0, 1, ...; one window per
// cycle when w = 1 / frequency, so the oscillation averages out. Windows with no finite sample are dropped;
// the last window is dropped when it is less than half covered by the data (a partial cycle would bias it).
WindowAverages window_averages(std::span<const double> time, std::span<const double> value, double origin,
                               double window);

enum class LogSlopeStatus {
  ok,
  too_few_points,
  aliased,  // a cycle stage sampled too sparsely to average a cycle: not fitted
};

// value(t) = intercept - slope * ln t over t >= window_start: slope > 0 for a value that decays as -ln t.
struct LogSlope {
  LogSlopeStatus status = LogSlopeStatus::too_few_points;
  Estimate slope;                       // unit of value per e-fold of time
  Estimate intercept;                   // value at t = 1 s
  double window_start = not_available;  // s
  double window_end = not_available;    // s
  std::size_t points = 0;
  double residual_rms = not_available;
  // The slope on each half of the window (split at its middle in ln t), when each has 3 points or more: a
  // -ln t law has one slope; the message says when they differ by more than a factor of 1.25.
  Estimate early_slope, late_slope;
  std::string message;
};

// Least squares on the points with t >= window_start (and t > 0); each point weighs the same (for cycle
// averages that is one weight per cycle, which favours the late times where the -ln t law holds).
LogSlope fit_log_slope(std::span<const double> t, std::span<const double> value, double window_start);

}  // namespace pressrig::analysis
