// Limit detectors and their actions, the frame's hard limits, e-stop and specimen break.
#include <gtest/gtest.h>

#include <cmath>

#include "frame_test_support.hpp"

namespace pressrig::sim {
namespace {

using frame::ControlMode;
using frame::FrameEventKind;
using frame::LimitAction;
using testing::Recording;

frame::LimitDetector load_above(double upper, LimitAction action, std::uint32_t id = 5) {
  frame::LimitDetector detector;
  detector.id = id;
  detector.channel = frame::Channel::load;
  detector.upper = upper;
  detector.action = action;
  return detector;
}

// Ramps the load towards 4 kN with a limit at 2 kN; returns the recording after `seconds`.
Recording ramp_into_limit(SimulatedFrame& frame, LimitAction action, double seconds = 4.0) {
  EXPECT_TRUE(frame.activate({load_above(2000.0, action)}).accepted);
  testing::run_segments(frame, {testing::ramp(ControlMode::load, 4000.0, 1000.0),
                                testing::hold(ControlMode::load, 5.0)});
  Recording recording;
  testing::run_for(frame, seconds, recording);
  return recording;
}

void expect_tripped_once(const Recording& recording) {
  const auto tripped = recording.of_kind(FrameEventKind::limit_tripped);
  ASSERT_EQ(tripped.size(), 1u);
  EXPECT_EQ(tripped[0].limit_id, 5u);
  EXPECT_GT(tripped[0].value, 2000.0);
  EXPECT_NEAR(tripped[0].time, 2.0, 0.01) << "the load passes 2 kN 2 s into a 1 kN/s ramp";
  // The value and the bounds with their unit, as the operator reads it in the run's events.
  EXPECT_NE(tripped[0].message.find("load = 2000"), std::string::npos) << tripped[0].message;
  EXPECT_NE(tripped[0].message.find(" N outside ["), std::string::npos) << tripped[0].message;
  EXPECT_NE(tripped[0].message.find("2000] N"), std::string::npos) << tripped[0].message;
}

TEST(FrameLimits, IndicateOnlyReports) {
  auto frame = testing::make_frame();
  const auto recording = ramp_into_limit(*frame, LimitAction::indicate, 4.5);
  expect_tripped_once(recording);
  const auto done = recording.of_kind(FrameEventKind::segment_done);
  ASSERT_GE(done.size(), 1u);
  EXPECT_EQ(done[0].segment_end, frame::SegmentEnd::target_reached) << "the ramp carries on to 4 kN";
  EXPECT_NEAR(recording.samples.back().load, 4000.0, 5.0);
}

TEST(FrameLimits, HoldFreezesPositionUntilResumed) {
  auto frame = testing::make_frame();
  auto recording = ramp_into_limit(*frame, LimitAction::hold);
  expect_tripped_once(recording);
  EXPECT_EQ(frame->state(), FrameState::paused);
  EXPECT_EQ(frame->mode(), ControlMode::position);
  const auto held = recording.between(2.1, 4.0);
  EXPECT_NEAR(held.front().position, held.back().position, 0.5e-6);
  EXPECT_LT(recording.samples.back().load, 2100.0);
  ASSERT_TRUE(frame->resume().accepted);
  testing::run_for(*frame, 3.0, recording);
  EXPECT_EQ(frame->mode(), ControlMode::load);
  EXPECT_NEAR(recording.samples.back().load, 4000.0, 5.0) << "the ramp continued after resume";
}

TEST(FrameLimits, UnloadRampsTheLoadToZeroThenHolds) {
  auto frame = testing::make_frame();
  const auto recording = ramp_into_limit(*frame, LimitAction::unload, 6.0);
  expect_tripped_once(recording);
  const auto done = recording.of_kind(FrameEventKind::segment_done);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(done[0].segment_end, frame::SegmentEnd::stopped);
  // 2 kN at the default 1 kN/s unload rate: about 2 s, and never faster.
  const auto unloading = recording.between(2.0, 6.0);
  for (std::size_t i = 10; i < unloading.size(); ++i)
    EXPECT_LT(unloading[i - 10].load - unloading[i].load, 1000.0 * 0.1 + 10.0) << unloading[i].time;
  for (const auto& s : recording.between(4.5, 6.0)) EXPECT_LT(std::abs(s.load), 5.0) << s.time;
  EXPECT_EQ(frame->mode(), ControlMode::position);
  EXPECT_TRUE(frame->idle());
}

TEST(FrameLimits, StopEndsTheQueueAndHoldsPosition) {
  auto frame = testing::make_frame();
  const auto recording = ramp_into_limit(*frame, LimitAction::stop);
  expect_tripped_once(recording);
  const auto done = recording.of_kind(FrameEventKind::segment_done);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(done[0].segment_end, frame::SegmentEnd::stopped);
  EXPECT_TRUE(frame->idle());
  const auto held = recording.between(2.1, 4.0);
  EXPECT_NEAR(held.front().position, held.back().position, 0.5e-6);
}

TEST(FrameLimits, EstopCutsTheDriveAndNeedsAReset) {
  auto frame = testing::make_frame();
  const auto recording = ramp_into_limit(*frame, LimitAction::estop);
  expect_tripped_once(recording);
  EXPECT_EQ(recording.of_kind(FrameEventKind::estop).size(), 1u);
  EXPECT_EQ(frame->state(), FrameState::estopped);
  const auto after = recording.between(2.01, 4.0);
  EXPECT_NEAR(after.front().position, after.back().position, 0.5e-6) << "no motion without drive power";
  EXPECT_FALSE(frame->queue(testing::hold(ControlMode::position, 1.0)).accepted);
  EXPECT_FALSE(frame->start().accepted);
  ASSERT_TRUE(frame->reset_estop().accepted);
  EXPECT_EQ(frame->state(), FrameState::idle);
  EXPECT_TRUE(frame->queue(testing::hold(ControlMode::position, 1.0)).accepted);
}

TEST(FrameLimits, CommandedEstopIsReportedAndStopsMotion) {
  auto frame = testing::make_frame();
  ASSERT_TRUE(frame->activate({}).accepted);
  testing::run_segments(*frame, {testing::ramp(ControlMode::position, 1e-3, 1e-3)});
  Recording recording;
  testing::run_for(*frame, 0.3, recording);
  ASSERT_TRUE(frame->estop().accepted);
  testing::run_for(*frame, 0.3, recording);
  EXPECT_EQ(recording.of_kind(FrameEventKind::estop).size(), 1u);
  const auto after = recording.between(0.31, 0.6);
  EXPECT_NEAR(after.front().position, after.back().position, 0.5e-6);
}

TEST(FrameLimits, FrameCapacityIsAHardLimit) {
  FrameParameters small;
  small.load_capacity = 3000.0;
  auto frame = testing::make_frame("elastic", 1, small);
  ASSERT_TRUE(frame->activate({}).accepted);
  testing::run_segments(*frame, {testing::ramp(ControlMode::load, 4000.0, 2000.0)});
  Recording recording;
  testing::run_for(*frame, 3.0, recording);
  const auto faults = recording.of_kind(FrameEventKind::fault);
  ASSERT_EQ(faults.size(), 1u);
  EXPECT_NEAR(faults[0].time, 1.5, 0.01);
  EXPECT_EQ(recording.of_kind(FrameEventKind::estop).size(), 1u);
  EXPECT_EQ(frame->state(), FrameState::estopped);
  EXPECT_LT(recording.samples.back().load, 3010.0);
}

TEST(FrameLimits, StrokeIsAHardLimit) {
  FrameParameters short_stroke;
  short_stroke.stroke = 2e-3;  // +-1 mm
  auto frame = testing::make_frame("elastic", 1, short_stroke);
  ASSERT_TRUE(frame->activate({}).accepted);
  testing::run_segments(*frame, {testing::ramp(ControlMode::position, -2e-3, 2e-3)});  // away from the specimen
  Recording recording;
  testing::run_for(*frame, 1.0, recording);
  ASSERT_EQ(recording.of_kind(FrameEventKind::fault).size(), 1u);
  EXPECT_EQ(frame->state(), FrameState::estopped);
  EXPECT_NEAR(recording.samples.back().position, -1e-3, 5e-6);
}

TEST(FrameLimits, LowerBoundOnPositionTrips) {
  auto frame = testing::make_frame();
  frame::LimitDetector detector;
  detector.id = 9;
  detector.channel = frame::Channel::position;
  detector.lower = -5e-6;
  detector.action = LimitAction::stop;
  ASSERT_TRUE(frame->activate({detector}).accepted);
  testing::run_segments(*frame, {testing::ramp(ControlMode::position, -1e-3, 1e-3)});
  Recording recording;
  testing::run_for(*frame, 0.5, recording);
  const auto tripped = recording.of_kind(FrameEventKind::limit_tripped);
  ASSERT_EQ(tripped.size(), 1u);
  EXPECT_EQ(tripped[0].limit_id, 9u);
  EXPECT_NEAR(recording.samples.back().position, -5e-6, 1e-6);
}

TEST(FrameLimits, InvalidLimitIsRejected) {
  auto frame = testing::make_frame();
  frame::LimitDetector inverted;
  inverted.lower = 10.0;
  inverted.upper = 1.0;
  EXPECT_FALSE(frame->activate({inverted}).accepted);
}

TEST(FrameLimits, SpecimenBreakIsReportedAndStopsTheQueue) {
  auto frame = testing::make_frame("elastic", 1, {}, {{"break_stress", 1e6}});  // 2 kN on the cup
  ASSERT_TRUE(frame->activate({}).accepted);
  testing::run_segments(*frame, {testing::ramp(ControlMode::position, 1e-3, 0.2e-3)});
  Recording recording;
  testing::run_for(*frame, 5.0, recording);
  const auto broke = recording.of_kind(FrameEventKind::specimen_break);
  ASSERT_EQ(broke.size(), 1u);
  const auto done = recording.of_kind(FrameEventKind::segment_done);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(done[0].segment_end, frame::SegmentEnd::stopped);
  EXPECT_LT(std::abs(recording.samples.back().load), 5.0);
}

}  // namespace
}  // namespace pressrig::sim
