// The run engine on the in-process simulated press: every stage kind in every control mode, end conditions,
// limit trips and determinism, through the same path `pressrig run` takes.
#include <gtest/gtest.h>
#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <cmath>

#include "drivers/sim_press.hpp"
#include "engine/run_engine.hpp"
#include "protocol/load_protocol.hpp"

namespace pressrig {
namespace {

constexpr double cup_area = M_PI * 0.0508 * 0.0508 / 4;  // m^2

struct Recorded : engine::RunObserver {
  std::vector<record::RecordedSample> samples;
  std::vector<record::RunEvent> events;
  void on_sample(const record::RecordedSample& s) override { samples.push_back(s); }
  void on_event(const record::RunEvent& e) override { events.push_back(e); }

  std::vector<record::RecordedSample> stage(std::uint32_t index) const {
    std::vector<record::RecordedSample> out;
    std::copy_if(samples.begin(), samples.end(), std::back_inserter(out),
                 [&](const auto& s) { return s.stage == index; });
    return out;
  }
  std::string end_reason(std::uint32_t index) const {
    for (const auto& e : events)
      if (e.kind == record::EventKind::stage_end && e.stage == static_cast<int>(index)) return e.message;
    return "";
  }
};

struct SimRun {
  engine::RunOutcome outcome;
  Recorded recorded;
};

// A protocol on the paper's cup with the given stages (JSON text of the "stages" array's contents).
std::string protocol_text(const std::string& stages, const std::string& limits) {
  return R"({"format": "pressrig-protocol/1", "name": "engine-on-sim",
    "sample": {"cup_diameter": "5.08 cm", "height": "7.62 cm", "grain_diameter": "355 um",
               "mass": "0.232 kg", "material": {"name": "glass", "density": "2500 kg/m3"}},
    "limits": )" + limits + R"(,
    "acquisition": {"rate": "100 Hz"},
    "stages": [)" + stages + "]}";
}

const std::string roomy_limits = R"({"max_load": "50 kN", "max_stroke": "10 mm", "max_rate": "120 mm/min"})";
const std::string contact_stage =
    R"({"name": "contact", "kind": "ramp", "control": "position", "rate": "0.2 mm/s", "until": "load >= 100 N"})";

void run_on_sim(SimRun& run, const std::string& stages, std::uint64_t seed = 1, const std::string& limits = roomy_limits,
                const std::string& specimen = "elastic") {
  const auto plan = protocol::load_protocol_text(protocol_text(stages, limits), "engine-on-sim.json");
  SimPressOptions options;
  options.specimen_model = specimen;
  options.seed = seed;
  SimPress press(options);
  auto logger = std::make_shared<spdlog::logger>("test", std::make_shared<spdlog::sinks::null_sink_mt>());
  engine::RunEngine engine(plan, press, logger);
  engine.add_observer(run.recorded);
  std::atomic<bool> no_abort{false};
  run.outcome = engine.run(no_abort);
}

double mean_of(const std::vector<record::RecordedSample>& samples, double record::RecordedSample::*field,
               std::size_t skip = 0) {
  double sum = 0;
  for (std::size_t i = skip; i < samples.size(); ++i) sum += samples[i].*field;
  return sum / static_cast<double>(samples.size() - skip);
}

TEST(EngineOnSim, PositionRampAndStepReachTheirTargets) {
  SimRun run;
  run_on_sim(run, R"({"kind": "ramp", "control": "position", "to": "0.05 mm", "rate": "0.1 mm/s"},
                     {"kind": "step", "control": "position", "by": "0.02 mm", "rate": "0.1 mm/s"},
                     {"kind": "hold", "control": "position", "duration": "1 s"})");
  ASSERT_EQ(run.outcome.status, record::EndStatus::completed) << run.outcome.message;
  const auto ramp = run.recorded.stage(0), step = run.recorded.stage(1), hold = run.recorded.stage(2);
  ASSERT_FALSE(ramp.empty());
  EXPECT_NEAR(ramp.back().position, 0.05e-3, 2e-6);
  EXPECT_NEAR(ramp.back().time, 0.5, 0.1);  // 0.05 mm at 0.1 mm/s, plus acceleration
  EXPECT_NEAR(step.back().position, 0.07e-3, 2e-6);
  EXPECT_NE(run.recorded.end_reason(1).find("target reached"), std::string::npos);
  for (const auto& s : hold) EXPECT_NEAR(s.position, 0.07e-3, 2e-6);
}

TEST(EngineOnSim, LoadRampThenLoadHold) {
  SimRun run;
  run_on_sim(run, contact_stage + R"(,
                     {"kind": "ramp", "control": "load", "to": "1 kN", "rate": "2 kN/s"},
                     {"kind": "hold", "control": "load", "duration": "1 s"})");
  ASSERT_EQ(run.outcome.status, record::EndStatus::completed) << run.outcome.message;
  const auto hold = run.recorded.stage(2);
  ASSERT_GT(hold.size(), 50u);
  EXPECT_NEAR(mean_of(hold, &record::RecordedSample::load), 1000.0, 10.0);
  for (const auto& s : hold) EXPECT_NEAR(s.load, 1000.0, 30.0);
}

TEST(EngineOnSim, StressCycleSwingsBetweenZeroAndTwiceTheMean) {
  SimRun run;
  run_on_sim(run, contact_stage + R"(,
                     {"kind": "cycle", "control": "stress", "mean": "0.5 MPa", "amplitude": "0.5 MPa",
                      "frequency": "1 Hz", "count": 5, "acquisition": {"rate": "200 Hz"}})");
  ASSERT_EQ(run.outcome.status, record::EndStatus::completed) << run.outcome.message;
  const auto cycle = run.recorded.stage(1);
  ASSERT_GT(cycle.size(), 900u);
  EXPECT_NEAR(cycle.back().time - cycle.front().time, 5.0, 0.05);
  EXPECT_NE(run.recorded.end_reason(1).find("cycles"), std::string::npos);
  double peak = 0, trough = 1e9;
  for (std::size_t i = cycle.size() / 5; i < cycle.size(); ++i) {  // after the first cycle
    peak = std::max(peak, cycle[i].stress);
    trough = std::min(trough, cycle[i].stress);
  }
  EXPECT_NEAR(peak, 1.0e6, 0.03e6);
  EXPECT_NEAR(trough, 0.0, 0.03e6);
}

TEST(EngineOnSim, FastStrainStepAndStrainHold) {
  SimRun run;
  run_on_sim(run, contact_stage + R"(,
                     {"kind": "step", "control": "strain", "by": "1e-3", "rate": "9.8e-3 1/s",
                      "acquisition": {"rate": "1 kHz"}},
                     {"kind": "hold", "control": "strain", "duration": "2 s"})");
  ASSERT_EQ(run.outcome.status, record::EndStatus::completed) << run.outcome.message;
  const auto step = run.recorded.stage(1), hold = run.recorded.stage(2);
  ASSERT_FALSE(step.empty());
  ASSERT_FALSE(hold.empty());
  const double rise = step.back().strain - step.front().strain;
  EXPECT_NEAR(rise, 1e-3, 0.03e-3);
  EXPECT_NEAR(step.back().time - step.front().time, 1e-3 / 9.8e-3, 0.03);
  const double held = mean_of(hold, &record::RecordedSample::strain);
  for (const auto& s : hold) EXPECT_NEAR(s.strain, held, 1e-5);
  EXPECT_GT(hold.front().stress, step.front().stress);  // the step loaded the specimen
}

TEST(EngineOnSim, ChannelConditionEndsARamp) {
  SimRun run;
  run_on_sim(run, R"({"kind": "ramp", "control": "position", "rate": "0.05 mm/s", "until": "stress >= 0.5 MPa"},
                     {"kind": "hold", "control": "stress", "duration": "0.5 s"})");
  ASSERT_EQ(run.outcome.status, record::EndStatus::completed) << run.outcome.message;
  const auto ramp = run.recorded.stage(0), hold = run.recorded.stage(1);
  EXPECT_NE(run.recorded.end_reason(0).find("condition"), std::string::npos) << run.recorded.end_reason(0);
  EXPECT_NEAR(ramp.back().stress, 0.5e6, 0.02e6);
  EXPECT_NEAR(mean_of(hold, &record::RecordedSample::stress), 0.5e6, 0.01e6);
  EXPECT_NEAR(hold.front().load, 0.5e6 * cup_area, 0.03e6 * cup_area);
}

TEST(EngineOnSim, SameSeedSameSamplesOtherSeedOtherNoise) {
  const std::string stages = contact_stage + R"(,
      {"kind": "cycle", "control": "load", "mean": "500 N", "amplitude": "300 N", "frequency": "2 Hz", "count": 3})";
  SimRun a, b, c;
  run_on_sim(a, stages, 7);
  run_on_sim(b, stages, 7);
  run_on_sim(c, stages, 8);
  ASSERT_EQ(a.recorded.samples.size(), b.recorded.samples.size());
  for (std::size_t i = 0; i < a.recorded.samples.size(); ++i) {
    ASSERT_EQ(a.recorded.samples[i].load, b.recorded.samples[i].load) << "sample " << i;
    ASSERT_EQ(a.recorded.samples[i].position, b.recorded.samples[i].position) << "sample " << i;
  }
  std::size_t differing = 0;
  const std::size_t n = std::min(a.recorded.samples.size(), c.recorded.samples.size());
  for (std::size_t i = 0; i < n; ++i) differing += a.recorded.samples[i].load != c.recorded.samples[i].load;
  EXPECT_GT(differing, n / 2);
}

// The protocol's last stage ends where its samples do: what the frame streams between that end and the
// engine's stop (up to a slice, 0.1 s) belongs to no stage, and once lengthened a 0.93 s hold to 1 s in the
// file. The run's end is not stamped before the events it closes.
TEST(EngineOnSim, TheLastStageEndsWhereItsSamplesEnd) {
  SimRun run;
  run_on_sim(run, contact_stage +
                      R"(, {"name": "hold", "kind": "hold", "control": "position", "duration": "0.93 s"})");
  ASSERT_EQ(run.outcome.status, record::EndStatus::completed) << run.outcome.message;
  double last_stage_end = -1.0, latest_event = -1.0, run_end = -1.0;
  for (const auto& e : run.recorded.events) {
    if (e.kind == record::EventKind::stage_end && e.stage == 1) last_stage_end = e.time;
    if (e.kind == record::EventKind::run_end)
      run_end = e.time;
    else
      latest_event = std::max(latest_event, e.time);
  }
  ASSERT_GT(last_stage_end, 0.0);
  EXPECT_LE(run.recorded.samples.back().time, last_stage_end);
  EXPECT_GT(run.recorded.samples.back().time, last_stage_end - 0.0101);  // its last sample at 100 Hz
  EXPECT_GE(run_end, latest_event);
  const auto hold = run.recorded.stage(1);
  EXPECT_NEAR(hold.back().time - hold.front().time, 0.92, 0.011);
}

// A trip of the frame's own detector is stamped with the frame's time of the trip, not the last sample the
// engine had seen (0 s, before the first sample, when it trips at once).
TEST(EngineOnSim, AFrameLimitTripIsStampedWithTheFramesTime) {
  SimRun run;
  run_on_sim(run, R"({"kind": "ramp", "control": "position", "to": "1 mm", "rate": "0.05 mm/s"})", 1,
             R"({"max_load": "0.1 N", "max_stroke": "10 mm", "max_rate": "120 mm/min"})");
  EXPECT_EQ(run.outcome.status, record::EndStatus::limit_tripped) << run.outcome.message;
  const auto trip = std::find_if(run.recorded.events.begin(), run.recorded.events.end(),
                                 [](const auto& e) { return e.kind == record::EventKind::limit_trip; });
  ASSERT_NE(trip, run.recorded.events.end());
  ASSERT_NE(trip->message.find("frame limit detector"), std::string::npos) << trip->message;
  EXPECT_GT(trip->time, 0.0) << trip->message;
  EXPECT_LE(trip->time, run.recorded.samples.back().time);
}

TEST(EngineOnSim, LoadLimitTripUnloadsTheSpecimen) {
  SimRun run;
  run_on_sim(run, R"({"kind": "ramp", "control": "position", "to": "1 mm", "rate": "0.05 mm/s"})", 1,
             R"({"max_load": "3 kN", "max_stroke": "10 mm", "max_rate": "120 mm/min"})");
  EXPECT_EQ(run.outcome.status, record::EndStatus::limit_tripped) << run.outcome.message;
  ASSERT_FALSE(run.recorded.samples.empty());
  double peak = 0;
  for (const auto& s : run.recorded.samples) peak = std::max(peak, s.load);
  EXPECT_LT(peak, 3000.0 * 1.05);  // the crosshead stops within a few ms of the trip
  EXPECT_LT(run.recorded.samples.back().load, 10.0);  // and ends unloaded
  EXPECT_EQ(run.recorded.samples.back().stage, 1u);   // the safe ending's tag: one past the plan
}

// A stage logged at 1 Hz is still supervised ten times a second: until 2026-12-25 its stream was 1 Hz, the
// software limit saw the load once a second, and a fast ramp ran past it into the frame's own detector (5 %
// wider) before the software line noticed.
TEST(EngineOnSim, AStageLoggedAtOneHertzIsSupervisedTenTimesASecond) {
  SimRun run;
  run_on_sim(run, R"({"kind": "ramp", "control": "position", "to": "5 mm", "rate": "0.05 mm/s",
                      "acquisition": {"rate": "1 Hz"}})",
             1, R"({"max_load": "3 kN", "max_stroke": "10 mm", "max_rate": "120 mm/min"})");
  EXPECT_EQ(run.outcome.status, record::EndStatus::limit_tripped) << run.outcome.message;
  EXPECT_EQ(run.outcome.message.rfind("software limit: load", 0), 0u) << run.outcome.message;
  const auto ramp = run.recorded.stage(0);
  ASSERT_GE(ramp.size(), 2u);
  for (std::size_t i = 1; i < ramp.size() - 1; ++i)  // the file keeps 1 Hz; the last sample is the trip's
    EXPECT_NEAR(ramp[i].time - ramp[i - 1].time, 1.0, 1e-9) << "sample " << i;
}

// The frame's own detector tripping while the software trip's stop is on its way is in the file: from there
// the frame unloads in load control, and until 2026-12-25 nothing in /events said why the setpoint changed.
TEST(EngineOnSim, AFrameTripDuringTheSafeEndingIsRecorded) {
  SimRun run;
  run_on_sim(run, R"({"name": "contact", "kind": "ramp", "control": "position", "rate": "0.5 mm/s",
                      "until": "load >= 200 N", "duration": "5 s"},
                     {"name": "settle", "kind": "hold", "control": "load", "duration": "2 s"},
                     {"name": "crush", "kind": "step", "control": "position", "by": "0.5 mm", "rate": "0.5 mm/s"})",
             1, R"({"max_load": "2 kN", "max_stroke": "10 mm", "max_rate": "60 mm/min"})");
  ASSERT_EQ(run.outcome.status, record::EndStatus::limit_tripped) << run.outcome.message;
  ASSERT_EQ(run.outcome.message.rfind("software limit", 0), 0u) << run.outcome.message;
  std::vector<record::RunEvent> trips;
  for (const auto& e : run.recorded.events)
    if (e.kind == record::EventKind::limit_trip) trips.push_back(e);
  ASSERT_EQ(trips.size(), 2u);
  EXPECT_NE(trips[1].message.find("frame limit detector"), std::string::npos) << trips[1].message;
  EXPECT_NE(trips[1].message.find("after the run had begun to end: software limit"), std::string::npos)
      << trips[1].message;
  EXPECT_GE(trips[1].time, trips[0].time);
}

// A thinned or log-spaced last stage ends in the file on the sample of its end's own instant: it comes after
// the stage's end event, and until 2026-12-25 it was never kept.
TEST(EngineOnSim, AThinnedOrLogSpacedLastStageEndsOnItsEndInstant) {
  for (const std::string acquisition :
       {R"({"rate": "0.5 Hz"})", R"({"log": {"first": "1 ms", "per_decade": 10}})"}) {
    SimRun run;
    // The first stage ends at 1 s, so the hold's 3.3 s end falls on a tick of its 10 Hz or 1 kHz stream.
    run_on_sim(run, R"({"name": "rest", "kind": "hold", "control": "position", "duration": "1 s"},
                       {"name": "hold", "kind": "hold", "control": "position", "duration": "3.3 s",
                        "acquisition": )" + acquisition + "}");
    ASSERT_EQ(run.outcome.status, record::EndStatus::completed) << run.outcome.message;
    double stage_end = -1.0;
    for (const auto& e : run.recorded.events)
      if (e.kind == record::EventKind::stage_end && e.stage == 1) stage_end = e.time;
    const auto hold = run.recorded.stage(1);
    ASSERT_GE(hold.size(), 2u) << acquisition;
    EXPECT_DOUBLE_EQ(hold.back().time, stage_end) << acquisition;
    EXPECT_NEAR(hold.back().time - hold.front().time, 3.3, 1e-9) << acquisition;
  }
}

}  // namespace
}  // namespace pressrig
