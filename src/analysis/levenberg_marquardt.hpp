// A small Levenberg-Marquardt least-squares solver on Eigen, for the few-parameter fits of the analysis.
//
// Lifecycle: stateless; levenberg_marquardt() runs one minimisation and returns. Pure function, safe to call
// from any thread; the residual callback is called on the caller's thread only. Never throws on bad data: a
// non-finite residual rejects the step, and the result says whether the minimisation converged.
#pragma once

#include <Eigen/Dense>
#include <functional>

namespace pressrig::analysis {

// Fills `residual` (size m) and `jacobian` (m x n, d residual / d parameter) at `parameters` (size n).
using ResidualFunction = std::function<void(const Eigen::VectorXd& parameters, Eigen::VectorXd& residual,
                                            Eigen::MatrixXd& jacobian)>;

struct LmOptions {
  int max_iterations = 200;
  double relative_cost_tolerance = 1e-14;  // stop when an accepted step lowers the cost by less than this
  double relative_step_tolerance = 1e-12;  // ... or moves the parameters by less than this
  double initial_damping = 1e-3;
  double max_damping = 1e12;  // give up raising the damping beyond this: no downhill step exists
};

struct LmResult {
  Eigen::VectorXd parameters;
  Eigen::VectorXd residual;  // at `parameters`
  Eigen::MatrixXd jacobian;  // at `parameters`
  double cost = 0.0;         // sum of squared residuals
  int iterations = 0;
  bool converged = false;
};

LmResult levenberg_marquardt(const ResidualFunction& evaluate, const Eigen::VectorXd& start,
                             const LmOptions& options = {});

// Parameter standard errors sigma * sqrt(diag((J^T J)^-1)), sigma^2 = cost / (m - n): the usual asymptotic
// errors for independent residuals of equal variance. +infinity for a parameter J does not see (a zero
// column) and for every parameter when the columns are (nearly) collinear; NaN when m <= n.
Eigen::VectorXd standard_errors(const Eigen::MatrixXd& jacobian, double cost);

}  // namespace pressrig::analysis
