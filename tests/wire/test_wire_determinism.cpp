// The same protocol file with the same seed, run in-process (SimPress), over TCP and over a pty (WirePress
// on `pressrig sim`'s session), records bit-identical samples: the frame sees the same commands at the same
// frame times whatever carries them.
#include <gtest/gtest.h>
#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>

#include <cstring>

#include "drivers/sim_press.hpp"
#include "drivers/wire/wire_press.hpp"
#include "engine/run_engine.hpp"
#include "protocol/load_protocol.hpp"
#include "tests/wire/wire_test_support.hpp"

namespace pressrig::test {
namespace {

struct Recorded : engine::RunObserver {
  std::vector<record::RecordedSample> samples;
  std::vector<record::RunEvent> events;
  void on_sample(const record::RecordedSample& s) override { samples.push_back(s); }
  void on_event(const record::RunEvent& e) override { events.push_back(e); }
};

struct RecordedRun {
  engine::RunOutcome outcome;
  Recorded recorded;
};

// A load ramp that a 300 N load limit stops (its end on the position lets the plan run it towards 2.1 kN): the engine's safe ending (stop, queue an unload, start) runs
// while the frame is mid-protocol, so its commands must land at the same frame time over the wire too.
const std::string tripping_protocol = R"({"format": "pressrig-protocol/1", "name": "trip",
  "sample": {"cup_diameter": "5.08 cm", "height": "7.62 cm", "grain_diameter": "355 um",
             "mass": "0.232 kg", "material": {"name": "glass", "density": "2500 kg/m3"}},
  "limits": {"max_load": "300 N", "max_stroke": "10 mm", "max_rate": "60 mm/min"},
  "acquisition": {"rate": "100 Hz"},
  "stages": [{"name": "contact", "kind": "ramp", "control": "position", "rate": "0.5 mm/s", "until": "load >= 100 N"},
             {"name": "squeeze", "kind": "ramp", "control": "load", "rate": "100 N/s", "until": "position >= 9 mm",
              "duration": "20 s"}]})";

protocol::StagePlan load_plan(const std::string& protocol) {
  if (protocol == "trip") return protocol::load_protocol_text(tripping_protocol, "trip.json");
  return protocol::load_protocol(std::string(PRESSRIG_SOURCE_DIR) + "/protocols/" + protocol);
}

void run_plan(const std::string& protocol, Press& press, RecordedRun& run) {
  const auto plan = load_plan(protocol);
  auto logger = std::make_shared<spdlog::logger>("test", std::make_shared<spdlog::sinks::null_sink_mt>());
  engine::RunEngine engine(plan, press, logger);
  engine.add_observer(run.recorded);
  std::atomic<bool> abort{false};
  run.outcome = engine.run(abort);
}

void run_in_process(const std::string& protocol, const sim::SessionOptions& options, RecordedRun& run) {
  SimPressOptions sim;
  sim.specimen_model = options.specimen_model;
  sim.seed = options.seed;
  SimPress press(sim);
  run_plan(protocol, press, run);
}

void run_on_wire(const std::string& kind, const std::string& protocol, const sim::SessionOptions& options,
                 RecordedRun& run) {
  ListenerThread listener(kind, options);
  ASSERT_TRUE(listener.failure().empty()) << listener.failure();
  wire::WirePress press(listener.connect());
  run_plan(protocol, press, run);
}

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

void expect_identical(const RecordedRun& reference, const RecordedRun& other, const std::string& what) {
  EXPECT_EQ(other.outcome.status, reference.outcome.status) << what << ": " << other.outcome.message;
  ASSERT_EQ(other.recorded.samples.size(), reference.recorded.samples.size()) << what;
  for (std::size_t i = 0; i < reference.recorded.samples.size(); ++i) {
    const auto& a = reference.recorded.samples[i];
    const auto& b = other.recorded.samples[i];
    ASSERT_TRUE(same_bits(a.time, b.time) && same_bits(a.position, b.position) && same_bits(a.load, b.load) &&
                same_bits(a.stress, b.stress) && same_bits(a.strain, b.strain) &&
                same_bits(a.setpoint, b.setpoint) && a.stage == b.stage && a.sequence == b.sequence)
        << what << ": sample " << i << " differs (t " << a.time << " vs " << b.time << ", load " << a.load
        << " vs " << b.load << ")";
  }
  ASSERT_EQ(other.recorded.events.size(), reference.recorded.events.size()) << what;
  for (std::size_t i = 0; i < reference.recorded.events.size(); ++i) {
    EXPECT_TRUE(same_bits(other.recorded.events[i].time, reference.recorded.events[i].time))
        << what << " event " << i;
    EXPECT_EQ(other.recorded.events[i].kind, reference.recorded.events[i].kind) << what << " event " << i;
  }
}

TEST(WireDeterminism, SmokeProtocolRecordsIdenticalSamplesInProcessOverTcpAndOverAPty) {
  sim::SessionOptions options;
  options.specimen_model = "granular";
  options.seed = 5;
  RecordedRun in_process, tcp, pty;
  run_in_process("smoke.json", options, in_process);
  ASSERT_EQ(in_process.outcome.status, record::EndStatus::completed) << in_process.outcome.message;
  ASSERT_GT(in_process.recorded.samples.size(), 500u);
  run_on_wire("tcp", "smoke.json", options, tcp);
  run_on_wire("pty", "smoke.json", options, pty);
  expect_identical(in_process, tcp, "tcp");
  expect_identical(in_process, pty, "pty");
}

TEST(WireDeterminism, ALimitTripsSafeEndingIsIdenticalInProcessAndOverTcp) {
  sim::SessionOptions options;
  options.specimen_model = "granular";
  options.seed = 3;
  RecordedRun in_process, tcp;
  run_in_process("trip", options, in_process);
  ASSERT_EQ(in_process.outcome.status, record::EndStatus::limit_tripped) << in_process.outcome.message;
  ASSERT_GT(in_process.recorded.samples.size(), 100u);
  const auto& last = in_process.recorded.samples.back();
  EXPECT_EQ(last.stage, 2u) << "the safe ending (stage index 2) ran";
  run_on_wire("tcp", "trip", options, tcp);
  expect_identical(in_process, tcp, "tcp");
}

TEST(WireDeterminism, ADifferentSeedGivesDifferentSamplesOverTheWire) {
  sim::SessionOptions options;
  options.specimen_model = "granular";
  options.seed = 5;
  RecordedRun seed5, seed6;
  run_on_wire("tcp", "smoke.json", options, seed5);
  options.seed = 6;
  run_on_wire("tcp", "smoke.json", options, seed6);
  ASSERT_FALSE(seed5.recorded.samples.empty());
  ASSERT_FALSE(seed6.recorded.samples.empty());
  bool any_difference = false;
  for (std::size_t i = 0; i < std::min(seed5.recorded.samples.size(), seed6.recorded.samples.size()); ++i)
    any_difference |= !same_bits(seed5.recorded.samples[i].load, seed6.recorded.samples[i].load);
  EXPECT_TRUE(any_difference);
}

}  // namespace
}  // namespace pressrig::test
