#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <set>
#include <sstream>
#include <string>

#include "cli/commands.hpp"
#include "cli/exit_codes.hpp"
#include "protocol/load_protocol.hpp"

namespace {

using namespace pressrig::protocol;
using pressrig::frame::ControlMode;
using pressrig::frame::SegmentKind;

std::string shipped(const std::string& name) { return std::string(PRESSRIG_SOURCE_DIR) + "/protocols/" + name; }

TEST(ShippedProtocols, EveryFileValidates) {
  std::size_t count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(std::string(PRESSRIG_SOURCE_DIR) + "/protocols")) {
    if (entry.path().extension() != ".json") continue;
    ++count;
    std::ostringstream out, err;
    EXPECT_EQ(pressrig::cli::validate_command({entry.path().string()}, out, err), pressrig::cli::exit_ok)
        << entry.path() << "\n"
        << err.str();
    EXPECT_NE(out.str().find("valid"), std::string::npos);
  }
  EXPECT_GE(count, 5u);
}

TEST(ShippedProtocols, CompactionLadderIsThePapersProcedure) {
  const auto plan = load_protocol(shipped("compaction-ladder.json"));
  const double area = plan.sample.area();
  const double means[] = {0.5, 1, 1.5, 2, 2.5, 3, 3.5, 4, 3, 2, 1, 0.5, 1, 2, 3, 4};
  ASSERT_EQ(plan.stages.size(), 16u * 4u);
  for (std::size_t rung = 0; rung < 16; ++rung) {
    const auto& approach = plan.stages[4 * rung];
    const auto& oscillate = plan.stages[4 * rung + 1];
    EXPECT_EQ(oscillate.name, "ladder[" + std::to_string(rung) + "]/oscillate");
    EXPECT_EQ(approach.segment.mode, ControlMode::position);
    EXPECT_NEAR(approach.segment.rate, 0.1e-3 / 60, 1e-15);
    EXPECT_NEAR(approach.segment.until.at(0).threshold, means[rung] * 1e6 * area, 1e-6);
    EXPECT_EQ(oscillate.segment.kind, SegmentKind::sine);
    EXPECT_EQ(oscillate.segment.mode, ControlMode::load);
    EXPECT_NEAR(oscillate.segment.mean, means[rung] * 1e6 * area, 1e-6);
    EXPECT_NEAR(oscillate.segment.amplitude, oscillate.segment.mean, 1e-9);  // between 0 and twice the mean
    EXPECT_EQ(oscillate.segment.cycles, 3600u);
    EXPECT_DOUBLE_EQ(oscillate.segment.frequency, 1.0);
    EXPECT_DOUBLE_EQ(oscillate.segment.stream_rate, 20.0);
  }
  EXPECT_GT(plan.estimated_duration, 16 * 3600.0);
  EXPECT_LT(plan.estimated_duration, 18 * 3600.0);
  EXPECT_NEAR(plan.peak_load, 8e6 * area, 1e-6);
  EXPECT_NEAR(plan.sample.volume_fraction(plan.sample.height), 0.60, 0.01);
}

TEST(ShippedProtocols, FastAndSlowRelaxationShareTheStepRelaxationStages) {
  const auto fast = load_protocol(shipped("relaxation-fast.json"));
  const auto slow = load_protocol(shipped("relaxation-slow.json"));
  ASSERT_EQ(fast.stages.size(), slow.stages.size());
  for (std::size_t i = 0; i < fast.stages.size(); ++i) EXPECT_EQ(fast.stages[i].name, slow.stages[i].name);
  // approach, jam, release, settle, step, relax, unload
  const auto& fast_step = fast.stages[4].segment;
  const auto& slow_step = slow.stages[4].segment;
  EXPECT_EQ(fast_step.mode, ControlMode::strain);
  EXPECT_TRUE(fast_step.target_is_relative);
  EXPECT_DOUBLE_EQ(fast_step.target, 1.76e-3);
  EXPECT_DOUBLE_EQ(fast_step.rate, 9.8e-3);
  EXPECT_DOUBLE_EQ(slow_step.target, 1.43e-3);
  EXPECT_DOUBLE_EQ(slow_step.rate, 6.6e-5);
  EXPECT_NEAR(fast.stages[4].estimated_duration, 0.18, 0.01);
  EXPECT_NEAR(slow.stages[4].estimated_duration, 21.6, 0.2);
  EXPECT_TRUE(fast.stages[5].acquisition.log_spaced);
  EXPECT_EQ(fast.stages[5].segment.mode, ControlMode::strain);
  EXPECT_DOUBLE_EQ(fast.stages[5].segment.duration, 1000.0);
  EXPECT_EQ(fast.stages[3].segment.mode, ControlMode::load);  // the settling hold
  // Jammed as the ladder's top rung is (0 to 8 MPa at 1 Hz, 3600 cycles), then released to the confining
  // pressure.
  const double area = fast.sample.area();
  EXPECT_NEAR(fast.stages[0].segment.until.at(0).threshold, 4e6 * area, 1e-6);
  const auto& jam = fast.stages[1].segment;
  EXPECT_EQ(jam.kind, pressrig::frame::SegmentKind::sine);
  EXPECT_NEAR(jam.mean, 4e6 * area, 1e-6);
  EXPECT_NEAR(jam.amplitude, 4e6 * area, 1e-6);
  EXPECT_DOUBLE_EQ(jam.frequency, 1.0);
  EXPECT_EQ(jam.cycles, 3600u);
  EXPECT_NEAR(fast.stages[2].segment.target, 4e6 * area, 1e-6);
}

TEST(ShippedProtocols, ConfiningPressureIsAParameter) {
  for (const double megapascals : {0.1, 1.0, 4.0}) {
    LoadOptions options;
    options.parameters["confining"] = std::to_string(megapascals) + " MPa";
    const auto plan = load_protocol(shipped("relaxation-slow.json"), options);
    EXPECT_NEAR(plan.stages[2].segment.target, megapascals * 1e6 * plan.sample.area(), 1e-6);
  }
}

TEST(ShippedProtocols, SmokeIsShortAndUsesEveryKindAndSeveralControls) {
  const auto plan = load_protocol(shipped("smoke.json"));
  std::set<StageKind> kinds;
  std::set<StageControl> controls;
  double worst_case = 0.0;
  for (const auto& stage : plan.stages) {
    kinds.insert(stage.kind);
    controls.insert(stage.control);
    ASSERT_TRUE(std::isfinite(stage.estimated_duration) || std::isfinite(stage.segment.duration)) << stage.name;
    worst_case += std::isfinite(stage.segment.duration) ? stage.segment.duration : stage.estimated_duration;
  }
  EXPECT_EQ(kinds.size(), 4u);
  EXPECT_GE(controls.size(), 3u);
  EXPECT_LT(worst_case, 30.0);
}

}  // namespace
