// Segment kinds, end conditions, relative targets, hold/resume and command rejections.
#include <gtest/gtest.h>

#include <cmath>

#include "frame_test_support.hpp"

namespace pressrig::sim {
namespace {

using frame::ControlMode;
using frame::FrameEventKind;
using frame::SegmentEnd;
using testing::Recording;

TEST(FrameSegments, PositionRampReachesItsTargetAtTheCommandedRate) {
  auto frame = testing::make_frame();
  ASSERT_TRUE(frame->activate({}).accepted);
  testing::run_segments(*frame, {testing::ramp(ControlMode::position, 0.2e-3, 0.1e-3)});
  Recording recording;
  testing::run_for(*frame, 2.5, recording);

  const auto done = recording.of_kind(FrameEventKind::segment_done);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(done[0].segment_end, SegmentEnd::target_reached);
  EXPECT_NEAR(done[0].time, 2.0, 1e-9) << "0.2 mm at 0.1 mm/s";
  EXPECT_EQ(recording.of_kind(FrameEventKind::queue_empty).size(), 1u);
  EXPECT_TRUE(frame->idle());
  // Tracking during the ramp within 1 um, and the hold afterwards within 0.5 um of the target.
  for (const auto& s : recording.between(0.1, 2.0)) EXPECT_NEAR(s.position, s.setpoint, 1e-6) << s.time;
  for (const auto& s : recording.between(2.1, 2.5)) EXPECT_NEAR(s.position, 0.2e-3, 0.5e-6) << s.time;
  EXPECT_EQ(frame->mode(), ControlMode::position) << "holds the last setpoint in the last mode";
  EXPECT_DOUBLE_EQ(frame->setpoint(), 0.2e-3);
}

TEST(FrameSegments, LoadRampAndHoldOnTheSpecimen) {
  auto frame = testing::make_frame();
  ASSERT_TRUE(frame->activate({}).accepted);
  testing::run_segments(
      *frame, {testing::ramp(ControlMode::load, 2000.0, 1000.0), testing::hold(ControlMode::load, 1.0)});
  Recording recording;
  testing::run_for(*frame, 3.5, recording);
  const auto done = recording.of_kind(FrameEventKind::segment_done);
  ASSERT_EQ(done.size(), 2u);
  EXPECT_EQ(done[0].segment_end, SegmentEnd::target_reached);
  EXPECT_EQ(done[1].segment_end, SegmentEnd::duration);
  EXPECT_NEAR(done[1].time - done[0].time, 1.0, 1e-9);
  // Load noise is 0.5 N rms; the hold keeps the load within 5 N of 2 kN.
  for (const auto& s : recording.between(done[0].time + 0.05, 3.5))
    EXPECT_NEAR(s.load, 2000.0, 5.0) << s.time;
}

TEST(FrameSegments, HoldLongerThanTheTickCounterRunsOnInsteadOfEndingAtOnce) {
  // 1e17 s is 1e20 ticks at 1 kHz, beyond a uint64 counter: once cast to 0 ticks, the hold ended at once
  auto frame = testing::make_frame();
  ASSERT_TRUE(frame->activate({}).accepted);
  testing::run_segments(
      *frame, {testing::hold(ControlMode::position, 1e17), testing::hold(ControlMode::position, 1.0)});
  Recording recording;
  testing::run_for(*frame, 0.5, recording);
  EXPECT_TRUE(recording.of_kind(FrameEventKind::segment_done).empty());
  EXPECT_FALSE(frame->idle());
}

TEST(FrameSegments, StepInStrainAndImmediateStepInPosition) {
  auto frame = testing::make_frame();
  ASSERT_TRUE(frame->activate({}).accepted);
  frame::Segment to_contact = testing::ramp(ControlMode::load, 1000.0, 2000.0);
  frame::Segment strain_step;
  strain_step.kind = frame::SegmentKind::step;
  strain_step.mode = ControlMode::strain;
  strain_step.target = 1e-3;
  strain_step.target_is_relative = true;
  strain_step.rate = 1e-2;
  strain_step.tag = 7;
  frame::Segment jump;
  jump.kind = frame::SegmentKind::step;
  jump.mode = ControlMode::position;
  jump.target = 10e-6;
  jump.target_is_relative = true;  // immediate: no rate
  jump.tag = 8;
  testing::run_segments(*frame, {to_contact, strain_step, testing::hold(ControlMode::strain, 0.5), jump});
  Recording recording;
  testing::run_for(*frame, 2.0, recording);

  const auto started = recording.of_kind(FrameEventKind::segment_started);
  const auto done = recording.of_kind(FrameEventKind::segment_done);
  ASSERT_EQ(done.size(), 4u);
  EXPECT_NEAR(done[1].time - started[1].time, 0.1, 1e-9) << "1e-3 at 1e-2 1/s";
  EXPECT_EQ(done[1].tag, 7u);
  const double strain_before = recording.between(started[1].time - 0.011, started[1].time).back().strain;
  for (const auto& s : recording.between(done[1].time + 0.05, done[2].time))
    EXPECT_NEAR(s.strain, strain_before + 1e-3, 2e-6) << s.time;
  EXPECT_EQ(done[3].segment_end, SegmentEnd::target_reached);
  EXPECT_NEAR(done[3].time - started[3].time, 1e-3, 1e-9) << "an immediate step is done on its first tick";
  const double position_before = recording.between(started[3].time - 0.011, started[3].time).back().position;
  for (const auto& s : recording.between(started[3].time + 0.1, 2.0))
    EXPECT_NEAR(s.position, position_before + 10e-6, 0.5e-6) << s.time;
  for (const auto& s : recording.between(started[3].time, 2.0))
    EXPECT_LT(s.position, position_before + 11e-6) << "no overshoot beyond 1 um";
}

TEST(FrameSegments, SineRunsItsCyclesStartingAtTheMeanRising) {
  auto frame = testing::make_frame();
  ASSERT_TRUE(frame->activate({}).accepted);
  testing::run_segments(*frame, {testing::sine(ControlMode::position, 0.0, 20e-6, 2.0, 3)});
  Recording recording;
  testing::run_for(*frame, 2.0, recording);
  const auto done = recording.of_kind(FrameEventKind::segment_done);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(done[0].segment_end, SegmentEnd::cycles);
  EXPECT_NEAR(done[0].time, 1.5, 1e-9) << "3 cycles at 2 Hz";
  ASSERT_GT(recording.samples.size(), 10u);
  EXPECT_GT(recording.samples[0].setpoint, 0.0) << "rising from the mean";
  EXPECT_NEAR(recording.samples[124].setpoint, 20e-6, 1e-9) << "peak a quarter period (0.125 s) in";
  for (const auto& s : recording.between(0.05, 1.5)) EXPECT_NEAR(s.position, s.setpoint, 0.5e-6) << s.time;
}

TEST(FrameSegments, ChannelConditionEndsAnUnboundedRamp) {
  auto frame = testing::make_frame();
  ASSERT_TRUE(frame->activate({}).accepted);
  frame::Segment approach = testing::ramp(ControlMode::position, frame::no_value, 0.5e-3);
  approach.until.push_back({frame::Channel::load, frame::Comparison::greater_equal, 500.0});
  testing::run_segments(*frame, {approach});
  Recording recording;
  testing::run_for(*frame, 1.0, recording);
  const auto done = recording.of_kind(FrameEventKind::segment_done);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(done[0].segment_end, SegmentEnd::condition);
  EXPECT_GE(recording.samples.back().load, 490.0);
  EXPECT_LE(recording.samples.back().load, 560.0) << "stopped close to the condition";
}

TEST(FrameSegments, FirstEndConditionWins) {
  auto frame = testing::make_frame();
  ASSERT_TRUE(frame->activate({}).accepted);
  frame::Segment slow = testing::ramp(ControlMode::position, 1e-3, 0.1e-3);  // would take 10 s
  slow.duration = 0.25;
  testing::run_segments(*frame, {slow});
  Recording recording;
  testing::run_for(*frame, 0.5, recording);
  const auto done = recording.of_kind(FrameEventKind::segment_done);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(done[0].segment_end, SegmentEnd::duration);
  EXPECT_NEAR(done[0].time, 0.25, 1e-9);
  EXPECT_NEAR(frame->setpoint(), 25e-6, 0.2e-6)
      << "holds where the ramp was when it ended (the ramp began at the measured position)";
}

TEST(FrameSegments, RelativeTargetsResolveAtSegmentStart) {
  auto frame = testing::make_frame();
  ASSERT_TRUE(frame->activate({}).accepted);
  frame::Segment relative = testing::ramp(ControlMode::position, -30e-6, 0.1e-3);
  relative.target_is_relative = true;
  testing::run_segments(*frame, {testing::ramp(ControlMode::position, 0.1e-3, 1e-3), relative});
  Recording recording;
  testing::run_for(*frame, 1.0, recording);
  EXPECT_EQ(recording.of_kind(FrameEventKind::segment_done).size(), 2u);
  EXPECT_NEAR(frame->setpoint(), 70e-6, 1e-12);
  EXPECT_NEAR(recording.samples.back().position, 70e-6, 0.5e-6);
}

TEST(FrameSegments, ModeSwitchIsBumpless) {
  auto frame = testing::make_frame();
  ASSERT_TRUE(frame->activate({}).accepted);
  testing::run_segments(*frame, {testing::ramp(ControlMode::position, 60e-6, 0.2e-3),
                                 testing::hold(ControlMode::load, 0.5, 1000.0)});
  Recording recording;
  testing::run_for(*frame, 0.5, recording);
  const double load_at_switch = recording.samples.back().load;
  ASSERT_GT(load_at_switch, 500.0);
  recording = {};
  testing::run_for(*frame, 0.3, recording);
  ASSERT_FALSE(recording.samples.empty());
  EXPECT_NEAR(recording.samples.front().setpoint, load_at_switch, 5.0)
      << "load setpoint starts at the measured load";
  for (const auto& s : recording.samples) EXPECT_NEAR(s.load, load_at_switch, 6.0) << s.time;
}

TEST(FrameSegments, HoldFreezesTheSegmentClockAndResumeContinues) {
  auto frame = testing::make_frame();
  ASSERT_TRUE(frame->activate({}).accepted);
  testing::run_segments(*frame, {testing::ramp(ControlMode::position, 0.1e-3, 0.1e-3)});
  Recording recording;
  testing::run_for(*frame, 0.5, recording);
  ASSERT_TRUE(frame->hold().accepted);
  const double frozen = frame->setpoint();
  testing::run_for(*frame, 1.0, recording);
  EXPECT_DOUBLE_EQ(frame->setpoint(), frozen);
  EXPECT_EQ(frame->state(), FrameState::paused);
  ASSERT_TRUE(frame->resume().accepted);
  testing::run_for(*frame, 1.0, recording);
  const auto done = recording.of_kind(FrameEventKind::segment_done);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_NEAR(done[0].time, 2.0, 1e-9) << "1 s of ramp plus 1 s held";
}

TEST(FrameSegments, StopEmptiesTheQueueAndHoldsPosition) {
  auto frame = testing::make_frame();
  ASSERT_TRUE(frame->activate({}).accepted);
  testing::run_segments(
      *frame, {testing::ramp(ControlMode::load, 3000.0, 1000.0), testing::hold(ControlMode::load, 10.0)});
  Recording recording;
  testing::run_for(*frame, 1.0, recording);
  ASSERT_TRUE(frame->stop().accepted);
  testing::run_for(*frame, 0.5, recording);
  const auto done = recording.of_kind(FrameEventKind::segment_done);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(done[0].segment_end, SegmentEnd::stopped);
  EXPECT_TRUE(frame->idle());
  EXPECT_EQ(frame->mode(), ControlMode::position);
  const auto after = recording.between(1.1, 1.5);
  EXPECT_NEAR(after.front().position, after.back().position, 0.5e-6);
}

TEST(FrameSegments, CommandsAreRejectedWithReasons) {
  auto frame = testing::make_frame();
  EXPECT_FALSE(frame->queue(testing::hold(ControlMode::position, 1.0)).accepted) << "not active";
  ASSERT_TRUE(frame->activate({}).accepted);
  EXPECT_FALSE(frame->activate({}).accepted);
  const auto empty = frame->start();
  EXPECT_FALSE(empty.accepted);
  EXPECT_FALSE(empty.reason.empty());
  const auto odd_rate = frame->queue(testing::hold(ControlMode::position, 1.0, 300.0));
  EXPECT_FALSE(odd_rate.accepted) << "300 Hz !| 1 kHz";
  // The refusal tells the operator which rates would do.
  EXPECT_NE(
      odd_rate.reason.find("stream rate 300 Hz: this frame streams at its servo rate of 1000 Hz divided by "
                           "a whole number (1000, 500, 333.333, 250, 200, ... Hz)"),
      std::string::npos)
      << odd_rate.reason;
  EXPECT_FALSE(frame->queue(testing::ramp(ControlMode::load, 100.0, 0.0)).accepted) << "zero rate";
  EXPECT_FALSE(frame->queue(testing::sine(ControlMode::load, 100.0, 10.0, 0.0, 1)).accepted)
      << "no frequency";
  const auto too_fast = frame->queue(testing::sine(ControlMode::load, 100.0, 10.0, 101.0, 1));
  EXPECT_FALSE(too_fast.accepted);
  EXPECT_NE(
      too_fast.reason.find("frequency 101 Hz: this frame's servo loop (1000 Hz) runs sines of more than 0 "
                           "and at most 100 Hz"),
      std::string::npos)
      << too_fast.reason;
  EXPECT_TRUE(frame->queue(testing::sine(ControlMode::load, 100.0, 10.0, 100.0, 1)).accepted);
  auto many_ends = testing::hold(ControlMode::position, 1.0);
  many_ends.until.assign(frame::max_until_conditions + 1,
                         {frame::Channel::load, frame::Comparison::greater_equal, 1000.0});
  const auto refused = frame->queue(many_ends);
  EXPECT_FALSE(refused.accepted);
  EXPECT_NE(refused.reason.find("17 end conditions, more than the 16"), std::string::npos) << refused.reason;
  many_ends.until.pop_back();
  EXPECT_TRUE(frame->queue(many_ends).accepted);
  EXPECT_FALSE(frame->resume().accepted);
  EXPECT_TRUE(frame->deactivate().accepted);
  EXPECT_FALSE(frame->start().accepted);
}

TEST(FrameSegments, BadParametersThrowAtConstruction) {
  FrameParameters parameters;
  parameters.max_speed = -1.0;
  try {
    testing::make_frame("elastic", 1, parameters);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("max_speed"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace pressrig::sim
