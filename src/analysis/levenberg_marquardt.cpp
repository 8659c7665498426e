#include "analysis/levenberg_marquardt.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace pressrig::analysis {
namespace {

bool all_finite(const Eigen::VectorXd& v) {
  return v.allFinite();
}

}  // namespace

LmResult levenberg_marquardt(const ResidualFunction& evaluate, const Eigen::VectorXd& start,
                             const LmOptions& options) {
  LmResult result;
  result.parameters = start;
  evaluate(result.parameters, result.residual, result.jacobian);
  if (!all_finite(result.residual) || !result.jacobian.allFinite()) {
    result.cost = std::numeric_limits<double>::infinity();
    return result;
  }
  result.cost = result.residual.squaredNorm();

  double damping = options.initial_damping;
  Eigen::VectorXd trial_residual;
  Eigen::MatrixXd trial_jacobian;
  for (result.iterations = 0; result.iterations < options.max_iterations; ++result.iterations) {
    const Eigen::MatrixXd normal = result.jacobian.transpose() * result.jacobian;
    const Eigen::VectorXd gradient = result.jacobian.transpose() * result.residual;
    if (gradient.norm() <= std::numeric_limits<double>::min()) {
      result.converged = true;  // exactly at a stationary point (e.g. a perfect fit)
      return result;
    }
    bool accepted = false;
    while (!accepted && damping <= options.max_damping) {
      // Marquardt's scaling: damp each parameter by its own curvature, so the step is unit-independent.
      Eigen::MatrixXd damped = normal;
      for (Eigen::Index i = 0; i < damped.rows(); ++i) {
        damped(i, i) += damping * std::max(normal(i, i), 1e-300);
      }
      const Eigen::VectorXd step = damped.ldlt().solve(-gradient);
      if (!all_finite(step)) {
        damping *= 10.0;
        continue;
      }
      const Eigen::VectorXd trial = result.parameters + step;
      evaluate(trial, trial_residual, trial_jacobian);
      const double trial_cost = trial_residual.squaredNorm();
      if (all_finite(trial_residual) && trial_jacobian.allFinite() && trial_cost < result.cost) {
        const double cost_drop = (result.cost - trial_cost) / std::max(result.cost, 1e-300);
        const double step_size = step.norm() / (result.parameters.norm() + 1e-300);
        result.parameters = trial;
        result.residual = trial_residual;
        result.jacobian = trial_jacobian;
        result.cost = trial_cost;
        damping = std::max(damping / 10.0, 1e-12);
        accepted = true;
        if (cost_drop < options.relative_cost_tolerance || step_size < options.relative_step_tolerance) {
          result.converged = true;
          return result;
        }
      } else {
        damping *= 10.0;
      }
    }
    if (!accepted) {
      // No downhill step at any damping: a (numerical) minimum.
      result.converged = true;
      return result;
    }
  }
  return result;
}

Eigen::VectorXd standard_errors(const Eigen::MatrixXd& jacobian, double cost) {
  const Eigen::Index m = jacobian.rows();
  const Eigen::Index n = jacobian.cols();
  Eigen::VectorXd errors = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::quiet_NaN());
  if (m <= n || !jacobian.allFinite() || !std::isfinite(cost)) return errors;
  const double variance = cost / static_cast<double>(m - n);

  // A zero column is a parameter the data do not see at all; the rest are solved without it.
  std::vector<Eigen::Index> seen;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (jacobian.col(i).norm() > 0.0) {
      seen.push_back(i);
    } else {
      errors(i) = std::numeric_limits<double>::infinity();
    }
  }
  if (seen.empty()) return errors;
  // Columns scaled to unit norm, so the conditioning test below is independent of the parameters' units.
  const auto k = static_cast<Eigen::Index>(seen.size());
  Eigen::MatrixXd scaled(m, k);
  Eigen::VectorXd scale(k);
  for (Eigen::Index c = 0; c < k; ++c) {
    scale(c) = jacobian.col(seen[c]).norm();
    scaled.col(c) = jacobian.col(seen[c]) / scale(c);
  }
  // LDLT of the normal matrix rather than an SVD of J: Eigen's QR/SVD paths trip a GCC 12 false-positive
  // -Wmaybe-uninitialized, and with unit columns the normal matrix is well enough conditioned for 2-4
  // parameters. A pivot below 1e-12 of the largest means (near-)collinear columns: none of them is
  // determined.
  const Eigen::MatrixXd normal = scaled.transpose() * scaled;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(normal);
  const Eigen::VectorXd pivots = ldlt.vectorD();
  if (ldlt.info() != Eigen::Success || !(pivots.minCoeff() > 1e-12 * pivots.maxCoeff())) {
    for (Eigen::Index i : seen) errors(i) = std::numeric_limits<double>::infinity();
    return errors;
  }
  const Eigen::MatrixXd inverse = ldlt.solve(Eigen::MatrixXd::Identity(k, k));
  for (Eigen::Index c = 0; c < k; ++c) {
    errors(seen[c]) = std::sqrt(variance * inverse(c, c)) / scale(c);
  }
  return errors;
}

}  // namespace pressrig::analysis
