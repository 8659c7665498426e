// The sample stream (rates, sequence numbers, frame time, tags) and determinism.
#include <gtest/gtest.h>

#include <cmath>

#include "frame_test_support.hpp"

namespace pressrig::sim {
namespace {

using frame::ControlMode;
using testing::Recording;

Recording scripted_run(std::uint64_t seed) {
  auto frame = testing::make_frame("granular", seed);
  EXPECT_TRUE(frame->activate({}).accepted);
  testing::run_segments(*frame, {testing::ramp(ControlMode::load, 1000.0, 2000.0, 100.0, 1),
                                 testing::sine(ControlMode::load, 1000.0, 1000.0, 1.0, 2, 1000.0, 2),
                                 testing::hold(ControlMode::strain, 0.5, 20.0, 3)});
  Recording recording;
  // Advance in uneven chunks, as a driver polling at odd moments would.
  for (double until : {0.0137, 0.5, 0.5001, 1.23, 2.0, 3.3}) frame->advance(until, recording.samples, recording.events);
  return recording;
}

TEST(FrameStream, SequenceIsConsecutiveAndRatesFollowTheSegment) {
  const auto recording = scripted_run(1);
  ASSERT_FALSE(recording.samples.empty());
  for (std::size_t i = 0; i < recording.samples.size(); ++i) ASSERT_EQ(recording.samples[i].sequence, i);
  for (std::size_t i = 1; i < recording.samples.size(); ++i)
    ASSERT_GT(recording.samples[i].time, recording.samples[i - 1].time);

  const auto spacing = [&](std::uint32_t tag) {
    double last = -1.0;
    double smallest = 1e9, largest = 0.0;
    for (const auto& s : recording.samples) {
      if (s.tag != tag) continue;
      if (last >= 0.0) smallest = std::min(smallest, s.time - last), largest = std::max(largest, s.time - last);
      last = s.time;
    }
    return std::pair{smallest, largest};
  };
  const auto ramp = spacing(1);
  EXPECT_NEAR(ramp.first, 0.01, 1e-9);
  EXPECT_NEAR(ramp.second, 0.01, 1e-9);
  const auto sine = spacing(2);
  EXPECT_NEAR(sine.first, 0.001, 1e-9);
  EXPECT_NEAR(sine.second, 0.001, 1e-9);
  const auto hold = spacing(3);
  EXPECT_NEAR(hold.first, 0.05, 1e-9);
  EXPECT_NEAR(hold.second, 0.05, 1e-9);
  // Frame time is whole servo ticks.
  for (const auto& s : recording.samples) ASSERT_NEAR(s.time * 1000.0, std::round(s.time * 1000.0), 1e-6);
  EXPECT_EQ(recording.samples.back().mode, ControlMode::strain);
}

TEST(FrameStream, StreamStopsWhenDeactivatedAndRestartsFromZero) {
  auto frame = testing::make_frame();
  ASSERT_TRUE(frame->activate({}).accepted);
  Recording first;
  testing::run_for(*frame, 0.5, first);
  EXPECT_EQ(first.samples.size(), 50u) << "default 100 Hz before any segment";
  ASSERT_TRUE(frame->deactivate().accepted);
  Recording silent;
  testing::run_for(*frame, 0.5, silent);
  EXPECT_TRUE(silent.samples.empty());
  ASSERT_TRUE(frame->activate({}).accepted);
  EXPECT_EQ(frame->time(), 0.0);
  Recording second;
  testing::run_for(*frame, 0.1, second);
  ASSERT_FALSE(second.samples.empty());
  EXPECT_EQ(second.samples.front().sequence, 0u);
  EXPECT_NEAR(second.samples.front().time, 0.01, 1e-12);
}

bool identical(const frame::Sample& a, const frame::Sample& b) {
  return a.sequence == b.sequence && a.time == b.time && a.position == b.position && a.load == b.load &&
         a.strain == b.strain && a.setpoint == b.setpoint && a.mode == b.mode && a.tag == b.tag;
}

TEST(FrameStream, SameSeedGivesBitIdenticalSamples) {
  const auto a = scripted_run(42);
  const auto b = scripted_run(42);
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (std::size_t i = 0; i < a.samples.size(); ++i) ASSERT_TRUE(identical(a.samples[i], b.samples[i])) << i;
  ASSERT_EQ(a.events.size(), b.events.size());
  for (std::size_t i = 0; i < a.events.size(); ++i) {
    EXPECT_EQ(a.events[i].kind, b.events[i].kind);
    EXPECT_EQ(a.events[i].time, b.events[i].time);
  }
}

TEST(FrameStream, ChunkingOfAdvanceDoesNotChangeTheSamples) {
  const auto chunked = scripted_run(5);
  auto frame = testing::make_frame("granular", 5);
  ASSERT_TRUE(frame->activate({}).accepted);
  testing::run_segments(*frame, {testing::ramp(ControlMode::load, 1000.0, 2000.0, 100.0, 1),
                                 testing::sine(ControlMode::load, 1000.0, 1000.0, 1.0, 2, 1000.0, 2),
                                 testing::hold(ControlMode::strain, 0.5, 20.0, 3)});
  Recording whole;
  frame->advance(3.3, whole.samples, whole.events);
  ASSERT_EQ(chunked.samples.size(), whole.samples.size());
  for (std::size_t i = 0; i < whole.samples.size(); ++i)
    ASSERT_TRUE(identical(chunked.samples[i], whole.samples[i])) << i;
}

TEST(FrameStream, DifferentSeedGivesDifferentNoise) {
  const auto a = scripted_run(1);
  const auto b = scripted_run(2);
  ASSERT_EQ(a.samples.size(), b.samples.size());
  std::size_t differing = 0;
  double mean_difference = 0.0;
  for (std::size_t i = 0; i < a.samples.size(); ++i) {
    if (a.samples[i].load != b.samples[i].load) ++differing;
    mean_difference += a.samples[i].load - b.samples[i].load;
  }
  EXPECT_GT(differing, a.samples.size() * 9 / 10);
  EXPECT_LT(std::abs(mean_difference / a.samples.size()), 1.0) << "only the noise differs, not the physics";
}

TEST(FrameStream, IdentityDescribesTheFrame) {
  auto frame = testing::make_frame("granular", 18446744073709551557ULL);
  const auto& identity = frame->identity();
  EXPECT_EQ(identity.load_capacity, 300e3);
  EXPECT_EQ(identity.stroke, 0.1);
  EXPECT_GE(identity.max_speed, 1e-3) << "faster than the paper's 0.75 mm/s step";
  EXPECT_EQ(identity.servo_rate, 1000.0);
  EXPECT_NE(identity.model.find("granular"), std::string::npos);
  // A host on the wire records the identity, not its own --seed: the seed must be in it, whole, and the
  // model must fit the 60 characters the wire carries.
  EXPECT_NE(identity.model.find("seed 18446744073709551557"), std::string::npos) << identity.model;
  EXPECT_LE(identity.model.size(), 60u) << identity.model;
}

}  // namespace
}  // namespace pressrig::sim
