#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "analysis/compaction.hpp"

namespace pressrig::analysis {
namespace {

constexpr double pi = std::numbers::pi;

// Height = h0 - b ln t plus a 1 Hz oscillation 20x larger than b, sampled at 100 Hz for 600 cycles.
struct CompactionData {
  std::vector<double> time, height;
};
CompactionData compaction_data(double origin, double h0, double b, double oscillation, double noise) {
  std::mt19937 random(11);
  std::normal_distribution<double> gauss(0.0, noise);
  CompactionData d;
  for (int i = 0; i < 60000; ++i) {
    const double t = 0.005 + 0.01 * i;
    d.time.push_back(origin + t);
    d.height.push_back(h0 - b * std::log(t) + oscillation * std::sin(2 * pi * t) + gauss(random));
  }
  return d;
}

TEST(WindowAverages, OneMeanPerCycleRemovesTheOscillation) {
  const CompactionData d = compaction_data(1000.0, 0.07, 0.0, 1e-4, 0.0);
  const WindowAverages averages = window_averages(d.time, d.height, 1000.0, 1.0);
  ASSERT_EQ(averages.t.size(), 600u);
  EXPECT_DOUBLE_EQ(averages.t.front(), 0.5);
  for (std::size_t k = 0; k < averages.value.size(); ++k) {
    EXPECT_NEAR(averages.value[k], 0.07, 1e-15);
    EXPECT_EQ(averages.count[k], 100u);
  }
}

TEST(WindowAverages, DropsAPartialLastCycle) {
  CompactionData d = compaction_data(0.0, 0.07, 0.0, 1e-4, 0.0);
  d.time.resize(59920);  // 599.2 cycles: the last 0.2 of a cycle is too little to average
  d.height.resize(59920);
  EXPECT_EQ(window_averages(d.time, d.height, 0.0, 1.0).t.size(), 599u);
  EXPECT_TRUE(window_averages(d.time, d.height, 0.0, 0.0).t.empty());
}

TEST(LogSlope, RecoversSlopeOfCycleAveragedHeight) {
  const double b = 5e-6;  // m per e-fold
  const CompactionData d = compaction_data(250.0, 0.0762, b, 1e-4, 2e-6);
  const WindowAverages averages = window_averages(d.time, d.height, 250.0, 1.0);
  const LogSlope fit = fit_log_slope(averages.t, averages.value, 60.0);  // t >= 10% of the stage
  ASSERT_EQ(fit.status, LogSlopeStatus::ok) << fit.message;
  EXPECT_EQ(fit.points, 540u);
  EXPECT_DOUBLE_EQ(fit.window_start, 60.0);
  EXPECT_DOUBLE_EQ(fit.window_end, 599.5);
  // The per-cycle noise is 2e-6 / sqrt(100); with 540 cycles over ln(10) se(b) ~ 3e-9: 1% is > 10 se.
  EXPECT_NEAR(fit.slope.value, b, 0.01 * b);
  EXPECT_LT(fit.slope.standard_error, 0.01 * b);
  EXPECT_NEAR(fit.intercept.value, 0.0762, 1e-7);
  // One logarithm: both halves of the window have its slope, and nothing is said.
  EXPECT_NEAR(fit.early_slope.value, b, 0.05 * b);
  EXPECT_NEAR(fit.late_slope.value, b, 0.05 * b);
  EXPECT_TRUE(fit.message.empty()) << fit.message;
}

// A height whose log-slope doubles across the window (the simulated ladder's higher rungs, still speeding up
// at the stage's end) is one fit, but no -ln t law: the message says so, with the two halves' slopes.
TEST(LogSlope, ASlopeThatChangesAcrossTheWindowIsSaid) {
  std::vector<double> t, h;
  for (double time = 10.0; time <= 1000.0; time *= 1.01) {
    const double x = std::log(time / 10.0);  // 0 .. ln 100
    t.push_back(time);
    h.push_back(0.0762 - 1e-6 * x - 0.5e-6 * x * x / std::log(100.0));  // b from 1e-6 to 2e-6
  }
  const LogSlope fit = fit_log_slope(t, h, 10.0);
  ASSERT_EQ(fit.status, LogSlopeStatus::ok);
  // the exact slopes of each half: 1e-6 (1 + x/ln 100) at the halves' centres, x = ln 100 / 4 and 3/4
  EXPECT_NEAR(fit.early_slope.value, 1.25e-6, 0.01e-6);
  EXPECT_NEAR(fit.late_slope.value, 1.75e-6, 0.01e-6);
  // (the last point is 10 * 1.01^463 = 991.9 s, the middle in ln t sqrt(10 * 991.9) = 99.59 s)
  EXPECT_NE(fit.message.find("the slope changes across the window: b = 1.25e-06 from t = 10 to 99.59 s, "
                             "1.75e-06 from there to 991.9 s"),
            std::string::npos)
      << fit.message;
}

// A flat height read with noise has half-window slopes of noise, of either sign: no change to report.
TEST(LogSlope, AFlatNoisyHeightHasNoChangingSlope) {
  std::vector<double> t, h;
  std::uint64_t state = 12345;
  for (int k = 1; k <= 400; ++k) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;  // a fixed noise, any generator would do
    t.push_back(10.0 * k);
    h.push_back(0.0762 + 1e-7 * (static_cast<double>(state >> 11) / 9007199254740992.0 - 0.5));
  }
  const LogSlope fit = fit_log_slope(t, h, 100.0);
  ASSERT_EQ(fit.status, LogSlopeStatus::ok);
  EXPECT_TRUE(fit.message.empty()) << fit.message;
}

TEST(LogSlope, TooFewPointsInTheWindow) {
  const std::vector<double> t{1.0, 2.0, 3.0}, h{1.0, 0.9, 0.8};
  const LogSlope fit = fit_log_slope(t, h, 2.5);
  EXPECT_EQ(fit.status, LogSlopeStatus::too_few_points);
  EXPECT_EQ(fit.points, 1u);
  EXPECT_FALSE(fit.message.empty());
}

TEST(Compaction, HeightFromStrainIsFillHeightMinusShortening) {
  EXPECT_DOUBLE_EQ(height_from_strain(0.0, 0.0762), 0.0762);
  EXPECT_NEAR(height_from_strain(0.01, 0.0762), 0.0762 - 0.000762, 1e-15);
}

TEST(Compaction, VolumeFractionOfTheBriefsSample) {
  const double area = cylinder_area(0.0508);
  EXPECT_NEAR(area, 20.27e-4, 0.01e-4);
  const double density = 2500.0;
  const double mass = 0.62 * density * area * 0.0762;  // a 7.62 cm fill at phi = 0.62
  EXPECT_NEAR(volume_fraction(mass, density, area, 0.0762), 0.62, 1e-12);
  // Compacting by 1% of the height raises phi by about 1%.
  EXPECT_NEAR(volume_fraction(mass, density, area, 0.99 * 0.0762), 0.62 / 0.99, 1e-12);
  EXPECT_TRUE(std::isnan(volume_fraction(0.0, density, area, 0.0762)));
  EXPECT_TRUE(std::isnan(volume_fraction(mass, 0.0, area, 0.0762)));
  EXPECT_TRUE(std::isnan(volume_fraction(mass, density, area, -1.0)));
}

}  // namespace
}  // namespace pressrig::analysis
