// The operator's pause (RunEngine::run's pause flag): the press holds the running stage, the run goes on
// recording and supervising, and the stage finishes after the pause; an abort or a refusal ends it safely.
#include <gtest/gtest.h>
#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>

#include "drivers/sim_press.hpp"
#include "engine/run_engine.hpp"
#include "protocol/load_protocol.hpp"
#include "scripted_press.hpp"

namespace pressrig {
namespace {

using record::EndStatus;
using record::EventKind;

// 1 mm at 0.05 mm/s: 20 s of ramp on the elastic specimen, well inside its limits.
const char* ramp_protocol = R"({"format": "pressrig-protocol/1", "name": "pause",
  "sample": {"cup_diameter": "5.08 cm", "height": "7.62 cm"},
  "limits": {"max_load": "50 kN", "max_stroke": "10 mm", "max_rate": "120 mm/min"},
  "acquisition": {"rate": "100 Hz"},
  "stages": [{"name": "ramp", "kind": "ramp", "control": "position", "to": "1 mm", "rate": "0.05 mm/s"}]})";

struct Controls : engine::RunObserver {
  std::atomic<bool> abort{false};
  std::atomic<bool> pause{false};
  std::vector<record::RecordedSample> samples;
  std::vector<record::RunEvent> events;
  std::function<void(const record::RecordedSample&)> at_sample;

  void on_sample(const record::RecordedSample& s) override {
    samples.push_back(s);
    if (at_sample) at_sample(s);
  }
  void on_event(const record::RunEvent& e) override { events.push_back(e); }
  void on_progress(const engine::RunProgress& p) override {
    if (p.paused && p.stage_name.find("safe ending") != std::string::npos) paused_in_safe_ending = true;
  }
  bool paused_in_safe_ending = false;
  const record::RunEvent* first(EventKind kind) const {
    const auto found =
        std::find_if(events.begin(), events.end(), [&](const auto& e) { return e.kind == kind; });
    return found == events.end() ? nullptr : &*found;
  }
  std::size_t count(EventKind kind) const {
    return std::count_if(events.begin(), events.end(), [&](const auto& e) { return e.kind == kind; });
  }
};

std::shared_ptr<spdlog::logger> quiet_logger() {
  return std::make_shared<spdlog::logger>("test", std::make_shared<spdlog::sinks::null_sink_mt>());
}

engine::RunOutcome run_on_sim(Controls& controls) {
  const auto plan = protocol::load_protocol_text(ramp_protocol, "pause.json");
  SimPressOptions options;
  options.specimen_model = "elastic";
  SimPress press(options);
  engine::EngineOptions engine_options;
  engine_options.paused_poll_interval = std::chrono::milliseconds(1);
  engine::RunEngine engine(plan, press, quiet_logger(), engine_options);
  engine.add_observer(controls);
  return engine.run(controls.abort, &controls.pause);
}

TEST(EnginePause, ThePressHoldsTheStageAndTheStageFinishesAfterTheResume) {
  Controls controls;
  controls.at_sample = [&](const record::RecordedSample& s) {
    if (s.time >= 5.0 && !controls.first(EventKind::pause)) controls.pause = true;
    if (const record::RunEvent* paused = controls.first(EventKind::pause);
        paused && s.time >= paused->time + 3.0)
      controls.pause = false;
  };
  const auto outcome = run_on_sim(controls);
  ASSERT_EQ(outcome.status, EndStatus::completed) << outcome.message;
  ASSERT_EQ(controls.count(EventKind::pause), 1u);
  ASSERT_EQ(controls.count(EventKind::resume), 1u);
  const double paused = controls.first(EventKind::pause)->time,
               resumed = controls.first(EventKind::resume)->time;
  EXPECT_NE(controls.first(EventKind::pause)->message.find("the press holds stage 1/1 ramp"),
            std::string::npos);
  EXPECT_GE(resumed - paused, 3.0);
  // Held where it was: the crosshead did not move between the two (the frame's position noise aside), and
  // it was recorded all along.
  double low = 1.0, high = -1.0;
  std::size_t held_samples = 0;
  for (const auto& s : controls.samples)
    if (s.time > paused + 0.2 && s.time < resumed) {
      low = std::min(low, s.position);
      high = std::max(high, s.position);
      ++held_samples;
    }
  EXPECT_GT(held_samples, 250u);
  EXPECT_LT(high - low, 2e-6) << "the crosshead moved while held";
  // The ramp's own clock stood still: it ends later by the pause, at its target.
  const auto end = std::find_if(controls.events.begin(), controls.events.end(),
                                [](const auto& e) { return e.kind == EventKind::stage_end; });
  ASSERT_NE(end, controls.events.end());
  EXPECT_NEAR(end->time, 20.0 + (resumed - paused), 0.3);
  EXPECT_NEAR(controls.samples.back().position, 1e-3, 2e-5);
}

TEST(EnginePause, AnAbortDuringAPauseUnloadsFromWhereThePressHolds) {
  Controls controls;
  controls.at_sample = [&](const record::RecordedSample& s) {
    if (s.time >= 5.0) controls.pause = true;
    if (const record::RunEvent* paused = controls.first(EventKind::pause);
        paused && s.time >= paused->time + 1.0)
      controls.abort = true;
  };
  const auto outcome = run_on_sim(controls);
  EXPECT_EQ(outcome.status, EndStatus::aborted) << outcome.message;
  EXPECT_EQ(controls.count(EventKind::pause), 1u);
  EXPECT_EQ(controls.count(EventKind::resume), 0u);  // the safe ending is not resumed into
  EXPECT_FALSE(controls.paused_in_safe_ending) << "the unload is not held, nor shown PAUSED";
  EXPECT_LT(controls.samples.back().load, 10.0);  // unloaded
  EXPECT_EQ(controls.samples.back().stage, 1u);   // by the safe ending
}

// Only a press whose clock runs as fast as it is polled has its polls paced while it holds: a paced one (a
// speed of 4x) held at about 1x and then ran at 7x to catch up with its own pace.
TEST(EnginePause, OnlyAPressRunningAsFastAsItIsPolledIsPacedByTheEngine) {
  SimPressOptions full_speed;
  EXPECT_TRUE(SimPress(full_speed).runs_as_fast_as_polled());
  SimPressOptions paced;
  paced.speed = 4.0;
  EXPECT_FALSE(SimPress(paced).runs_as_fast_as_polled());
  EXPECT_FALSE(test::ScriptedPress().runs_as_fast_as_polled());
}

TEST(EnginePause, APressThatCannotHoldEndsTheRunSafely) {
  test::ScriptedPress press;
  press.hold_refused = true;
  protocol::StagePlan plan;
  plan.name = "pause";
  plan.sample.cup_diameter = 0.0508;
  plan.sample.height = 0.0762;
  plan.limits.max_load = 1e4;
  plan.limits.max_stroke = 0.05;
  protocol::PlannedStage hold;
  hold.name = "hold0";
  hold.kind = protocol::StageKind::hold;
  hold.segment.kind = frame::SegmentKind::hold;
  hold.segment.duration = 5.0;
  hold.acquisition.rate = 100.0;
  hold.estimated_duration = 5.0;
  plan.stages = {hold};
  Controls controls;
  controls.pause = true;
  engine::RunEngine engine(plan, press, quiet_logger());
  engine.add_observer(controls);
  const auto outcome = engine.run(controls.abort, &controls.pause);
  EXPECT_EQ(outcome.status, EndStatus::failed) << outcome.message;
  EXPECT_NE(
      outcome.message.find("the press did not hold stage 1/1 hold0 for the operator: cannot hold (scripted)"),
      std::string::npos)
      << outcome.message;
  EXPECT_EQ(controls.count(EventKind::pause), 0u);
  EXPECT_NE(std::find(press.commands.begin(), press.commands.end(), "stop"), press.commands.end());
}

}  // namespace
}  // namespace pressrig
