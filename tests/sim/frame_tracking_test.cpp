// Servo tracking in load and strain control on the paper's waveforms, and stress relaxation seen through the
// frame.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "frame_test_support.hpp"

namespace pressrig::sim {
namespace {

using frame::ControlMode;
using frame::FrameEventKind;
using testing::Recording;

struct TrackingError {
  double max = 0.0;
  double rms = 0.0;
};

TrackingError load_sine_error(const std::string& model, double mean, int cycles) {
  auto frame = testing::make_frame(model);
  EXPECT_TRUE(frame->activate({}).accepted);
  testing::run_segments(*frame, {testing::ramp(ControlMode::load, mean, mean, 1000.0),
                                 testing::hold(ControlMode::load, 1.0, 1000.0),
                                 testing::sine(ControlMode::load, mean, mean, 1.0, cycles)});
  Recording recording;
  testing::run_for(*frame, 2.0 + cycles, recording);
  EXPECT_EQ(recording.of_kind(FrameEventKind::segment_done).size(), 3u);
  TrackingError error;
  int count = 0;
  // Skip the first cycle (a fresh granular packing compacts fastest there).
  for (const auto& s : recording.between(3.0, 2.0 + cycles)) {
    const double e = s.setpoint - s.load;
    error.max = std::max(error.max, std::abs(e));
    error.rms += e * e;
    ++count;
  }
  error.rms = std::sqrt(error.rms / count);
  return error;
}

TEST(FrameTracking, LoadSineZeroToTwoKilonewtonsOnTheElasticColumn) {
  const auto error = load_sine_error("elastic", 1000.0, 3);
  EXPECT_LT(error.max, 6.0) << "0.3% of the 2 kN range; the load noise alone is 0.5 N rms";
  EXPECT_LT(error.rms, 1.5);
}

TEST(FrameTracking, LoadSineToSixteenKilonewtonsOnTheGranularColumn) {
  const auto error = load_sine_error("granular", 8000.0, 3);
  EXPECT_LT(error.max, 40.0) << "0.25% of the 16 kN range";
  EXPECT_LT(error.rms, 15.0);
}

TEST(FrameTracking, LoadSineZeroToTwoKilonewtonsOnTheGranularColumn) {
  const auto error = load_sine_error("granular", 1000.0, 3);
  EXPECT_LT(error.max, 12.0) << "0.6% of the 2 kN range, through the zero-stiffness minimum";
  // 0.2 % of the range: a fresh packing's first cycles compact it during each rise (3.4 N since the
  // compaction counts loading only; 2.9 N when the falls compacted it too)
  EXPECT_LT(error.rms, 4.0);
}

// The paper's fast step: 9.8e-3 1/s for 0.18 s at a 4 MPa confining stress (8.1 kN on the cup). Returns the
// largest |strain - setpoint| during the step and after it (from 20 ms on).
std::pair<double, double> fast_step_errors(const std::string& model) {
  auto frame = testing::make_frame(model);
  EXPECT_TRUE(frame->activate({}).accepted);
  frame::Segment step;
  step.kind = frame::SegmentKind::step;
  step.mode = ControlMode::strain;
  step.target = 1.764e-3;
  step.target_is_relative = true;
  step.rate = 9.8e-3;
  step.stream_rate = 1000.0;
  testing::run_segments(*frame, {testing::ramp(ControlMode::load, 8100.0, 4000.0),
                                 testing::hold(ControlMode::load, 1.0), step,
                                 testing::hold(ControlMode::strain, 1.0, 1000.0)});
  Recording recording;
  testing::run_for(*frame, 5.0, recording);
  const auto started = recording.of_kind(FrameEventKind::segment_started);
  const auto done = recording.of_kind(FrameEventKind::segment_done);
  EXPECT_EQ(done.size(), 4u);
  if (done.size() != 4u) return {1.0, 1.0};
  EXPECT_NEAR(done[2].time - started[2].time, 0.18, 1e-3);
  double during = 0.0;
  double after = 0.0;
  for (const auto& s : recording.between(started[2].time + 0.005, done[2].time))
    during = std::max(during, std::abs(s.strain - s.setpoint));
  for (const auto& s : recording.between(done[2].time + 0.02, done[3].time))
    after = std::max(after, std::abs(s.strain - s.setpoint));
  return {during, after};
}

TEST(FrameTracking, StrainControlTracksTheFastStepOnTheElasticColumn) {
  const auto [during, after] = fast_step_errors("elastic");
  EXPECT_LT(during, 0.01 * 1.764e-3);
  EXPECT_LT(after, 1e-6) << "settled to the extensometer's noise";
}

// A fresh granular packing compacts and relaxes hard when first strained beyond its history, and the
// compliant frame springs back into it; the loop still holds the strain to 1% of the step.
TEST(FrameTracking, StrainControlTracksTheFastStepOnTheGranularColumn) {
  const auto [during, after] = fast_step_errors("granular");
  EXPECT_LT(during, 0.02 * 1.764e-3);
  EXPECT_LT(after, 0.01 * 1.764e-3);
}

// Through the frame: preload to 4 MPa, hold, fast step, hold. The stress increment relaxes as the Boltzmann
// superposition of the paper's R(t) = A + B exp(-t/tau1) - C ln t over the 0.18 s strain ramp (compaction
// switched off to isolate the relaxation).
double paper_ramp_response(double t, double ramp_time) {
  const auto relaxation = [](double age) { return 0.9 + 0.09 * std::exp(-age / 1.4) - 2e-3 * std::log(age); };
  constexpr int slices = 1800;
  double sum = 0.0;
  for (int i = 0; i < slices; ++i) sum += relaxation(t - (i + 0.5) * ramp_time / slices);
  return sum / slices;
}

TEST(FrameTracking, RelaxationAfterTheFastStepSeenThroughTheFrame) {
  auto frame = testing::make_frame("granular", 3, {}, {{"compaction_rate", 0.0}, {"reversible_rate", 0.0}});
  ASSERT_TRUE(frame->activate({}).accepted);
  frame::Segment step;
  step.kind = frame::SegmentKind::step;
  step.mode = ControlMode::strain;
  step.target = 1.764e-3;
  step.target_is_relative = true;
  step.rate = 9.8e-3;
  step.stream_rate = 1000.0;
  testing::run_segments(*frame, {testing::ramp(ControlMode::load, 8100.0, 4000.0),
                                 testing::hold(ControlMode::strain, 600.0, 1.0), step,
                                 testing::hold(ControlMode::strain, 60.0, 1000.0)});
  Recording recording;
  testing::run_for(*frame, 670.0, recording);
  const auto started = recording.of_kind(FrameEventKind::segment_started);
  const auto done = recording.of_kind(FrameEventKind::segment_done);
  ASSERT_EQ(done.size(), 4u);
  const double baseline = recording.between(started[2].time - 1.0, started[2].time).back().load;
  const double t0 = started[2].time;  // the strain ramp runs from t0 to t0 + 0.18 s
  const double ramp_time = done[2].time - t0;
  const auto at = [&](double t) { return recording.between(t0 + t - 0.0005, t0 + t + 0.0005).front().load; };
  const double initial = at(ramp_time);
  for (double t : {1.0, 3.0, 10.0, 30.0, 60.0}) {
    const double expected = paper_ramp_response(t, ramp_time) / paper_ramp_response(ramp_time, ramp_time);
    EXPECT_NEAR((at(t) - baseline) / (initial - baseline), expected, 2e-3) << "t = " << t;
  }
}

}  // namespace
}  // namespace pressrig::sim
