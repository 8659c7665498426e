// Every segment kind in every control mode reaches or holds its setpoint, on an elastic column preloaded to
// 2 kN. Tolerances per mode: position 0.5 um, load 5 N (noise 0.5 N rms), strain 2e-6 (noise 1e-7 rms).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>

#include "frame_test_support.hpp"

namespace pressrig::sim {
namespace {

using frame::ControlMode;
using frame::FrameEventKind;
using frame::SegmentKind;
using testing::Recording;

struct ModeScale {
  double excursion;  // how far the segment moves the setpoint
  double tolerance;  // settled |measured - setpoint|
};

ModeScale scale_of(ControlMode mode) {
  switch (mode) {
    case ControlMode::position: return {20e-6, 0.5e-6};
    case ControlMode::load: return {500.0, 5.0};
    case ControlMode::strain: return {2e-4, 2e-6};
  }
  return {};
}

double channel(const frame::Sample& s, ControlMode mode) {
  return mode == ControlMode::position ? s.position : mode == ControlMode::load ? s.load : s.strain;
}

class FrameModes : public ::testing::TestWithParam<std::tuple<ControlMode, SegmentKind>> {};

TEST_P(FrameModes, ReachesOrHoldsTheSetpoint) {
  const auto [mode, kind] = GetParam();
  const auto scale = scale_of(mode);
  auto frame = testing::make_frame();
  ASSERT_TRUE(frame->activate({}).accepted);
  frame::Segment segment;
  segment.kind = kind;
  segment.mode = mode;
  segment.stream_rate = 1000.0;
  segment.tag = 9;
  switch (kind) {
    case SegmentKind::ramp:
    case SegmentKind::step:
      segment.target = scale.excursion;
      segment.target_is_relative = true;
      segment.rate = scale.excursion / 0.5;
      break;
    case SegmentKind::hold: segment.duration = 0.5; break;
    case SegmentKind::sine:
      segment.amplitude = scale.excursion;
      segment.frequency = 2.0;
      segment.cycles = 2;
      break;
  }
  testing::run_segments(*frame, {testing::ramp(ControlMode::load, 2000.0, 4000.0),
                                 testing::hold(ControlMode::load, 0.5), segment,
                                 testing::hold(mode, 0.3, 1000.0, 10)});
  Recording recording;
  testing::run_for(*frame, 2.5, recording);
  const auto started = recording.of_kind(FrameEventKind::segment_started);
  const auto done = recording.of_kind(FrameEventKind::segment_done);
  ASSERT_EQ(done.size(), 4u);
  const auto expected_end = kind == SegmentKind::sine   ? frame::SegmentEnd::cycles
                            : kind == SegmentKind::hold ? frame::SegmentEnd::duration
                                                        : frame::SegmentEnd::target_reached;
  EXPECT_EQ(done[2].segment_end, expected_end);
  EXPECT_EQ(done[2].tag, 9u);
  EXPECT_NEAR(done[2].time - started[2].time, kind == SegmentKind::sine ? 1.0 : 0.5, 1e-9);

  const auto running = recording.between(started[2].time + 0.02, done[2].time);
  ASSERT_FALSE(running.empty());
  for (const auto& s : running)
    ASSERT_NEAR(channel(s, mode), s.setpoint, scale.tolerance + 0.02 * scale.excursion) << s.time;
  // The relative target is resolved against where the segment started (the measured value, bumpless).
  const auto at_start = recording.between(started[2].time - 0.0005, started[2].time + 0.0005);
  ASSERT_EQ(at_start.size(), 1u);
  const double start_value = channel(at_start.front(), mode);
  const double final_setpoint = recording.samples.back().setpoint;
  if (kind == SegmentKind::ramp || kind == SegmentKind::step) {
    EXPECT_NEAR(final_setpoint - start_value, scale.excursion, scale.tolerance);
  }
  for (const auto& s : recording.between(done[2].time + 0.05, done[3].time))
    ASSERT_NEAR(channel(s, mode), final_setpoint, scale.tolerance) << s.time;
}

INSTANTIATE_TEST_SUITE_P(
    AllKindsAllModes, FrameModes,
    ::testing::Combine(::testing::Values(ControlMode::position, ControlMode::load, ControlMode::strain),
                       ::testing::Values(SegmentKind::ramp, SegmentKind::hold, SegmentKind::sine,
                                         SegmentKind::step)),
    [](const auto& info) {
      return frame::to_string(std::get<0>(info.param)) + "_" + frame::to_string(std::get<1>(info.param));
    });

// A soft specimen the platen touches is tracked as any other: a first version of the contact seeking above
// took a soft specimen's low stiffness for a gap, and a 200 N ramp on G = 1e8 Pa ended 141 N short.
TEST(FrameLoadControl, ASoftSpecimenIsTrackedNotSought) {
  auto frame = testing::make_frame("elastic", 1, {}, {{"shear_modulus", 1e8}});
  ASSERT_TRUE(frame->activate({}).accepted);
  testing::run_segments(*frame, {testing::ramp(ControlMode::load, 200.0, 100.0, 1000.0),
                                 testing::hold(ControlMode::load, 2.0, 1000.0)});
  Recording recording;
  testing::run_for(*frame, 4.0, recording);
  const auto done = recording.of_kind(FrameEventKind::segment_done);
  ASSERT_EQ(done.size(), 2u);
  for (const auto& s : recording.between(done[0].time + 0.5, done[1].time))
    ASSERT_NEAR(s.load, 200.0, 5.0) << s.time;
}

// Load control from a gap: the platen seeks the specimen at the contact approach speed with the integral
// held, and meets it gently. Until 2026-12-25 the integral wound up on the load error the gap left, the
// crosshead came on at its full 10 mm/s, and a 200 N setpoint met the specimen with 557 N.
TEST(FrameLoadControl, ApproachingFromAGapMeetsTheSpecimenGently) {
  for (const std::string model : {"elastic", "granular"}) {
    FrameParameters parameters;
    parameters.initial_gap = 0.5e-3;
    auto frame = testing::make_frame(model, 1, parameters);
    ASSERT_TRUE(frame->activate({}).accepted);
    testing::run_segments(*frame, {testing::ramp(ControlMode::load, 200.0, 100.0, 1000.0),
                                   testing::hold(ControlMode::load, 10.0, 1000.0)});
    Recording recording;
    testing::run_for(*frame, 12.0, recording);
    double peak = 0.0, contact = NAN;
    for (std::size_t i = 100; i < recording.samples.size(); ++i) {
      const auto& s = recording.samples[i];
      peak = std::max(peak, s.load);
      if (std::isnan(contact) && s.load > 5.0) contact = s.time;
      if (std::isnan(contact) &&
          s.time > 0.5) {  // still seeking: no faster than the approach speed, over 0.1 s
        const auto& before = recording.samples[i - 100];
        const double speed = (s.position - before.position) / (s.time - before.time);
        ASSERT_LT(speed, 1.05 * parameters.contact_approach_speed) << model << " at " << s.time;
      }
    }
    EXPECT_NEAR(contact, 0.5e-3 / parameters.contact_approach_speed, 0.5) << model;
    EXPECT_LT(peak, 1.2 * 200.0) << model;
    EXPECT_NEAR(recording.samples.back().load, 200.0, 5.0) << model;
  }
}

}  // namespace
}  // namespace pressrig::sim
