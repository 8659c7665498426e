// Compaction seen through the frame: load-controlled 1 Hz cycling between 0 and 2 kN (0-1 MPa on the cup),
// the paper's compaction stage shortened to 300 cycles.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "frame_test_support.hpp"

namespace pressrig::sim {
namespace {

using frame::ControlMode;
using testing::Recording;

TEST(FrameCompaction, CycleAveragedStrainGrowsLogarithmically) {
  auto frame = testing::make_frame("granular");
  ASSERT_TRUE(frame->activate({}).accepted);
  constexpr int cycles = 300;
  testing::run_segments(*frame, {testing::ramp(ControlMode::load, 1013.0, 200.0, 20.0),
                                 testing::sine(ControlMode::load, 1013.0, 1013.0, 1.0, cycles, 20.0)});
  Recording recording;
  testing::run_for(*frame, 6.0 + cycles, recording);
  const auto done = recording.of_kind(frame::FrameEventKind::segment_done);
  ASSERT_EQ(done.size(), 2u);
  EXPECT_EQ(done[1].segment_end, frame::SegmentEnd::cycles);

  // Window average over each cycle (20 samples): the height falls as this strain grows.
  const double start = done[0].time;
  std::vector<double> averaged(cycles, 0.0);
  for (const auto& s : recording.between(start, start + cycles)) {
    const auto cycle = static_cast<std::size_t>(std::ceil(s.time - start)) - 1;
    if (cycle < averaged.size()) averaged[cycle] += s.strain / 20.0;
  }
  for (int n = 1; n < cycles; ++n) EXPECT_GT(averaged[n], averaged[n - 1] - 2e-7) << n;
  // Equal steps per decade at long times, and larger ones per e-fold at first.
  const double decade_late = averaged[299] - averaged[29];
  const double decade_mid = averaged[29] - averaged[2];
  EXPECT_GT(decade_late, 0.0);
  EXPECT_NEAR(decade_late / std::log(10.0), 1e-3, 0.25e-3) << "the law's e_c (measured 1.18e-3)";
  // Faster than the logarithm at first (measured 1.22), though not by much: each decade grows by nearly e_c.
  EXPECT_GT(decade_mid / decade_late, 1.05);
  EXPECT_LT(decade_mid / decade_late, 1.5);
  // A pure logarithm makes the first cycle's gain ln(1.5 / 0.5) / ln(299.5 / 298.5) = 330 times the last's
  // (cycle averages at the cycles' centres); the fast start makes it more (measured 570).
  const double first_cycle_gain = averaged[1] - averaged[0];
  EXPECT_GT(first_cycle_gain, (averaged[299] - averaged[298]) * 400.0);
  // The specimen is denser now.
  EXPECT_GT(frame->specimen().volume_fraction(), 0.6);
}

// The extensometer is on the specimen: when the crosshead lifts the platen off a compacted packing, the strain
// reads the packing's permanent set, not the gap above it (a 2 mm lift read as -2.6 % until 2026-12-24), and
// the volume fraction is that of its rest height.
TEST(FrameCompaction, APlatenLiftedOffThePackingLeavesItsStrainAtItsPermanentSet) {
  auto frame = testing::make_frame("granular");
  ASSERT_TRUE(frame->activate({}).accepted);
  testing::run_segments(*frame, {testing::ramp(ControlMode::position, 1e-3, 1e-3, 100.0, 1),
                                 testing::ramp(ControlMode::position, -2e-3, 1e-3, 100.0, 2)});
  Recording recording;
  testing::run_for(*frame, 5.0, recording);
  ASSERT_EQ(recording.of_kind(frame::FrameEventKind::segment_done).size(), 2u);
  const double fill = testing::paper_cup().height;
  const double permanent = 1.0 - frame->specimen().rest_height() / fill;
  ASSERT_GT(permanent, 1e-6) << "the 1 mm compression compacted it";
  const frame::Sample& last = recording.samples.back();
  EXPECT_NEAR(last.position, -2e-3, 1e-6);
  EXPECT_NEAR(last.load, 0.0, 5.0);
  EXPECT_NEAR(last.strain, permanent, 1e-6) << "the platen is 2 mm above the fill height";
  for (const frame::Sample& s : recording.samples) EXPECT_GT(s.strain, -1e-6) << "at " << s.time << " s";
  EXPECT_DOUBLE_EQ(frame->specimen().height(), frame->specimen().rest_height());
  EXPECT_NEAR(frame->specimen().volume_fraction(), 0.6 / (1.0 - permanent), 1e-9);
}

// Strain control below the permanent set lifts the platen off and holds it where the load train's compression
// is that strain, as it did before the strain channel read the specimen: on the specimen's reading, which
// stays at the set, the servo ran the crosshead to the stroke limit (review, 2026-12-24).
TEST(FrameCompaction, StrainControlBelowThePermanentSetHoldsThePlatenAboveThePacking) {
  auto frame = testing::make_frame("granular");
  ASSERT_TRUE(frame->activate({}).accepted);
  testing::run_segments(*frame, {testing::ramp(ControlMode::position, 1e-3, 1e-3, 100.0, 1),
                                 testing::ramp(ControlMode::strain, -1e-3, 2e-2, 100.0, 2),
                                 testing::hold(ControlMode::strain, 1.0, 100.0, 3)});
  Recording recording;
  testing::run_for(*frame, 6.0, recording);
  const auto done = recording.of_kind(frame::FrameEventKind::segment_done);
  ASSERT_EQ(done.size(), 3u);
  EXPECT_EQ(done[1].segment_end, frame::SegmentEnd::target_reached);
  const double fill = testing::paper_cup().height;
  const double permanent = 1.0 - frame->specimen().rest_height() / fill;
  const frame::Sample& last = recording.samples.back();
  EXPECT_NEAR(last.position, -1e-3 * fill, 2e-6) << "the crosshead stands 76 um above the fill height";
  EXPECT_NEAR(last.strain, permanent, 1e-6) << "the packing keeps its set";
  EXPECT_NEAR(last.load, 0.0, 5.0);
}

// Regression: a fresh packing brought into contact quickly (0.2 mm/s to 1 MPa) and then stepped in strain
// (1e-3 at the press's fastest 9.8e-3 1/s) is loaded past its stress history, where the compaction feedback
// Y' de_p/dxi is ~5. With the compaction fed the previous tick's stress the load oscillated, outgrew the play
// and collapsed to ~0 N within 10 ms of a compressive step, and strain control then retracted the crosshead.
TEST(FrameCompaction, StrainStepOnAFreshPackingLoadsItMonotonically) {
  auto frame = testing::make_frame("granular");
  ASSERT_TRUE(frame->activate({}).accepted);
  auto contact = testing::ramp(ControlMode::position, 0.0, 0.2e-3, 1000.0, 1);
  contact.target = frame::no_value;
  contact.until.push_back({frame::Channel::load, frame::Comparison::greater_equal, 2027.0});
  auto step = testing::ramp(ControlMode::strain, 1e-3, 9.8e-3, 1000.0, 2);
  step.kind = frame::SegmentKind::step;
  step.target_is_relative = true;
  testing::run_segments(*frame, {contact, step, testing::hold(ControlMode::strain, 0.5, 1000.0, 3)});
  Recording recording;
  testing::run_for(*frame, 2.0, recording);
  ASSERT_EQ(recording.of_kind(frame::FrameEventKind::segment_done).size(), 3u);

  double before = 0.0, lowest = 1e300, highest_position = 0.0, after = 0.0, off = 0.0, retraction = 0.0;
  for (const auto& s : recording.samples) {
    if (s.tag == 1) before = s.load;
    if (s.tag != 2) continue;
    lowest = std::min(lowest, s.load);
    highest_position = std::max(highest_position, s.position);
    retraction = std::max(retraction, highest_position - s.position);
    after = s.load;
    off = std::max(off, std::abs(s.strain - s.setpoint));
  }
  ASSERT_GT(before, 2000.0);
  EXPECT_GT(lowest, before - 20.0) << "the load must not drop during a compressive step";
  EXPECT_GT(after, before + 100.0);
  EXPECT_LT(retraction, 1e-6) << "the crosshead must not retract";
  EXPECT_LT(off, 1e-4) << "strain follows its setpoint";
}

// Regression: a slow unloading in strain control (1e-5 1/s after a ramp to 1.5e-3) of a fresh packing. With
// unloading travel driving the irreversible compaction too, its feedback (less stress, more compaction, less
// stress) had a gain of ~5: the load fell from 1679 N to 0.1 N within 15 ms, 3 s into the unloading.
TEST(FrameCompaction, SlowStrainUnloadingOfAFreshPackingLowersTheLoadSmoothly) {
  auto frame = testing::make_frame("granular");
  ASSERT_TRUE(frame->activate({}).accepted);
  auto unload = testing::ramp(ControlMode::strain, 0.0, -1e-5, 1000.0, 2);
  unload.duration = 3.0;
  testing::run_segments(*frame, {testing::ramp(ControlMode::strain, 1.5e-3, 1e-4, 1000.0, 1), unload});
  Recording recording;
  testing::run_for(*frame, 19.0, recording);
  ASSERT_EQ(recording.of_kind(frame::FrameEventKind::segment_done).size(), 2u);
  double peak = 0.0, last = 0.0, steepest_fall = 0.0, previous = -1.0;
  for (const auto& s : recording.samples) {
    if (s.tag != 2) continue;
    peak = std::max(peak, s.load);
    if (previous >= 0.0) steepest_fall = std::max(steepest_fall, previous - s.load);
    previous = last = s.load;
  }
  ASSERT_GT(peak, 1000.0);
  EXPECT_GT(last, 0.8 * peak) << "3e-5 of strain off 1.5e-3 unloads a few percent of the load, not all of it";
  EXPECT_LT(steepest_fall, 10.0) << "per 1 ms sample";
}

}  // namespace
}  // namespace pressrig::sim
