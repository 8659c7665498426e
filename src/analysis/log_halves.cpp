#include "analysis/log_halves.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "analysis/levenberg_marquardt.hpp"

namespace pressrig::analysis {

FallingLine fit_falling_line(const std::vector<double>& x, const std::vector<double>& y) {
  const auto m = static_cast<Eigen::Index>(y.size());
  Eigen::MatrixXd design(m, 2);
  design.col(0).setOnes();
  design.col(1) = -Eigen::Map<const Eigen::VectorXd>(x.data(), m);
  const Eigen::Map<const Eigen::VectorXd> rhs(y.data(), m);
  const Eigen::Vector2d coefficients = design.colPivHouseholderQr().solve(rhs);
  const double cost = (design * coefficients - rhs).squaredNorm();
  const Eigen::VectorXd errors = standard_errors(design, cost);
  return {{coefficients(0), errors(0)}, {coefficients(1), errors(1)}, cost};
}

namespace {

// The falling line on the points with x in [from, to), with how many there were; nothing with fewer than
// `min_points` (or 3).
struct HalfLine {
  FallingLine line;
  std::size_t points = 0;
};
std::optional<HalfLine> line_between(const std::vector<double>& x, const std::vector<double>& y, double from,
                                     double to, std::size_t min_points) {
  std::vector<double> xs, ys;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (x[i] >= from && x[i] < to) {
      xs.push_back(x[i]);
      ys.push_back(y[i]);
    }
  if (xs.size() < std::max<std::size_t>(min_points, 3)) return std::nullopt;
  return HalfLine{fit_falling_line(xs, ys), xs.size()};
}

}  // namespace

std::optional<LogHalves> compare_log_halves(const std::vector<double>& log_t, const std::vector<double>& y,
                                            std::size_t min_points_per_half, bool above_scatter) {
  if (log_t.empty() || log_t.size() != y.size()) return std::nullopt;
  const double lo = *std::min_element(log_t.begin(), log_t.end());
  const double hi = *std::max_element(log_t.begin(), log_t.end());
  const double middle = 0.5 * (lo + hi);
  const auto early = line_between(log_t, y, lo, middle, min_points_per_half);
  const auto late = line_between(log_t, y, middle, std::nextafter(hi, INFINITY), min_points_per_half);
  if (!early || !late) return std::nullopt;
  LogHalves halves{early->line.slope, late->line.slope, std::exp(lo), std::exp(middle), std::exp(hi), false};
  const double a = halves.early.value, b = halves.late.value;
  const bool same_sign = (a > 0.0 && b > 0.0) || (a < 0.0 && b < 0.0);
  if (same_sign && std::max(a / b, b / a) <= max_slope_ratio_of_halves) return halves;
  // Nor is a difference within the halves' own errors one (a flat height's slopes are noise of either sign),
  if (!(std::abs(a - b) > 3.0 * std::hypot(halves.early.standard_error, halves.late.standard_error)))
    return halves;
  // nor one that moves y across a half by less than the scatter about the two half-lines, the noise alone
  // (slopes of 5e-6 against 1e-5 on a hold that does not relax).
  const double scatter =
      std::sqrt((early->line.cost + late->line.cost) / static_cast<double>(early->points + late->points));
  if (above_scatter && !(std::abs(a - b) * 0.5 * (hi - lo) > 3.0 * scatter)) return halves;
  halves.differ = true;
  return halves;
}

}  // namespace pressrig::analysis
