// One law, one slope: a law y = c - b ln t is fitted again on each half of its window (split at the middle
// in ln t), and the two slopes are compared. The compaction windows' -ln t height and the relaxation holds'
// log law use it alike.
//
// Stateless pure functions, safe from any thread; never throw.
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

#include "analysis/relaxation_fit.hpp"  // Estimate

namespace pressrig::analysis {

// Least squares of y = c - b x: c and b with their standard errors, and the squared residual.
struct FallingLine {
  Estimate intercept, slope;
  double cost = 0.0;
};
FallingLine fit_falling_line(const std::vector<double>& x, const std::vector<double>& y);

// Halves whose slopes differ by more than this factor (or in sign) follow no one law.
inline constexpr double max_slope_ratio_of_halves = 1.25;

struct LogHalves {
  Estimate early, late;                             // b on [lo, middle) and [middle, hi] of x = ln t
  double t_from = 0.0, t_middle = 0.0, t_to = 0.0;  // s: e^lo, e^middle, e^hi
  bool differ = false;  // by more than max_slope_ratio_of_halves, beyond 3 of their combined errors, and
                        // (above_scatter) by more than the noise can make
};

// Nothing when a half has fewer than `min_points_per_half` points (or 3, whichever is more). With
// `above_scatter`, halves whose slopes move y across a half by less than 3 times the rms about the two
// half-lines (the noise) do not differ, whatever their errors say. `log_t` and `y` finite, of one length.
std::optional<LogHalves> compare_log_halves(const std::vector<double>& log_t, const std::vector<double>& y,
                                            std::size_t min_points_per_half, bool above_scatter = false);

}  // namespace pressrig::analysis
