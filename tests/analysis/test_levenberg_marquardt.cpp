#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "analysis/levenberg_marquardt.hpp"

namespace pressrig::analysis {
namespace {

TEST(LevenbergMarquardt, RecoversExponentialFromFarStart) {
  Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(40, 0.0, 8.0);
  const Eigen::VectorXd y = 2.0 * (-0.5 * x.array()).exp();
  auto evaluate = [&](const Eigen::VectorXd& p, Eigen::VectorXd& r, Eigen::MatrixXd& j) {
    const Eigen::ArrayXd e = (-p(1) * x.array()).exp();
    r = (p(0) * e).matrix() - y;
    j.resize(x.size(), 2);
    j.col(0) = e.matrix();
    j.col(1) = (-p(0) * x.array() * e).matrix();
  };
  Eigen::VectorXd start(2);
  start << 0.5, 3.0;
  const LmResult result = levenberg_marquardt(evaluate, start);
  EXPECT_TRUE(result.converged);
  EXPECT_NEAR(result.parameters(0), 2.0, 1e-8);
  EXPECT_NEAR(result.parameters(1), 0.5, 1e-8);
  EXPECT_LT(result.cost, 1e-16);
}

TEST(LevenbergMarquardt, NonFiniteStartIsReportedNotThrown) {
  auto evaluate = [](const Eigen::VectorXd&, Eigen::VectorXd& r, Eigen::MatrixXd& j) {
    r = Eigen::VectorXd::Constant(3, std::nan(""));
    j = Eigen::MatrixXd::Zero(3, 1);
  };
  const LmResult result = levenberg_marquardt(evaluate, Eigen::VectorXd::Zero(1));
  EXPECT_FALSE(result.converged);
  EXPECT_FALSE(std::isfinite(result.cost));
}

// For a straight line the asymptotic errors are exact: se(slope) = sigma / sqrt(Sxx),
// se(intercept) = sigma * sqrt(1/n + mean^2 / Sxx).
TEST(StandardErrors, MatchClosedFormForStraightLine) {
  std::mt19937 random(7);
  std::normal_distribution<double> noise(0.0, 0.3);
  const int n = 50;
  Eigen::MatrixXd design(n, 2);
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) {
    design(i, 0) = 1.0;
    design(i, 1) = 0.1 * i;
    y(i) = 1.0 + 2.0 * design(i, 1) + noise(random);
  }
  const Eigen::VectorXd fit = design.colPivHouseholderQr().solve(y);
  const double cost = (design * fit - y).squaredNorm();
  const Eigen::VectorXd errors = standard_errors(design, cost);
  const double mean = design.col(1).mean();
  const double sxx = (design.col(1).array() - mean).square().sum();
  const double sigma = std::sqrt(cost / (n - 2));
  EXPECT_NEAR(errors(1), sigma / std::sqrt(sxx), 1e-12);
  EXPECT_NEAR(errors(0), sigma * std::sqrt(1.0 / n + mean * mean / sxx), 1e-12);
}

TEST(StandardErrors, UnconstrainedDirectionIsInfinite) {
  Eigen::MatrixXd design(5, 2);
  design.col(0).setOnes();
  design.col(1).setOnes();  // two identical columns: only their sum is constrained
  const Eigen::VectorXd errors = standard_errors(design, 1.0);
  EXPECT_TRUE(std::isinf(errors(0)));
  EXPECT_TRUE(std::isinf(errors(1)));
}

TEST(StandardErrors, NotAvailableWithoutDegreesOfFreedom) {
  const Eigen::VectorXd errors = standard_errors(Eigen::MatrixXd::Identity(2, 2), 0.0);
  EXPECT_TRUE(std::isnan(errors(0)));
}

}  // namespace
}  // namespace pressrig::analysis
