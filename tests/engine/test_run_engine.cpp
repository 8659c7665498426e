// The run engine against a scripted press: stage sequencing, acquisition, safe endings and failures.
#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <cmath>

#include "engine/run_engine.hpp"
#include "scripted_press.hpp"

namespace pressrig {
namespace {

using record::EndStatus;
using record::EventKind;

struct CollectingObserver : engine::RunObserver {
  std::vector<record::RecordedSample> samples;
  std::vector<record::RunEvent> events;
  std::vector<engine::RunProgress> progress;
  std::function<void(const record::RecordedSample&)> on_each_sample;
  std::function<void(const record::RunEvent&)> on_each_event;

  void on_sample(const record::RecordedSample& sample) override {
    samples.push_back(sample);
    if (on_each_sample) on_each_sample(sample);
  }
  void on_event(const record::RunEvent& event) override {
    events.push_back(event);
    if (on_each_event) on_each_event(event);
  }
  void on_progress(const engine::RunProgress& p) override { progress.push_back(p); }

  std::size_t count(EventKind kind) const {
    return std::count_if(events.begin(), events.end(), [&](const auto& e) { return e.kind == kind; });
  }
};

protocol::PlannedStage hold_stage(std::uint32_t index, double duration, double rate = 100.0) {
  protocol::PlannedStage stage;
  stage.index = index;
  stage.name = "hold" + std::to_string(index);
  stage.kind = protocol::StageKind::hold;
  stage.segment.kind = frame::SegmentKind::hold;
  stage.segment.duration = duration;
  stage.segment.stream_rate = rate;
  stage.segment.tag = index;
  stage.acquisition.rate = rate;
  stage.estimated_duration = duration;
  return stage;
}

protocol::StagePlan plan_of(std::vector<protocol::PlannedStage> stages, double max_load = 1e4) {
  protocol::StagePlan plan;
  plan.name = "engine test";
  plan.sample.cup_diameter = 0.0508;
  plan.sample.height = 0.0762;
  plan.limits.max_load = max_load;
  plan.limits.max_stroke = 0.05;
  plan.stages = std::move(stages);
  return plan;
}

std::shared_ptr<spdlog::logger> test_logger(std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt>& sink) {
  sink = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(64);
  auto logger = std::make_shared<spdlog::logger>("engine-test", sink);
  logger->set_level(spdlog::level::debug);
  return logger;
}

struct EngineFixture : ::testing::Test {
  test::ScriptedPress press;
  CollectingObserver observer;
  std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> sink;
  std::atomic<bool> abort_flag{false};

  engine::EngineOptions options;

  engine::RunOutcome run(const protocol::StagePlan& plan) {
    engine::RunEngine engine(plan, press, test_logger(sink), options);
    engine.add_observer(observer);
    return engine.run(abort_flag);
  }

  bool queued_unload() const {
    return std::any_of(press.queued.begin(), press.queued.end(), [](const frame::Segment& s) {
      return s.kind == frame::SegmentKind::ramp && s.target_is_relative && s.target < 0 && !s.until.empty() &&
             s.until[0].channel == frame::Channel::load && s.until[0].comparison == frame::Comparison::less_equal;
    });
  }
};

TEST_F(EngineFixture, RunsEveryStageInOrderAndCompletes) {
  const auto plan = plan_of({hold_stage(0, 1.0), hold_stage(1, 2.0), hold_stage(2, 0.5)});
  const auto outcome = run(plan);

  EXPECT_EQ(outcome.status, EndStatus::completed) << outcome.message;
  EXPECT_EQ(outcome.stages_completed, 3u);
  EXPECT_EQ(observer.count(EventKind::stage_start), 3u);
  EXPECT_EQ(observer.count(EventKind::stage_end), 3u);
  EXPECT_EQ(observer.events.front().kind, EventKind::run_start);
  EXPECT_EQ(observer.events.back().kind, EventKind::run_end);
  // 100 Hz for 3.5 s of frame time.
  EXPECT_NEAR(static_cast<double>(observer.samples.size()), 350.0, 3.0);
  EXPECT_NEAR(outcome.frame_time, 3.5, 0.02);
  // Stage tags never go backwards and the stress is load over the cup area.
  for (std::size_t i = 1; i < observer.samples.size(); ++i) {
    EXPECT_GE(observer.samples[i].stage, observer.samples[i - 1].stage);
    EXPECT_GT(observer.samples[i].time, observer.samples[i - 1].time);
  }
  const double area = M_PI * 0.0508 * 0.0508 / 4;
  EXPECT_NEAR(observer.samples[10].stress, 100.0 / area, 1e-6);

  const std::vector<std::string> expected_start = {"configure", "activate", "queue hold 0", "queue hold 1",
                                                   "queue hold 2", "start"};
  ASSERT_GE(press.commands.size(), expected_start.size());
  EXPECT_TRUE(std::equal(expected_start.begin(), expected_start.end(), press.commands.begin()));
  EXPECT_EQ(press.commands.back(), "deactivate");
  EXPECT_FALSE(queued_unload());
}

TEST_F(EngineFixture, ArmsFrameDetectorsFromTheSoftwareLimits) {
  run(plan_of({hold_stage(0, 0.2)}, 2000.0));
  ASSERT_FALSE(press.detectors.empty());
  const auto& load = press.detectors.front();
  EXPECT_EQ(load.channel, frame::Channel::load);
  EXPECT_GT(load.upper, 2000.0);
  EXPECT_LT(load.upper, 2200.0);
  EXPECT_EQ(load.action, frame::LimitAction::unload);
}

TEST_F(EngineFixture, SoftwareLimitTripEndsSafelyAndIsRecorded) {
  press.load_at = [](double t) { return 100.0 + 40.0 * t; };  // crosses 150 N at 1.25 s
  const auto outcome = run(plan_of({hold_stage(0, 5.0), hold_stage(1, 5.0)}, 150.0));

  EXPECT_EQ(outcome.status, EndStatus::limit_tripped);
  EXPECT_NE(outcome.message.find("load"), std::string::npos) << outcome.message;
  EXPECT_EQ(observer.count(EventKind::limit_trip), 1u);
  const auto trip = std::find_if(observer.events.begin(), observer.events.end(),
                                 [](const auto& e) { return e.kind == EventKind::limit_trip; });
  EXPECT_NEAR(trip->time, 1.25, 0.02);
  EXPECT_TRUE(queued_unload());
  EXPECT_NE(std::find(press.commands.begin(), press.commands.end(), "stop"), press.commands.end());
  EXPECT_EQ(press.commands.back(), "deactivate");
  // The safe ending's samples are kept and tagged one past the last stage.
  EXPECT_EQ(observer.samples.back().stage, 2u);
}

TEST_F(EngineFixture, FrameLimitTripEndsSafely) {
  press.frame_limit_trip_at = 0.7;
  const auto outcome = run(plan_of({hold_stage(0, 5.0)}));
  EXPECT_EQ(outcome.status, EndStatus::limit_tripped);
  EXPECT_NE(outcome.message.find("frame limit detector"), std::string::npos) << outcome.message;
  EXPECT_TRUE(queued_unload());
}

// The frame held because the host went quiet (a paused process); the event shows the link carries again, so
// the run fails with the specimen unloaded rather than left where the frame held it.
TEST_F(EngineFixture, AWatchdogHoldFailsTheRunAndUnloads) {
  press.watchdog_at = 0.7;
  const auto outcome = run(plan_of({hold_stage(0, 5.0)}));
  EXPECT_EQ(outcome.status, EndStatus::failed);
  EXPECT_NE(outcome.message.find("the frame reported watchdog: no line from the host"), std::string::npos)
      << outcome.message;
  EXPECT_EQ(observer.count(EventKind::press_event), 1u);
  EXPECT_TRUE(queued_unload());
}

// Held during the safe ending, a frame would hold the unload for ever (a held segment does not end): the run
// fails at once instead, saying so, rather than waiting on an unload that cannot finish.
TEST_F(EngineFixture, AWatchdogHoldDuringTheSafeEndingFailsTheRunAtOnce) {
  press.frame_limit_trip_at = 0.7;
  press.watchdog_at = 0.9;
  const auto outcome = run(plan_of({hold_stage(0, 5.0)}));
  EXPECT_EQ(outcome.status, EndStatus::failed);
  EXPECT_NE(outcome.message.find("frame limit detector"), std::string::npos) << outcome.message;  // first
  EXPECT_NE(outcome.message.find("the frame reported watchdog"), std::string::npos) << outcome.message;
  EXPECT_NE(outcome.message.find("during the safe ending"), std::string::npos) << outcome.message;
  EXPECT_LT(outcome.frame_time, 1.5);
}

TEST_F(EngineFixture, OperatorAbortTakesTheSameSafeEnding) {
  observer.on_each_sample = [&](const record::RecordedSample& s) {
    if (s.time > 0.8) abort_flag = true;
  };
  const auto outcome = run(plan_of({hold_stage(0, 5.0), hold_stage(1, 5.0)}));
  EXPECT_EQ(outcome.status, EndStatus::aborted);
  EXPECT_EQ(observer.count(EventKind::abort), 1u);
  EXPECT_TRUE(queued_unload());
  // Acted on at the first poll after the flag (a poll hands over 0.5 s), not at the stage's end at 5 s; the
  // second stage never began.
  const auto abort = std::find_if(observer.events.begin(), observer.events.end(),
                                  [](const auto& e) { return e.kind == EventKind::abort; });
  ASSERT_NE(abort, observer.events.end());
  EXPECT_GT(abort->time, 0.8);
  EXPECT_LT(abort->time, 1.5);
  EXPECT_EQ(observer.count(EventKind::stage_start), 2u);  // stage 0 and the safe ending
  for (const auto& sample : observer.samples) EXPECT_NE(sample.stage, 1u);
  EXPECT_EQ(observer.events.back().kind, EventKind::run_end);
  EXPECT_EQ(press.commands.back(), "deactivate");
}

// An interrupt that came before the run started (while `pressrig run` created its file) moves nothing.
TEST_F(EngineFixture, AnAbortBeforeTheRunStartsLeavesThePressUntouched) {
  abort_flag = true;
  const auto outcome = run(plan_of({hold_stage(0, 5.0)}));
  EXPECT_EQ(outcome.status, EndStatus::aborted);
  EXPECT_NE(outcome.message.find("before the run started"), std::string::npos) << outcome.message;
  EXPECT_EQ(std::count(press.commands.begin(), press.commands.end(), "activate"), 0);
  EXPECT_TRUE(press.queued.empty());
  EXPECT_TRUE(observer.samples.empty());
  EXPECT_EQ(observer.count(EventKind::abort), 1u);
}

TEST_F(EngineFixture, LostLinkFailsTheRunAndKeepsTheSamplesBeforeIt) {
  press.link_lost_at = 1.3;
  const auto outcome = run(plan_of({hold_stage(0, 5.0)}));
  EXPECT_EQ(outcome.status, EndStatus::failed);
  EXPECT_NE(outcome.message.find("link lost"), std::string::npos) << outcome.message;
  EXPECT_EQ(observer.count(EventKind::error), 1u);
  EXPECT_NEAR(observer.samples.back().time, 1.29, 0.02);
  EXPECT_FALSE(queued_unload());  // nothing can be commanded over a dead link
}

// A thinned stage's last streamed sample is kept when the run fails, as at the stage's end: until 2026-12-25
// a link lost at 13.37 s left the file's stage at its last kept instant, 10 s.
TEST_F(EngineFixture, ALostLinkKeepsTheLastStreamedSampleOfAThinnedStage) {
  auto stage = hold_stage(0, 100.0, protocol::slow_stream_rate);
  stage.acquisition.rate = 0.1;
  press.link_lost_at = 13.37;
  const auto outcome = run(plan_of({stage}));
  EXPECT_EQ(outcome.status, EndStatus::failed);
  ASSERT_EQ(observer.samples.size(), 3u);  // 0 s, 10 s and the last one streamed
  EXPECT_NEAR(observer.samples.back().time, 13.3, 1e-9);
  ASSERT_GE(observer.events.size(), 2u);
  const auto error = std::find_if(observer.events.begin(), observer.events.end(),
                                  [](const auto& e) { return e.kind == EventKind::error; });
  ASSERT_NE(error, observer.events.end());
  EXPECT_GE(error->time, observer.samples.back().time);
}

// A press that judges its own link (the wire press's ?stall= and ?resume=) is given that long before the
// engine's own silence check: the press's failure names the cause (until 2026-12-24 a fixed 10 s check cut
// a longer stall timeout short with "no sample from the press", and lost the samples the press held).
TEST_F(EngineFixture, APressThatSupervisesItsLinkFailsTheRunItselfBeforeTheEnginesSilenceCheck) {
  press.silent_at = 1.0;
  press.stall_after = 0.3;
  options.link_silence_timeout = 0.1;
  const auto outcome = run(plan_of({hold_stage(0, 5.0)}));
  EXPECT_EQ(outcome.status, EndStatus::failed);
  EXPECT_NE(outcome.message.find("stream stalled (scripted)"), std::string::npos) << outcome.message;
}

// The STOP sent after the press failed got no answer either: the file says so, since the frame may still
// move (only the DEACTIVATE's failure after it had been recorded).
TEST_F(EngineFixture, AStopThatFailsAfterThePressFailedIsRecorded) {
  press.silent_at = 1.0;
  press.stall_after = 0.1;
  press.stop_fails = true;
  const auto outcome = run(plan_of({hold_stage(0, 5.0)}));
  EXPECT_EQ(outcome.status, EndStatus::failed);
  const auto stop_failed = std::find_if(observer.events.begin(), observer.events.end(), [](const auto& e) {
    return e.kind == EventKind::press_event && e.message == "press: stop failed: no reply to STOP (scripted)";
  });
  EXPECT_NE(stop_failed, observer.events.end());
  EXPECT_EQ(std::count(press.commands.begin(), press.commands.end(), "stop"), 1);
}

TEST_F(EngineFixture, ThePressWatchesTheAbortFlagWhileTheRunPollsAndNotAfter) {
  // so that a press waiting inside poll() (a lost link's resume window) hears the operator's Ctrl-C
  run(plan_of({hold_stage(0, 1.0)}));
  EXPECT_TRUE(press.abort_watched_while_polled);
  EXPECT_EQ(press.watched, nullptr);
}

TEST_F(EngineFixture, APressSilentPastEverythingItSupervisesIsFailedByTheEngine) {
  press.silent_at = 1.0;  // silent, and never failing itself
  options.link_silence_timeout = 0.2;
  const auto outcome = run(plan_of({hold_stage(0, 5.0)}));
  EXPECT_EQ(outcome.status, EndStatus::failed);
  EXPECT_NE(outcome.message.find("no sample from the press for 0."), std::string::npos) << outcome.message;
}

TEST_F(EngineFixture, ANotANumberLoadFailsTheRunWhereTheFrameStandsAndIsKept) {
  // NaN compares false with every limit: without its own check it would pass the software limits unseen.
  press.load_at = [](double t) { return t < 1.0 ? 100.0 : std::nan(""); };
  const auto outcome = run(plan_of({hold_stage(0, 5.0), hold_stage(1, 5.0)}, 150.0));
  EXPECT_EQ(outcome.status, EndStatus::failed);
  EXPECT_NE(outcome.message.find("non-finite load"), std::string::npos) << outcome.message;
  const auto first_nan = std::find_if(observer.samples.begin(), observer.samples.end(),
                                      [](const auto& s) { return std::isnan(s.load); });
  ASSERT_NE(first_nan, observer.samples.end()) << "the evidence belongs in the file";
  EXPECT_NEAR(first_nan->time, 1.0, 0.011);
  EXPECT_EQ(first_nan + 1, observer.samples.end()) << "nothing after it is a measurement";
  EXPECT_FALSE(queued_unload());  // an unload would need the load the frame no longer reports
  EXPECT_NE(std::find(press.commands.begin(), press.commands.end(), "stop"), press.commands.end());
}

TEST_F(EngineFixture, ASampleOfASegmentNeverQueuedFailsTheRun) {
  press.stray_tag_at = 2.0;
  const auto outcome = run(plan_of({hold_stage(0, 5.0), hold_stage(1, 5.0)}));
  EXPECT_EQ(outcome.status, EndStatus::failed);
  EXPECT_NE(
      outcome.message.find("segment tag 4294967295, which was never queued (the stages are tags 0 to 1, "
                           "a safe ending 2)"),
      std::string::npos)
      << outcome.message;
  ASSERT_FALSE(observer.samples.empty());
  EXPECT_LT(observer.samples.back().time, 2.0);  // the stray sample is not filed under a stage it is not in
  for (const auto& sample : observer.samples) EXPECT_LE(sample.stage, 2u);
}

// A queued stage's tag out of turn is no better: a press that tagged samples of the first of three stages
// with the last one's, then said the last was done, ended the run "completed" at 1.45 s.
TEST_F(EngineFixture, ASampleOfAStageOutOfTurnFailsTheRun) {
  press.stray_tag_at = 1.45;
  press.stray_tag = 2;
  const auto outcome = run(plan_of({hold_stage(0, 5.0), hold_stage(1, 5.0), hold_stage(2, 5.0)}));
  EXPECT_EQ(outcome.status, EndStatus::failed);
  EXPECT_NE(outcome.message.find("with segment tag 2 while segment 0 ran"), std::string::npos)
      << outcome.message;
  ASSERT_FALSE(observer.samples.empty());
  EXPECT_LT(observer.samples.back().time, 1.45);
  for (const auto& sample : observer.samples) EXPECT_EQ(sample.stage, 0u);
}

// But a frame may tag the sample of a stage's first instant with the stage that ended there: that sample is
// the ended stage's, and the run goes on.
TEST_F(EngineFixture, AStagesFirstInstantTaggedWithTheStageBeforeIsTaken) {
  press.first_sample_keeps_last_tag = true;
  const auto outcome = run(plan_of({hold_stage(0, 1.0), hold_stage(1, 1.0), hold_stage(2, 1.0)}));
  EXPECT_EQ(outcome.status, EndStatus::completed) << outcome.message;
  std::size_t boundary_samples = 0;
  for (std::size_t i = 1; i < observer.samples.size(); ++i) {
    EXPECT_GE(observer.samples[i].stage + 1, observer.samples[i - 1].stage + 1);  // never back
    boundary_samples += observer.samples[i].stage == observer.samples[i - 1].stage &&
                        observer.samples[i].time > 0.99 && observer.samples[i].time < 1.01;
  }
  EXPECT_GT(boundary_samples, 0u);
}

// So may it the safe ending's first sample, with the stage the stop cut short: the run still unloads and
// ends as the trip says, not failed with the specimen left loaded.
TEST_F(EngineFixture, TheSafeEndingsFirstInstantTaggedWithTheStageItCutShortIsTaken) {
  press.first_sample_keeps_last_tag = true;
  press.load_at = [](double t) { return t < 1.5 ? 100.0 : 200.0; };
  const auto outcome = run(plan_of({hold_stage(0, 5.0), hold_stage(1, 5.0), hold_stage(2, 5.0)}, 150.0));
  EXPECT_EQ(outcome.status, EndStatus::limit_tripped) << outcome.message;
  EXPECT_TRUE(queued_unload());
  ASSERT_FALSE(observer.samples.empty());
  EXPECT_EQ(observer.samples.back().stage, 3u);  // the safe ending's own
}

// A press that says the last stage is done while the first runs does not end the run as completed: a
// segment's end or start out of turn is a frame that has lost its queue.
TEST_F(EngineFixture, ASegmentEndedOutOfTurnFailsTheRun) {
  press.stray_done_at = 0.5;
  press.stray_done_tag = 2;
  const auto outcome = run(plan_of({hold_stage(0, 5.0), hold_stage(1, 5.0), hold_stage(2, 5.0)}));
  EXPECT_EQ(outcome.status, EndStatus::failed) << outcome.message;
  EXPECT_EQ(outcome.stages_completed, 0u);
  EXPECT_NE(outcome.message.find("the press reported it ended segment 2 while segment 0 ran"),
            std::string::npos)
      << outcome.message;
}

// A frame that has already ended its stage and started the next when the safe ending's stop reaches it (the
// events were on the wire) is not out of turn: the run ends as the limit trip it was, and unloads.
TEST_F(EngineFixture, TheNextStageStartedBeforeTheStopArrivedIsInTurn) {
  press.late_stop = true;
  press.frame_limit_trip_at = 1.0;
  const auto outcome = run(plan_of({hold_stage(0, 5.0), hold_stage(1, 5.0), hold_stage(2, 5.0)}));
  EXPECT_EQ(outcome.status, EndStatus::limit_tripped) << outcome.message;
  EXPECT_TRUE(queued_unload());
}

// A press that never ends the unload (it ignores the segment's own time limit) is not waited for for ever:
// the run fails once the frame's clock is well past that limit, saying the specimen may still be loaded.
TEST_F(EngineFixture, AnUnloadThatNeverEndsFailsTheRunPastItsTimeLimit) {
  const auto plan = plan_of({hold_stage(0, 5.0)});
  press.endless_tag = static_cast<std::uint32_t>(plan.stages.size());  // the safe ending's
  press.frame_limit_trip_at = 1.0;
  const auto outcome = run(plan);
  EXPECT_EQ(outcome.status, EndStatus::failed) << outcome.message;
  EXPECT_NE(outcome.message.find("the press did not end the unload within 665 s of frame time"),
            std::string::npos)
      << outcome.message;
  EXPECT_NE(outcome.message.find("frame limit detector 1 tripped"), std::string::npos) << outcome.message;
  EXPECT_LT(outcome.frame_time, 700.0);
  EXPECT_TRUE(queued_unload());
}

TEST_F(EngineFixture, AClockThatGoesBackwardsFailsTheRun) {
  press.clock_back_at = 2.5;
  const auto outcome = run(plan_of({hold_stage(0, 5.0)}));
  EXPECT_EQ(outcome.status, EndStatus::failed);
  // the sample due at 2.5 s, stamped 1.5 s (the scripted clock steps by 0.01 s, with its round-off)
  EXPECT_NE(
      outcome.message.find("the press's clock went backwards: sample 251 at 1.51 s, after one at 2.5 s"),
      std::string::npos)
      << outcome.message;
  for (std::size_t k = 1; k < observer.samples.size(); ++k)
    EXPECT_GE(observer.samples[k].time, observer.samples[k - 1].time) << "at " << k;
  ASSERT_FALSE(observer.samples.empty());
  EXPECT_NEAR(observer.samples.back().time, 2.5, 0.005);  // the last good sample, and none after the jump
}

TEST_F(EngineFixture, ANotANumberTimeFailsTheRunAndLeavesItsClockAlone) {
  press.clock_back_at = 2.5;
  press.clock_back_by = std::nan("");
  const auto outcome = run(plan_of({hold_stage(0, 5.0)}));
  EXPECT_EQ(outcome.status, EndStatus::failed);
  EXPECT_NE(outcome.message.find("non-finite time"), std::string::npos) << outcome.message;
  EXPECT_NEAR(outcome.frame_time, 2.5, 0.005);  // the run's clock is its last good sample's
  ASSERT_FALSE(observer.events.empty());
  EXPECT_TRUE(std::isfinite(observer.events.back().time));
}

TEST_F(EngineFixture, FrameFaultFailsTheRun) {
  press.fault_at = 0.4;
  const auto outcome = run(plan_of({hold_stage(0, 5.0)}));
  EXPECT_EQ(outcome.status, EndStatus::failed);
  EXPECT_NE(outcome.message.find("amplifier fault"), std::string::npos) << outcome.message;
  EXPECT_EQ(observer.count(EventKind::press_event), 1u);
}

// The frame reports a fault stamped past its last streamed sample, then the link goes: the error comes after
// the fault in the events, as it happened, not at the last sample's time before it.
TEST_F(EngineFixture, AFailureAfterAFrameEventIsNotStampedBeforeIt) {
  press.fault_at = 0.4;
  press.fault_lead = 0.005;
  press.link_lost_at = 0.42;
  const auto outcome = run(plan_of({hold_stage(0, 5.0)}));
  EXPECT_EQ(outcome.status, EndStatus::failed);
  ASSERT_GE(observer.events.size(), 2u);
  for (std::size_t i = 1; i < observer.events.size(); ++i)
    EXPECT_GE(observer.events[i].time, observer.events[i - 1].time)
        << record::to_string(observer.events[i].kind) << " after "
        << record::to_string(observer.events[i - 1].kind);
}

TEST_F(EngineFixture, ObserverExceptionEndsTheRunSafelyInsteadOfEscaping) {
  observer.on_each_sample = [](const record::RecordedSample& s) {
    if (s.time > 0.5) throw std::runtime_error("disk on fire");
  };
  const auto outcome = run(plan_of({hold_stage(0, 3.0)}));
  EXPECT_EQ(outcome.status, EndStatus::failed);
  EXPECT_NE(outcome.message.find("disk on fire"), std::string::npos) << outcome.message;
  EXPECT_TRUE(queued_unload());
}

// An observer that throws on the safe ending's own event (a display that breaks on the trip's message): the
// safe ending still runs once, and the run ends for its first cause.
TEST_F(EngineFixture, AnObserverThatThrowsOnTheSafeEndingsEventDoesNotRunItTwice) {
  press.frame_limit_trip_at = 0.7;
  observer.on_each_event = [](const record::RunEvent& e) {
    if (e.kind == EventKind::limit_trip) throw std::runtime_error("display broke");
  };
  const auto outcome = run(plan_of({hold_stage(0, 5.0)}));
  EXPECT_EQ(outcome.status, EndStatus::limit_tripped) << outcome.message;
  EXPECT_EQ(std::count(press.commands.begin(), press.commands.end(), "stop"), 1);
  EXPECT_EQ(std::count(press.commands.begin(), press.commands.end(), "queue ramp 1"), 1);
  EXPECT_EQ(std::count(press.commands.begin(), press.commands.end(), "start"), 2);  // the run's, the unload's
  EXPECT_NE(std::find_if(observer.events.begin(), observer.events.end(),
                         [](const record::RunEvent& e) {
                           return e.kind == EventKind::error &&
                                  e.message.find("display broke") != std::string::npos;
                         }),
            observer.events.end());
}

// A STOP that failed (on a silent link, after waiting out its reply timeout) is not sent again by the failure
// it causes: that waited as long again before the DEACTIVATE.
TEST_F(EngineFixture, AStopThatFailedIsNotRepeated) {
  press.frame_limit_trip_at = 0.7;
  press.stop_fails = true;
  const auto outcome = run(plan_of({hold_stage(0, 5.0)}));
  EXPECT_EQ(outcome.status, EndStatus::failed);
  EXPECT_NE(outcome.message.find("could not stop the frame: no reply to STOP (scripted)"), std::string::npos)
      << outcome.message;
  EXPECT_EQ(std::count(press.commands.begin(), press.commands.end(), "stop"), 1);
  EXPECT_EQ(press.commands.back(), "deactivate");
}

// The frame stops the last stage on its own and says why only after: not a stage done, and the trip is
// heeded. (Counted done, the run ended "completed", with no stop and no unload.)
TEST_F(EngineFixture, AStageTheFrameStopsWithItsCauseAfterIsNoStageDone) {
  press.frame_stop_at = 0.7;
  press.frame_stop_cause = true;
  const auto outcome = run(plan_of({hold_stage(0, 5.0)}));
  EXPECT_EQ(outcome.status, EndStatus::limit_tripped) << outcome.message;
  EXPECT_EQ(outcome.stages_completed, 0u);
  EXPECT_TRUE(queued_unload());
}

// Stopped with no cause at all: a middle stage's queue is gone, so the run cannot go on; it fails and unloads
// (it had waited for a next stage that never came).
TEST_F(EngineFixture, AStageTheFrameStopsWithNoCauseFailsTheRunAndUnloads) {
  press.frame_stop_at = 0.7;
  const auto outcome = run(plan_of({hold_stage(0, 5.0), hold_stage(1, 5.0)}));
  EXPECT_EQ(outcome.status, EndStatus::failed);
  EXPECT_EQ(outcome.message,
            "the press stopped stage 1/2 hold0 on its own at frame time 0.7 s, reporting no cause (no limit "
            "trip, e-stop or fault)");
  EXPECT_EQ(outcome.stages_completed, 0u);
  EXPECT_TRUE(queued_unload());
}

// arm() activates and queues before the caller creates the run's file: a refused stage throws, naming it,
// with the press deactivated again; an armed run is not queued twice.
TEST_F(EngineFixture, ArmingRefusesAStageThePressRefusesAndARunAfterItQueuesNothingAgain) {
  const auto plan = plan_of({hold_stage(0, 0.5), hold_stage(1, 0.5)});
  {
    press.refused_tag = 1;
    engine::RunEngine engine(plan, press, test_logger(sink), options);
    try {
      engine.arm();
      ADD_FAILURE() << "a refused stage armed";
    } catch (const PressError& e) {
      EXPECT_NE(std::string(e.what()).find("stage hold1 ("), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("was refused by the press: scripted refusal"), std::string::npos)
          << e.what();
    }
    EXPECT_EQ(press.commands.back(), "deactivate");
  }
  {  // a QUEUE that got no answer is not called a refusal
    press.refusal = PressStatusCode::link_lost;
    engine::RunEngine engine(plan, press, test_logger(sink), options);
    try {
      engine.arm();
      ADD_FAILURE() << "an unanswered stage armed";
    } catch (const PressError& e) {
      EXPECT_NE(std::string(e.what()).find(") could not be queued: scripted refusal"), std::string::npos)
          << e.what();
    }
  }
  press.refused_tag = 4294967295u;
  press.commands.clear();
  engine::RunEngine engine(plan, press, test_logger(sink), options);
  engine.add_observer(observer);
  engine.arm();
  const auto outcome = engine.run(abort_flag);
  EXPECT_EQ(outcome.status, EndStatus::completed) << outcome.message;
  EXPECT_EQ(std::count(press.commands.begin(), press.commands.end(), "activate"), 1);
  EXPECT_EQ(std::count(press.commands.begin(), press.commands.end(), "queue hold 0"), 1);
  EXPECT_EQ(observer.count(EventKind::run_start), 1u);
}

TEST_F(EngineFixture, LogSpacedStageKeepsDenseEarlyAndSparseLateSamples) {
  auto stage = hold_stage(0, 100.0, 1000.0);
  stage.acquisition.log_spaced = true;
  stage.acquisition.log_first = 1e-2;
  stage.acquisition.log_per_decade = 10;
  run(plan_of({stage}));
  // One at the stage start, one per instant from 10 ms to 100 s (4 decades, 41 instants), the last one.
  EXPECT_NEAR(static_cast<double>(observer.samples.size()), 43.0, 2.0);
  ASSERT_GT(observer.samples.size(), 20u);
  // The stage's last streamed sample is kept too, so the recorded span is the stage's span.
  EXPECT_NEAR(observer.samples.back().time, 100.0, 0.002);
  const double early_gap = observer.samples[3].time - observer.samples[2].time;
  const std::size_t n = observer.samples.size();
  const double late_gap = observer.samples[n - 3].time - observer.samples[n - 4].time;
  EXPECT_GT(late_gap, 100 * early_gap);
}

TEST_F(EngineFixture, SlowUniformStageIsThinnedButSupervisedOnEveryStreamedSample) {
  auto stage = hold_stage(0, 100.0, protocol::slow_stream_rate);
  stage.acquisition.rate = 0.1;  // a sample every 10 s
  run(plan_of({stage}));
  // The stage start, 10 .. 100 s, and nothing else: the last instant is the stage's last sample.
  ASSERT_EQ(observer.samples.size(), 11u);
  for (std::size_t k = 0; k < observer.samples.size(); ++k)
    EXPECT_NEAR(observer.samples[k].time, 10.0 * static_cast<double>(k), 0.002) << "at " << k;

  // The software limits see the 10 Hz stream, not the thinned samples: a load crossing the limit at 12.34 s
  // trips within a tenth of a second, not at the next kept sample.
  observer = CollectingObserver{};
  press = test::ScriptedPress{};
  press.load_at = [](double t) { return t < 12.34 ? 100.0 : 200.0; };
  const auto outcome = run(plan_of({stage}, 150.0));
  EXPECT_EQ(outcome.status, EndStatus::limit_tripped);
  const auto trip = std::find_if(observer.events.begin(), observer.events.end(),
                                 [](const auto& e) { return e.kind == EventKind::limit_trip; });
  ASSERT_NE(trip, observer.events.end());
  EXPECT_NEAR(trip->time, 12.4, 0.06);
}

TEST_F(EngineFixture, ProgressCountsCyclesAndRemainingTime) {
  auto cycle = hold_stage(0, 10.0);
  cycle.kind = protocol::StageKind::cycle;
  cycle.segment.kind = frame::SegmentKind::sine;
  cycle.segment.frequency = 1.0;
  cycle.segment.cycles = 10;
  run(plan_of({cycle, hold_stage(1, 5.0)}));
  ASSERT_GT(observer.progress.size(), 10u);
  const auto mid = std::find_if(observer.progress.begin(), observer.progress.end(),
                                [](const auto& p) { return p.elapsed >= 4.0; });
  ASSERT_NE(mid, observer.progress.end());
  EXPECT_EQ(mid->cycle_count, 10u);
  EXPECT_NEAR(static_cast<double>(mid->cycle), mid->elapsed, 1.0);
  EXPECT_NEAR(mid->remaining, 15.0 - mid->elapsed, 0.6);
  EXPECT_EQ(mid->stage_count, 2u);
}

}  // namespace
}  // namespace pressrig
