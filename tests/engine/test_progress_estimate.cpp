// The progress report's arithmetic: cycles counted from the stage's start, and the protocol time still
// planned, a lower bound once a stage ahead has no estimate.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/progress_estimate.hpp"

namespace pressrig::engine {
namespace {

protocol::PlannedStage stage_lasting(double estimate) {
  protocol::PlannedStage stage;
  stage.estimated_duration = estimate;
  return stage;
}

protocol::StagePlan plan_of(std::vector<protocol::PlannedStage> stages) {
  protocol::StagePlan plan;
  plan.sample.cup_diameter = 0.05;
  plan.sample.height = 0.07;
  plan.stages = std::move(stages);
  return plan;
}

TEST(ProgressEstimate, RemainingTimeIsWhatTheRunningStageHasLeftPlusTheStagesAfterIt) {
  const auto plan = plan_of({stage_lasting(10.0), stage_lasting(20.0), stage_lasting(5.0)});
  frame::Sample last;
  last.load = 981.0;
  const RunProgress progress = progress_at(plan, 1, 12.0, 15.5, last);
  EXPECT_DOUBLE_EQ(progress.remaining, 20.0 - 3.5 + 5.0);
  EXPECT_FALSE(progress.remaining_is_lower_bound);
  EXPECT_EQ(progress.stage_count, 3u);
  EXPECT_DOUBLE_EQ(progress.elapsed, 15.5);
  EXPECT_DOUBLE_EQ(progress.stress, 981.0 / plan.sample.area());

  // past its estimate, the running stage adds nothing rather than a negative time
  EXPECT_DOUBLE_EQ(progress_at(plan, 1, 12.0, 40.0, last).remaining, 5.0);
}

TEST(ProgressEstimate, AStageWithoutAnEstimateMakesTheRemainingTimeALowerBound) {
  const auto plan = plan_of({stage_lasting(10.0), stage_lasting(std::nan("")), stage_lasting(5.0)});
  const RunProgress progress = progress_at(plan, 0, 0.0, 4.0, frame::Sample{});
  EXPECT_DOUBLE_EQ(progress.remaining, 6.0 + 5.0);
  EXPECT_TRUE(progress.remaining_is_lower_bound);
  EXPECT_FALSE(progress_at(plan, 2, 30.0, 31.0, frame::Sample{}).remaining_is_lower_bound);
}

TEST(ProgressEstimate, ACycleStageCountsWholeCyclesUpToItsCount) {
  protocol::PlannedStage cycle = stage_lasting(10.0);
  cycle.segment.kind = frame::SegmentKind::sine;
  cycle.segment.frequency = 2.0;
  cycle.segment.cycles = 20;
  const auto plan = plan_of({cycle});
  EXPECT_EQ(progress_at(plan, 0, 1.0, 4.3, frame::Sample{}).cycle, 6u);
  EXPECT_EQ(progress_at(plan, 0, 1.0, 4.3, frame::Sample{}).cycle_count, 20u);
  EXPECT_EQ(progress_at(plan, 0, 1.0, 30.0, frame::Sample{}).cycle, 20u);
}

TEST(ProgressEstimate, TheSafeEndingHasNoEstimate) {
  const auto plan = plan_of({stage_lasting(10.0)});
  const RunProgress progress = progress_at(plan, 1, 3.0, 4.0, frame::Sample{});
  EXPECT_DOUBLE_EQ(progress.remaining, 0.0);
  EXPECT_EQ(progress.cycle_count, 0u);
}

}  // namespace
}  // namespace pressrig::engine
