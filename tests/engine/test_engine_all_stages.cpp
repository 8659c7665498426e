// Every stage kind in every control mode, from protocol text through the compiler, the engine and the
// in-process simulated press (elastic specimen), checked on the recorded samples in that mode's channel.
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

struct Mode {
  const char* control;
  double record::RecordedSample::*channel;
  const char* rate;      // ramp: rate, for 1 s
  double rate_si;
  const char* step;      // step: increment, at `step_rate`
  const char* step_rate;
  double step_si;
  const char* mean;      // cycle about the contact state
  const char* amplitude;
  double mean_si, amplitude_si;
  double hold_tolerance;
};

// The contact stage leaves the crosshead at 0.05 mm: about 950 N (0.47 MPa) on the elastic column, and a
// specimen strain near 5.3e-4 (the frame's compliance takes ~10 um of the travel).
const Mode modes[] = {
    {"position", &record::RecordedSample::position, "0.01 mm/s", 1e-5, "0.01 mm", "0.05 mm/s", 1e-5, "0.05 mm",
     "0.01 mm", 5e-5, 1e-5, 1e-6},
    {"load", &record::RecordedSample::load, "200 N/s", 200.0, "300 N", "1 kN/s", 300.0, "900 N", "300 N", 900.0,
     300.0, 10.0},
    {"stress", &record::RecordedSample::stress, "0.1 MPa/s", 1e5, "0.1 MPa", "0.5 MPa/s", 1e5, "0.45 MPa",
     "0.15 MPa", 4.5e5, 1.5e5, 5e3},
    {"strain", &record::RecordedSample::strain, "1e-4 1/s", 1e-4, "2e-4", "1e-3 1/s", 2e-4, "5e-4", "1e-4", 5e-4,
     1e-4, 2e-6},
};

enum class Kind { ramp, hold, cycle, step };

struct Case {
  Kind kind;
  const Mode* mode;
};

std::string stage_json(const Case& c) {
  const Mode& m = *c.mode;
  const std::string control = std::string("\"control\": \"") + m.control + "\"";
  switch (c.kind) {
    case Kind::ramp:
      return R"({"kind": "ramp", )" + control + R"(, "rate": ")" + m.rate + R"(", "duration": "1 s"})";
    case Kind::hold:
      return R"({"kind": "hold", )" + control + R"(, "duration": "1 s"})";
    case Kind::cycle:
      return R"({"kind": "cycle", )" + control + R"(, "mean": ")" + m.mean + R"(", "amplitude": ")" + m.amplitude +
             R"(", "frequency": "2 Hz", "count": 4, "acquisition": {"rate": "500 Hz"}})";
    case Kind::step:
      return R"({"kind": "step", )" + control + R"(, "by": ")" + m.step + R"(", "rate": ")" + m.step_rate + R"("})";
  }
  return "";
}

struct Observed : engine::RunObserver {
  std::vector<record::RecordedSample> samples;
  std::vector<record::RunEvent> events;
  void on_sample(const record::RecordedSample& s) override { samples.push_back(s); }
  void on_event(const record::RunEvent& e) override { events.push_back(e); }
};

class AllStages : public ::testing::TestWithParam<Case> {};

TEST_P(AllStages, DoesWhatTheStageSays) {
  const Case c = GetParam();
  const Mode& m = *c.mode;
  const std::string text = R"({"format": "pressrig-protocol/1", "name": "all-stages",
      "sample": {"cup_diameter": "5.08 cm", "height": "7.62 cm"},
      "limits": {"max_load": "50 kN", "max_stroke": "10 mm", "max_rate": "120 mm/min"},
      "acquisition": {"rate": "200 Hz"},
      "stages": [{"name": "contact", "kind": "ramp", "control": "position", "to": "0.05 mm", "rate": "0.1 mm/s"},
                 {"name": "settle", "kind": "hold", "control": "position", "duration": "0.5 s"},
                 )" + stage_json(c) + "]}";
  const auto plan = protocol::load_protocol_text(text, "all-stages.json");
  SimPressOptions options;
  options.specimen_model = "elastic";
  SimPress press(options);
  engine::RunEngine engine(plan, press,
                           std::make_shared<spdlog::logger>("t", std::make_shared<spdlog::sinks::null_sink_mt>()));
  Observed observed;
  engine.add_observer(observed);
  std::atomic<bool> no_abort{false};
  const auto outcome = engine.run(no_abort);
  ASSERT_EQ(outcome.status, record::EndStatus::completed) << outcome.message;

  std::vector<double> values;
  for (const auto& s : observed.samples)
    if (s.stage == 2) values.push_back(s.*m.channel);
  ASSERT_GT(values.size(), 20u);
  double before = 0;
  for (const auto& s : observed.samples)
    if (s.stage == 1) before = s.*m.channel;  // the last settled value
  std::string end_reason;
  for (const auto& e : observed.events)
    if (e.kind == record::EventKind::stage_end && e.stage == 2) end_reason = e.message;

  switch (c.kind) {
    case Kind::ramp:
      EXPECT_NE(end_reason.find("duration"), std::string::npos) << end_reason;
      EXPECT_NEAR(values.back() - before, m.rate_si * 1.0, 0.1 * m.rate_si);
      break;
    case Kind::hold:
      for (const double v : values) EXPECT_NEAR(v, before, m.hold_tolerance);
      break;
    case Kind::step:
      EXPECT_NE(end_reason.find("target reached"), std::string::npos) << end_reason;
      EXPECT_NEAR(values.back() - before, m.step_si, 0.05 * m.step_si);
      break;
    case Kind::cycle: {
      EXPECT_NE(end_reason.find("cycles"), std::string::npos) << end_reason;
      const auto late = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 4);  // after the first cycle
      const auto [low, high] = std::minmax_element(late, values.end());
      EXPECT_NEAR(*high, m.mean_si + m.amplitude_si, 0.08 * m.amplitude_si);
      EXPECT_NEAR(*low, m.mean_si - m.amplitude_si, 0.08 * m.amplitude_si);
      break;
    }
  }
}

std::vector<Case> every_case() {
  std::vector<Case> cases;
  for (const Kind kind : {Kind::ramp, Kind::hold, Kind::cycle, Kind::step})
    for (const Mode& mode : modes) cases.push_back({kind, &mode});
  return cases;
}

std::string case_name(const ::testing::TestParamInfo<Case>& info) {
  static const char* kinds[] = {"ramp", "hold", "cycle", "step"};
  return std::string(kinds[static_cast<int>(info.param.kind)]) + "_" + info.param.mode->control;
}

INSTANTIATE_TEST_SUITE_P(KindsAndControls, AllStages, ::testing::ValuesIn(every_case()), case_name);

}  // namespace
}  // namespace pressrig
