#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

#include "protocol/load_protocol.hpp"
#include "protocol/sha256.hpp"

namespace {

using namespace pressrig::protocol;
using pressrig::frame::Channel;
using pressrig::frame::ControlMode;
using pressrig::frame::SegmentKind;

const double cup_area = std::numbers::pi * 0.0508 * 0.0508 / 4.0;

// A valid protocol around the given stages; `extra` adds top-level members (with a trailing comma).
std::string protocol_with(const std::string& stages, const std::string& extra = "") {
  return R"({
  "format": "pressrig-protocol/1",
  "name": "test",
  )" + extra + R"(
  "sample": {"cup_diameter": "5.08 cm", "height": "7.62 cm", "grain_diameter": "355 um", "mass": "0.232 kg",
             "material": {"name": "glass", "density": "2500 kg/m3"}},
  "limits": {"max_load": "300 kN", "max_stress": "10 MPa", "max_stroke": "20 mm", "max_rate": "60 mm/min"},
  "stages": )" + stages + "\n}\n";
}

StagePlan compile(const std::string& text, const LoadOptions& options = {}) {
  return load_protocol_text(text, "test.json", options);
}

std::vector<Diagnostic> problems(const std::string& text, const LoadOptions& options = {}) {
  try {
    compile(text, options);
  } catch (const ProtocolError& error) {
    return error.diagnostics();
  }
  ADD_FAILURE() << "the protocol compiled";
  return {};
}

bool has_problem(const std::vector<Diagnostic>& diagnostics, const std::string& pointer, const std::string& fragment) {
  for (const auto& d : diagnostics) {
    if (d.pointer == pointer && d.message.find(fragment) != std::string::npos) return true;
  }
  return false;
}

std::string all_messages(const std::vector<Diagnostic>& diagnostics) { return format(diagnostics); }

TEST(Compile, SampleGivesAreaVolumeFractionAndGeometry) {
  const auto plan = compile(protocol_with(R"([{"kind": "hold", "control": "load", "duration": "1 s"}])"));
  EXPECT_NEAR(plan.sample.area(), cup_area, 1e-12);
  EXPECT_NEAR(plan.sample.area() * 1e4, 20.27, 0.01);
  EXPECT_NEAR(plan.sample.volume_fraction(0.0762), 0.60, 0.005);
  EXPECT_GT(plan.sample.volume_fraction(0.0750), plan.sample.volume_fraction(0.0762));
  EXPECT_EQ(plan.sample.material, "glass");
  EXPECT_DOUBLE_EQ(plan.sample.geometry().height, 0.0762);
  EXPECT_DOUBLE_EQ(plan.sample.geometry().grain_diameter, 355e-6);
}

TEST(Compile, MaxLoadIsTheTighterOfLoadAndStressLimits) {
  const auto plan = compile(protocol_with(R"([{"kind": "hold", "control": "load", "duration": "1 s"}])"));
  EXPECT_NEAR(plan.limits.max_load, 10e6 * cup_area, 1e-6);
  EXPECT_DOUBLE_EQ(plan.limits.max_stroke, 0.02);
  EXPECT_NEAR(plan.limits.max_rate, 1e-3, 1e-15);
}

TEST(Compile, MapsStageKindsAndControlsToSegments) {
  const auto plan = compile(protocol_with(R"([
    {"name": "r", "kind": "ramp", "control": "position", "to": "1 mm", "rate": "1 mm/min"},
    {"name": "h", "kind": "hold", "control": "load", "duration": "5 s"},
    {"name": "c", "kind": "cycle", "control": "load", "mean": "500 N", "amplitude": "100 N", "frequency": "2 Hz",
     "count": 7},
    {"name": "s", "kind": "step", "control": "strain", "to": "2e-3", "rate": "1e-3 1/s"}])"));
  ASSERT_EQ(plan.stages.size(), 4u);
  EXPECT_EQ(plan.stages[0].segment.kind, SegmentKind::ramp);
  EXPECT_EQ(plan.stages[0].segment.mode, ControlMode::position);
  EXPECT_DOUBLE_EQ(plan.stages[0].segment.target, 1e-3);
  EXPECT_NEAR(plan.stages[0].segment.rate, 1e-3 / 60, 1e-15);
  EXPECT_EQ(plan.stages[1].segment.kind, SegmentKind::hold);
  EXPECT_EQ(plan.stages[1].segment.mode, ControlMode::load);
  EXPECT_EQ(plan.stages[2].segment.kind, SegmentKind::sine);
  EXPECT_EQ(plan.stages[2].segment.cycles, 7u);
  EXPECT_DOUBLE_EQ(plan.stages[2].segment.frequency, 2.0);
  EXPECT_EQ(plan.stages[3].segment.kind, SegmentKind::step);
  EXPECT_EQ(plan.stages[3].segment.mode, ControlMode::strain);
  EXPECT_DOUBLE_EQ(plan.stages[3].segment.rate, 1e-3);
  for (std::uint32_t i = 0; i < plan.stages.size(); ++i) {
    EXPECT_EQ(plan.stages[i].index, i);
    EXPECT_EQ(plan.stages[i].segment.tag, i);
    EXPECT_EQ(plan.stages[i].source_pointer, "/stages/" + std::to_string(i));
  }
}

TEST(Compile, StressControlRunsAsLoadWithTheSampleArea) {
  const auto plan = compile(protocol_with(R"([
    {"kind": "cycle", "control": "stress", "mean": "1 MPa", "amplitude": "0.5 MPa", "frequency": "1 Hz",
     "count": 3},
    {"name": "down", "kind": "ramp", "control": "stress", "to": "0.1 MPa", "rate": "0.01 MPa/s",
     "until": "stress <= 0.2 MPa"}])"));
  const auto& cycle = plan.stages[0];
  EXPECT_EQ(cycle.control, StageControl::stress);
  EXPECT_EQ(cycle.segment.mode, ControlMode::load);
  EXPECT_NEAR(cycle.segment.mean, 1e6 * cup_area, 1e-9);
  EXPECT_NEAR(cycle.segment.amplitude, 0.5e6 * cup_area, 1e-9);
  const auto& ramp = plan.stages[1];
  EXPECT_NEAR(ramp.segment.target, 0.1e6 * cup_area, 1e-9);
  EXPECT_NEAR(ramp.segment.rate, 0.01e6 * cup_area, 1e-9);
  ASSERT_EQ(ramp.segment.until.size(), 1u);
  EXPECT_EQ(ramp.segment.until[0].channel, Channel::load);
  EXPECT_NEAR(ramp.segment.until[0].threshold, 0.2e6 * cup_area, 1e-9);
}

TEST(Compile, EstimatesDurations) {
  const auto plan = compile(protocol_with(R"([
    {"name": "load", "kind": "ramp", "control": "load", "to": "1000 N", "rate": "20 N/s"},
    {"name": "hold", "kind": "hold", "control": "load", "duration": "1 min"},
    {"name": "cycle", "kind": "cycle", "control": "load", "mean": "1000 N", "amplitude": "500 N",
     "frequency": "2 Hz", "count": 100},
    {"name": "unload", "kind": "ramp", "control": "load", "to": "200 N", "rate": "40 N/s"},
    {"name": "approach", "kind": "ramp", "control": "position", "rate": "1 mm/min", "until": "load >= 2 kN"},
    {"name": "step", "kind": "step", "control": "strain", "by": "1.76e-3", "rate": "9.8e-3 1/s"},
    {"name": "absolute", "kind": "step", "control": "position", "to": "1 mm", "rate": "1 mm/min"}])"));
  EXPECT_DOUBLE_EQ(plan.stages[0].estimated_duration, 50.0);   // from the unloaded start
  EXPECT_DOUBLE_EQ(plan.stages[1].estimated_duration, 60.0);
  EXPECT_DOUBLE_EQ(plan.stages[2].estimated_duration, 50.0);   // count / frequency
  EXPECT_DOUBLE_EQ(plan.stages[3].estimated_duration, 20.0);   // whole cycles end at the mean, 1000 N
  EXPECT_TRUE(std::isnan(plan.stages[4].estimated_duration));  // depends on the specimen
  EXPECT_NEAR(plan.stages[5].estimated_duration, 1.76e-3 / 9.8e-3, 1e-12);
  EXPECT_TRUE(std::isnan(plan.stages[6].estimated_duration));  // start position unknown
  EXPECT_NEAR(plan.estimated_duration, 50 + 60 + 50 + 20 + 1.76e-3 / 9.8e-3, 1e-9);
}

TEST(Compile, DurationCapsTheEstimate) {
  const auto plan = compile(protocol_with(R"([
    {"kind": "ramp", "control": "load", "to": "1000 N", "rate": "1 N/s", "duration": "10 s"}])"));
  EXPECT_DOUBLE_EQ(plan.stages[0].estimated_duration, 10.0);
}

// From a start the protocol cannot know, a stage with a target ends on it or on its duration, whichever comes
// first: unknown, not its duration (smoke.json's 3 s stress step took 1.1 s, and validate's total counted 3 s
// until 2026-12-25). A ramp that only its duration ends lasts its duration from any start.
TEST(Compile, ATargetFromAnUnknownStartLeavesTheEstimateUnknownUnderItsDuration) {
  const auto plan = compile(protocol_with(R"([
    {"name": "contact", "kind": "ramp", "control": "position", "rate": "1 mm/min", "until": "load >= 10 N"},
    {"name": "press", "kind": "step", "control": "position", "to": "1 mm", "rate": "1 mm/min", "duration": "3 s"},
    {"name": "creep", "kind": "ramp", "control": "position", "rate": "1 mm/min", "duration": "4 s"}])"));
  EXPECT_TRUE(std::isnan(plan.stages[1].estimated_duration)) << plan.stages[1].estimated_duration;
  EXPECT_DOUBLE_EQ(plan.stages[2].estimated_duration, 4.0);
  EXPECT_DOUBLE_EQ(plan.estimated_duration, 4.0);
}

TEST(Compile, PeakLoadCoversTargetsCyclesAndConditions) {
  const auto plan = compile(protocol_with(R"([
    {"name": "a", "kind": "ramp", "control": "position", "rate": "1 mm/min", "until": "stress >= 1 MPa"},
    {"name": "b", "kind": "cycle", "control": "stress", "mean": "2 MPa", "amplitude": "1.5 MPa",
     "frequency": "1 Hz", "count": 2},
    {"name": "c", "kind": "step", "control": "load", "to": "100 N", "rate": "10 N/s"}])"));
  EXPECT_NEAR(plan.peak_load, 3.5e6 * cup_area, 1e-6);
}

TEST(Compile, RelativeStepsCheckTheAbsoluteTargetWhenTheStartIsKnown) {
  const auto ok = compile(protocol_with(R"([
    {"name": "up", "kind": "step", "control": "load", "to": "19 kN", "rate": "1 kN/s"},
    {"name": "more", "kind": "step", "control": "load", "by": "1 kN", "rate": "1 kN/s"}])"));
  EXPECT_TRUE(ok.stages[1].segment.target_is_relative);
  EXPECT_DOUBLE_EQ(ok.stages[1].segment.target, 1000.0);
  EXPECT_DOUBLE_EQ(ok.stages[1].estimated_duration, 1.0);
  EXPECT_NEAR(ok.peak_load, 20000.0, 1e-9);

  const auto too_far = problems(protocol_with(R"([
    {"name": "up", "kind": "step", "control": "load", "to": "19 kN", "rate": "1 kN/s"},
    {"name": "more", "kind": "step", "control": "load", "by": "2 kN", "rate": "1 kN/s"}])"));
  EXPECT_TRUE(has_problem(too_far, "/stages/1/by", "stage \"more\": target 21 kN is above the limit max load"))
      << all_messages(too_far);
}

TEST(Compile, AnIncrementWiderThanTheWholeRangeIsRefusedWhereverTheStageStarts) {
  // After a ramp "until", the start is not known; 0.6 of a 76.2 mm sample is 45.7 mm, more than the 40 mm
  // between -20 mm and 20 mm, and 400 kN is more than the whole 0 .. 300 kN.
  const auto found = problems(protocol_with(R"([
    {"name": "seat", "kind": "ramp", "control": "position", "rate": "1 mm/min", "until": "load >= 1 kN"},
    {"name": "jump", "kind": "step", "control": "strain", "by": "0.6", "rate": "1e-3 1/s"},
    {"name": "heave", "kind": "step", "control": "load", "by": "400 kN", "rate": "1 kN/s"}])"));
  EXPECT_TRUE(
      has_problem(found, "/stages/1/by",
                  "stage \"jump\": increment 0.6 needs 45.72 mm of travel, more than the whole stroke "
                  "range (-20 mm to 20 mm), from any start"))
      << all_messages(found);
  EXPECT_TRUE(has_problem(found, "/stages/2/by",
                          "stage \"heave\": increment 400 kN is more than the whole load range"))
      << all_messages(found);
  // within the range, the start decides, and only the run's limits can tell
  compile(protocol_with(R"([
    {"name": "seat", "kind": "ramp", "control": "position", "rate": "1 mm/min", "until": "load >= 1 kN"},
    {"name": "jump", "kind": "step", "control": "strain", "by": "0.3", "rate": "1e-3 1/s"}])"));
}

TEST(Compile, AStepByNothingIsRefused) {
  // A step strain of 0 ran, and its "relaxation" was fitted to the load cell's noise.
  const auto found = problems(protocol_with(R"([
    {"name": "seat", "kind": "ramp", "control": "position", "rate": "1 mm/min", "until": "load >= 1 kN"},
    {"name": "jump", "kind": "step", "control": "strain", "by": "0", "rate": "1e-3 1/s"},
    {"name": "push", "kind": "step", "control": "load", "by": "-0 kN", "rate": "1 kN/s"}])"));
  EXPECT_TRUE(has_problem(found, "/stages/1/by", "stage \"jump\": a step by 0 does not move"))
      << all_messages(found);
  EXPECT_TRUE(has_problem(found, "/stages/2/by", "stage \"push\": a step by 0 N does not move"))
      << all_messages(found);
  EXPECT_EQ(found.size(), 2u) << all_messages(found);
}

TEST(Compile, ReportsEveryLimitViolationWithTheStageNamed) {
  const auto found = problems(protocol_with(R"([
    {"name": "fast", "kind": "ramp", "control": "position", "rate": "2 mm/s", "until": "load >= 1 kN"},
    {"name": "far", "kind": "step", "control": "position", "to": "30 mm", "rate": "1 mm/min"},
    {"name": "heavy", "kind": "cycle", "control": "stress", "mean": "8 MPa", "amplitude": "4 MPa",
     "frequency": "1 Hz", "count": 1},
    {"name": "deep", "kind": "step", "control": "strain", "to": "0.5", "rate": "1e-4 1/s"}])"));
  EXPECT_EQ(found.size(), 4u) << all_messages(found);
  EXPECT_TRUE(has_problem(found, "/stages/0/rate", "stage \"fast\": rate 120 mm/min is above the limit max rate 60 mm/min"));
  EXPECT_TRUE(has_problem(found, "/stages/1/to", "stage \"far\": target 30 mm is beyond the limit max stroke"));
  EXPECT_TRUE(has_problem(found, "/stages/2/amplitude", "stage \"heavy\": the cycle's peak 12 MPa"));
  EXPECT_TRUE(has_problem(found, "/stages/3/to", "stage \"deep\": target 0.5 needs 38.1 mm of travel"));
}

TEST(Compile, SweepExpandsStagesWithIndexedNames) {
  const auto plan = compile(protocol_with(R"([
    {"name": "start", "kind": "hold", "control": "load", "duration": "1 s"},
    {"sweep": "ladder", "for": "mean", "values": ["0.5 MPa", "1 MPa", "2 MPa"], "stages": [
      {"name": "approach", "kind": "ramp", "control": "position", "rate": "1 mm/min", "until": "stress >= $mean"},
      {"name": "oscillate", "kind": "cycle", "control": "stress", "mean": "$mean", "amplitude": "$mean",
       "frequency": "1 Hz", "count": 10}]}])"));
  ASSERT_EQ(plan.stages.size(), 7u);
  EXPECT_EQ(plan.stages[1].name, "ladder[0]/approach");
  EXPECT_EQ(plan.stages[4].name, "ladder[1]/oscillate");
  EXPECT_EQ(plan.stages[6].name, "ladder[2]/oscillate");
  EXPECT_EQ(plan.stages[6].source_pointer, "/stages/1/stages/1");
  EXPECT_EQ(plan.stages[6].index, 6u);
  const double means[] = {0.5e6, 1e6, 2e6};
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(plan.stages[1 + 2 * i].segment.until.at(0).threshold, means[i] * cup_area, 1e-9);
    EXPECT_NEAR(plan.stages[2 + 2 * i].segment.mean, means[i] * cup_area, 1e-9);
    EXPECT_NEAR(plan.stages[2 + 2 * i].segment.amplitude, means[i] * cup_area, 1e-9);
  }
}

TEST(Compile, NestedSweepsComposeNames) {
  const auto plan = compile(protocol_with(R"([
    {"sweep": "outer", "for": "a", "values": ["1 s", "2 s"], "stages": [
      {"sweep": "inner", "for": "b", "values": ["10 N", "20 N"], "stages": [
        {"name": "h", "kind": "hold", "control": "load", "duration": "$a", "until": "load >= $b"}]}]}])"));
  ASSERT_EQ(plan.stages.size(), 4u);
  EXPECT_EQ(plan.stages[3].name, "outer[1]/inner[1]/h");
  EXPECT_DOUBLE_EQ(plan.stages[2].segment.duration, 2.0);
  EXPECT_DOUBLE_EQ(plan.stages[2].segment.until.at(0).threshold, 10.0);
}

// Every bad value of a sweep is reported (the first had ended the sweep, though every problem is to be
// reported); a mistake that is not the value's is reported once, not once per value.
TEST(Compile, SweepErrorsAreReportedForEveryBadValueAndOnceOtherwise) {
  auto found = problems(protocol_with(R"([
    {"sweep": "s", "for": "x", "values": ["1 s", "2 s", "3 s"], "stages": [
      {"kind": "hold", "control": "load", "duration": "$x", "until": "load >= $x", "durration": "1 s"}]}])"));
  EXPECT_EQ(found.size(), 4u) << all_messages(found);
  EXPECT_TRUE(has_problem(found, "/stages/0/stages/0/until", "expected a force (N), got a time (s)"));
  EXPECT_TRUE(has_problem(found, "/stages/0/stages/0/until", "(from $x = \"3 s\", value 2 of sweep s)"));
  EXPECT_TRUE(has_problem(found, "/stages/0/stages/0/durration", "unknown key"));

  found = problems(protocol_with(R"([
    {"sweep": "s", "for": "m", "values": ["1 kN", "1 mm", "3 kN", "400 kN"], "stages": [
      {"kind": "hold", "control": "load", "duration": "1 s", "until": "load >= $m"}]}])"));
  EXPECT_EQ(found.size(), 2u) << all_messages(found);
  EXPECT_TRUE(has_problem(found, "/stages/0/stages/0/until", "got a length (m)"));
  EXPECT_TRUE(has_problem(found, "/stages/0/stages/0/until", "stage \"s[3]/hold\" waits for 400 kN, above"));
}

// The cap docs/protocol-format.md states: 100 000 stages once sweeps are expanded, the one beyond refused.
TEST(Compile, APlanHoldsAtMostOneHundredThousandStages) {
  const auto nested = [](const std::string& extra) {
    std::string values;
    for (int i = 0; i < 400; ++i) values += (i ? ", " : "") + std::string("\"1 s\"");
    std::string inner;
    for (int i = 0; i < 250; ++i) inner += (i ? ", " : "") + std::string("\"1 s\"");
    return protocol_with(R"([{"sweep": "a", "for": "x", "values": [)" + values +
                         R"(], "stages": [{"sweep": "b", "for": "y", "values": [)" + inner +
                         R"(], "stages": [{"kind": "hold", "control": "load", "duration": "$y"}]}]})" +
                         extra + "]");
  };
  EXPECT_EQ(compile(nested("")).stages.size(), 100000u);
  const auto found = problems(nested(R"(, {"kind": "hold", "control": "load", "duration": "1 s"})"));
  EXPECT_TRUE(has_problem(found, "/stages/1", "the plan has more than 100000 stages")) << all_messages(found);
}

const char* parametrised_stages = R"([
    {"name": "confine", "kind": "ramp", "control": "position", "rate": "0.1 mm/min", "until": "stress >= $p"},
    {"name": "cycle", "kind": "cycle", "control": "stress", "mean": "$p", "amplitude": "$p", "frequency": "1 Hz",
     "count": "$n"}])";

TEST(Compile, ParametersHaveDefaultsAndOverrides) {
  const std::string text = protocol_with(parametrised_stages, R"("parameters": {"p": "4 MPa", "n": 3600},)");
  const auto defaults = compile(text);
  EXPECT_NEAR(defaults.stages[0].segment.until.at(0).threshold, 4e6 * cup_area, 1e-9);
  EXPECT_EQ(defaults.stages[1].segment.cycles, 3600u);

  LoadOptions options;
  options.parameters["p"] = "1 MPa";
  options.parameters["n"] = "20";
  const auto overridden = compile(text, options);
  EXPECT_NEAR(overridden.stages[0].segment.until.at(0).threshold, 1e6 * cup_area, 1e-9);
  EXPECT_NEAR(overridden.stages[1].segment.mean, 1e6 * cup_area, 1e-9);
  EXPECT_EQ(overridden.stages[1].segment.cycles, 20u);
}

TEST(Compile, RejectsOverridesOfUndeclaredParameters) {
  const std::string text = protocol_with(parametrised_stages, R"("parameters": {"p": "4 MPa", "n": 3600},)");
  LoadOptions options;
  options.parameters["pressure"] = "1 MPa";
  const auto found = problems(text, options);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].file, "--set pressure");
  EXPECT_NE(found[0].message.find("known: n, p"), std::string::npos) << found[0].message;
}

TEST(Compile, BadOverrideIsReportedWhereItIsUsed) {
  const std::string text = protocol_with(parametrised_stages, R"("parameters": {"p": "4 MPa", "n": 3600},)");
  LoadOptions options;
  options.parameters["p"] = "1 mm";
  const auto found = problems(text, options);
  EXPECT_TRUE(has_problem(found, "/stages/1/mean", "from $p = \"1 mm\", set on the command line"))
      << all_messages(found);
}

// A value that passes its unit check but not its range says where it came from too (until 2026-12-25 only the
// unit errors did: "the rate must not be zero" named no parameter).
TEST(Compile, AnOutOfRangeOverrideSaysWhereItCameFrom) {
  const std::string text = protocol_with(R"([
    {"name": "confine", "kind": "ramp", "control": "position", "rate": "$r", "until": "stress >= 1 MPa"},
    {"name": "wait", "kind": "hold", "control": "stress", "duration": "$d"},
    {"name": "cycle", "kind": "cycle", "control": "stress", "mean": "2 MPa", "amplitude": "$a", "frequency": "$f",
     "count": 3, "acquisition": {"rate": "$s"}}])",
                                         R"("parameters": {"r": "1 mm/min", "d": "1 s", "a": "1 MPa", "f": "1 Hz",
                                            "s": "20 Hz"},)");
  LoadOptions options;
  options.parameters = {{"r", "0 mm/min"}, {"d", "0 s"}, {"a", "-1 MPa"}, {"f", "0 Hz"}, {"s", "0 Hz"}};
  const auto found = problems(text, options);
  for (const auto& [pointer, from] :
       std::vector<std::pair<std::string, std::string>>{{"/stages/0/rate", "from $r = \"0 mm/min\""},
                                                        {"/stages/1/duration", "from $d = \"0 s\""},
                                                        {"/stages/2/amplitude", "from $a = \"-1 MPa\""},
                                                        {"/stages/2/frequency", "from $f = \"0 Hz\""},
                                                        {"/stages/2/acquisition/rate", "from $s = \"0 Hz\""}})
    EXPECT_TRUE(has_problem(found, pointer, from + ", set on the command line")) << pointer << all_messages(found);
}

// The run file keeps a stage name in 255 bytes: two names of 301 bytes that differ in their last were one
// name in /plan until 2026-12-25. A sweep's prefixes count.
TEST(Compile, AStageNameLongerThanTheRunFileKeepsWholeIsRefused) {
  const std::string long_name(120, 'x');
  const auto found = problems(protocol_with(R"([
    {"sweep": "outer", "for": "v", "values": ["1 s"], "stages": [
      {"name": ")" + long_name + R"(", "kind": "hold", "control": "position", "duration": "$v"}]},
    {"name": ")" + long_name + R"(", "kind": "hold", "control": "position", "duration": "1 s"}])"));
  ASSERT_EQ(found.size(), 1u) << all_messages(found);
  EXPECT_TRUE(has_problem(found, "/stages/0/stages/0/name", "is 129 bytes long, sweep prefixes included"))
      << all_messages(found);
}

// A load condition a compression press meets at once ends its stage before it began: a cycle "until load >=
// 0 N" completed with no cycle and no sample until 2026-12-25.
TEST(Compile, ALoadConditionMetAtOnceIsRefused) {
  const auto found = problems(protocol_with(R"([
    {"kind": "cycle", "control": "load", "mean": "1 kN", "amplitude": "0.5 kN", "frequency": "1 Hz",
     "until": "load >= 0 N"}])"));
  EXPECT_TRUE(has_problem(found, "/stages/0/until", "ends at once on 0 N: the press only compresses"))
      << all_messages(found);
  const auto unloading = compile(protocol_with(R"([
    {"kind": "ramp", "control": "position", "rate": "1 mm/min", "until": "load >= 1 kN", "name": "load"},
    {"kind": "ramp", "control": "position", "rate": "-1 mm/min", "until": "load <= 0 N"}])"));
  EXPECT_EQ(unloading.stages.size(), 2u);  // unloading to zero is reached
}

// An inner sweep reusing an outer sweep's variable was told, until 2026-12-25, that it would hide "the
// parameter of the same name".
// "position <= -50 mm" and "strain <= -0.5" under a 10 mm stroke had passed unchecked: only ">=" thresholds
// were held against the stroke, though setpoints are checked against -max_stroke..max_stroke.
TEST(Compile, AThresholdBelowTheStrokeIsRefusedLikeOneAboveIt) {
  const auto found = problems(protocol_with(R"([
    {"kind": "ramp", "control": "position", "rate": "-1 mm/min", "until": "position <= -50 mm"},
    {"kind": "ramp", "control": "strain", "rate": "-1e-4 1/s", "until": ["strain <= -0.5", "load >= 1 kN"],
     "name": "back"},
    {"kind": "ramp", "control": "position", "rate": "-1 mm/min", "until": "position <= -19 mm", "name": "ok"}])"));
  EXPECT_TRUE(has_problem(found, "/stages/0/until", "waits for -50 mm, beyond the limit max stroke -20 mm"))
      << all_messages(found);
  EXPECT_TRUE(
      has_problem(found, "/stages/1/until/0", "waits for strain -0.5, beyond the limit max stroke -20 mm"))
      << all_messages(found);
  EXPECT_EQ(found.size(), 2u) << all_messages(found);
}

// A condition that the value the plan knows at a stage's start already meets ends the stage at once, as
// "load >= 0 N" does: "load <= 5 N" on the unloaded sample of the first stage, "load >= 500 N" in a hold
// after a ramp to 1 kN.
TEST(Compile, AConditionMetAtTheStagesKnownStartIsRefused) {
  auto found = problems(protocol_with(R"([
    {"kind": "ramp", "control": "position", "rate": "-1 mm/min", "until": "load <= 5 N"}])"));
  EXPECT_TRUE(
      has_problem(found, "/stages/0/until",
                  "ends at once on load <= 5 N: the load is 0 N at its start, which already meets it"))
      << all_messages(found);
  found = problems(protocol_with(R"([
    {"kind": "ramp", "control": "load", "to": "1 kN", "rate": "10 N/s"},
    {"kind": "hold", "control": "load", "until": "load >= 500 N", "duration": "10 s"},
    {"kind": "hold", "control": "strain", "until": "strain <= 1e-3", "duration": "10 s", "name": "s"}])"));
  EXPECT_TRUE(
      has_problem(found, "/stages/1/until", "ends at once on load >= 500 N: the load is 1 kN at its start"))
      << all_messages(found);
  EXPECT_EQ(found.size(), 1u) << all_messages(found);  // the strain is not known after a load stage
  // where the start depends on the specimen, the condition is the stage's end as written
  compile(protocol_with(R"([
    {"kind": "ramp", "control": "position", "rate": "1 mm/min", "until": "load >= 200 N", "name": "in"},
    {"kind": "ramp", "control": "position", "rate": "-1 mm/min", "until": "load <= 5 N", "name": "out"}])"));
}

TEST(Compile, AnInnerSweepReusingAnOuterOnesVariableIsToldSo) {
  const auto nested = problems(protocol_with(R"([
    {"sweep": "outer", "for": "v", "values": ["1 s"], "stages": [
      {"sweep": "inner", "for": "v", "values": ["2 s"], "stages": [
        {"kind": "hold", "control": "position", "duration": "$v"}]}]}])"));
  EXPECT_TRUE(has_problem(nested, "/stages/0/stages/0/for",
                          "would hide the variable of the same name of an enclosing sweep"))
      << all_messages(nested);
}

TEST(Compile, UnsignedRateOnlyWithATarget) {
  const auto plan = compile(protocol_with(R"([
    {"name": "load", "kind": "step", "control": "load", "to": "1 kN", "rate": "1 kN/s", "duration": "2 s"},
    {"name": "back", "kind": "ramp", "control": "position", "rate": "-1 mm/min", "until": "load <= 5 N"}])"));
  EXPECT_LT(plan.stages[1].segment.rate, 0.0);
  const auto found = problems(protocol_with(R"([
    {"name": "back", "kind": "ramp", "control": "position", "to": "1 mm", "rate": "-1 mm/min"}])"));
  EXPECT_TRUE(has_problem(found, "/stages/0/rate", "the rate must be positive"));
}

// The doc allows `comment` in every object that is not a parameter list; the material, the acquisition
// objects and the log object refused it as an unknown key.
TEST(Compile, ACommentIsAllowedInEveryObjectButAParameterList) {
  std::string text = protocol_with(R"([
    {"kind": "hold", "control": "load", "duration": "1 s", "comment": "c",
     "acquisition": {"log": {"first": "1 ms", "per_decade": 10, "comment": "c"}, "comment": "c"}},
    {"sweep": "s", "for": "v", "values": ["1 s"], "comment": "c",
     "stages": [{"kind": "hold", "control": "load", "duration": "$v", "comment": "c"}]}])",
                                   R"("acquisition": {"rate": "10 Hz", "comment": "c"}, "comment": "c",)");
  text.replace(text.find(R"("density": "2500 kg/m3")"), 23, R"("density": "2500 kg/m3", "comment": "c")");
  text.replace(text.find(R"("max_rate": "60 mm/min")"), 23, R"("max_rate": "60 mm/min", "comment": "c")");
  text.replace(text.find(R"("height": "7.62 cm")"), 19, R"("height": "7.62 cm", "comment": "c")");
  const auto plan = compile(text);
  EXPECT_EQ(plan.stages.size(), 2u);
  EXPECT_TRUE(plan.stages[0].acquisition.log_spaced);
  EXPECT_DOUBLE_EQ(plan.stages[1].acquisition.rate, 10.0);
}

TEST(Compile, AcquisitionDefaultsAndLogSpacing) {
  const auto plan = compile(protocol_with(R"([
    {"kind": "hold", "control": "load", "duration": "1 s"},
    {"name": "fast", "kind": "hold", "control": "load", "duration": "1 s", "acquisition": {"rate": "50 Hz"}},
    {"name": "relax", "kind": "hold", "control": "strain", "duration": "1000 s",
     "acquisition": {"log": {"first": "2 ms", "per_decade": 15}}}])",
                                          R"("acquisition": {"rate": "20 Hz"},)"));
  EXPECT_DOUBLE_EQ(plan.stages[0].segment.stream_rate, 20.0);
  EXPECT_FALSE(plan.stages[0].acquisition.log_spaced);
  EXPECT_DOUBLE_EQ(plan.stages[1].segment.stream_rate, 50.0);
  EXPECT_TRUE(plan.stages[2].acquisition.log_spaced);
  EXPECT_DOUBLE_EQ(plan.stages[2].acquisition.log_first, 2e-3);
  EXPECT_EQ(plan.stages[2].acquisition.log_per_decade, 15);
  EXPECT_DOUBLE_EQ(plan.stages[2].segment.stream_rate, 1000.0);
}

TEST(Compile, SlowUniformSamplingStreamsFasterAndKeepsItsRate) {
  const auto plan = compile(protocol_with(R"([
    {"name": "creep", "kind": "hold", "control": "load", "duration": "1 h", "acquisition": {"rate": "1 1/min"}},
    {"name": "edge", "kind": "hold", "control": "load", "duration": "1 s", "acquisition": {"rate": "1 Hz"}},
    {"name": "four", "kind": "hold", "control": "load", "duration": "1 s", "acquisition": {"rate": "4 Hz"}}])"));
  // A stage sampled once a minute still streams 10 times a second, so the link watchdog and the software
  // limits hear from the press; the engine keeps one sample a minute. So do 1 Hz and 4 Hz, on a stream whose
  // ticks fall on their instants: 10 and 20 Hz.
  EXPECT_DOUBLE_EQ(plan.stages[0].segment.stream_rate, slow_stream_rate);
  EXPECT_DOUBLE_EQ(plan.stages[0].acquisition.rate, 1.0 / 60.0);
  EXPECT_DOUBLE_EQ(plan.stages[1].segment.stream_rate, 10.0);
  EXPECT_DOUBLE_EQ(plan.stages[1].acquisition.rate, 1.0);
  EXPECT_DOUBLE_EQ(plan.stages[2].segment.stream_rate, 20.0);
  EXPECT_DOUBLE_EQ(plan.stages[2].acquisition.rate, 4.0);
}

TEST(Compile, ACupWhoseAreaOverflowsIsRefusedAtItsDiameter) {
  std::string text = protocol_with(R"([
    {"name": "press", "kind": "step", "control": "stress", "to": "1 MPa", "rate": "1 MPa/s"}])");
  text.replace(text.find("5.08 cm"), 7, "1e200 m");
  const auto found = problems(text);
  EXPECT_TRUE(
      has_problem(found, "/sample/cup_diameter", "the cup's area (pi d^2 / 4) is not a finite number"))
      << all_messages(found);
}

// An area or a load limit that is 0 in a double had left every stage unchecked, and the plan "valid" with
// no stage at all.
TEST(Compile, AnAreaOrALoadLimitThatUnderflowsToZeroIsRefusedAtItsField) {
  const std::string stages = R"([{"kind": "ramp", "control": "load", "to": "-5 kN", "rate": "1 N/s"}])";
  std::string tiny_cup = protocol_with(stages);
  tiny_cup.replace(tiny_cup.find("5.08 cm"), 7, "1e-170 m");
  auto found = problems(tiny_cup);
  EXPECT_TRUE(has_problem(found, "/sample/cup_diameter", "area (pi d^2 / 4) of \"1e-170 m\" is too small"))
      << all_messages(found);

  std::string tiny_stress = protocol_with(R"([{"kind": "hold", "control": "load", "duration": "1 s"}])");
  tiny_stress.replace(tiny_stress.find(R"("max_load": "300 kN", )"), 22, "");
  tiny_stress.replace(tiny_stress.find("10 MPa"), 6, "5e-324 Pa");
  found = problems(tiny_stress);
  EXPECT_TRUE(has_problem(found, "/limits/max_stress", "times the sample area is 0 N"))
      << all_messages(found);
}

// max_speed supervises the measured crosshead speed; below max_rate a stage at its largest allowed rate would
// trip it, so such limits are refused where they are written.
TEST(Compile, MaxSpeedIsReadAndMayNotBeBelowMaxRate) {
  std::string text = protocol_with(R"([{"kind": "hold", "control": "load", "duration": "1 s"}])");
  text.replace(text.find(R"("max_rate": "60 mm/min")"), 23,
               R"("max_rate": "60 mm/min", "max_speed": "90 mm/min")");
  EXPECT_NEAR(compile(text).limits.max_speed, 1.5e-3, 1e-15);
  text.replace(text.find("90 mm/min"), 9, "30 mm/min");
  const auto found = problems(text);
  EXPECT_TRUE(has_problem(found, "/limits/max_speed",
                          "below max_rate (60 mm/min): a stage at its largest allowed rate would trip it"))
      << all_messages(found);
}

TEST(Compile, NamesWithControlCharactersAreRefused) {
  // an escape sequence in a name acts on the operator's terminal; a NUL cuts it short in the HDF5 attribute
  std::string text = protocol_with(R"([{"name": "con\u0000tact", "kind": "hold", "control": "load",
                                        "duration": "1 s"}])");
  text.replace(text.find("\"name\": \"test\""), 14, "\"name\": \"te\\u001b[31mst\"");
  const auto found = problems(text);
  EXPECT_TRUE(has_problem(found, "/name", "the text holds a control character (U+001B)"))
      << all_messages(found);
  EXPECT_TRUE(has_problem(found, "/stages/0/name", "the text holds a control character (U+0000)"))
      << all_messages(found);
  // a C1 control (CSI, U+009B, acts as ESC [ on some terminals), in UTF-8
  std::string c1 =
      protocol_with(R"([{"name": "a\u009bb", "kind": "hold", "control": "load", "duration": "1 s"}])");
  EXPECT_TRUE(has_problem(problems(c1), "/stages/0/name", "the text holds a control character (U+009B)"));
  // a description may run over several lines
  std::string described = protocol_with(R"([{"kind": "hold", "control": "load", "duration": "1 s"}])",
                                        R"("description": "line one\nline two\tand a tab",)");
  EXPECT_EQ(compile(described).description, "line one\nline two\tand a tab");
}

TEST(Compile, RecordsTheSourceAndItsDigest) {
  const std::string text = protocol_with(R"([{"kind": "hold", "control": "load", "duration": "1 s"}])");
  const auto plan = compile(text);
  EXPECT_EQ(plan.source_text, text);
  EXPECT_EQ(plan.source_path, "test.json");
  EXPECT_EQ(plan.source_sha256, sha256_hex(text));
  EXPECT_EQ(plan.name, "test");
}

TEST(Compile, CollectsEveryProblemNotJustTheFirst) {
  const auto found = problems(protocol_with(R"([
    {"kind": "hold", "control": "load", "duraton": "1 s"},
    {"kind": "ramp", "control": "strain", "rate": "5 mm", "until": "strain >= 1e-3"},
    {"kind": "cycle", "control": "load", "mean": "1 kN", "frequency": "1 Hz", "count": 0}])"));
  EXPECT_TRUE(has_problem(found, "/stages/0/duraton", "unknown key \"duraton\""));
  EXPECT_TRUE(has_problem(found, "/stages/0", "a hold needs an end"));
  EXPECT_TRUE(has_problem(found, "/stages/1/rate", "expected a strain rate (1/s), got \"5 mm\""));
  EXPECT_TRUE(has_problem(found, "/stages/2", "missing required key \"amplitude\""));
  EXPECT_TRUE(has_problem(found, "/stages/2/count", "expected a positive whole number"));
}

// A kind, an unknown key, a control and a condition were repeated raw and whole: an OSC sequence in a kind
// retitled the terminal, and a 3000-character key came back whole. They are quoted, escaped and cut.
TEST(Compile, WhatAMessageRepeatsIsQuotedEscapedAndCut) {
  const std::string x3000(3000, 'x');
  const auto found = problems(protocol_with(R"([
    {"kind": "\u001b]0;pwned\u0007)" + x3000 +
                                            R"(", "control": "load", "duration": "1 s"},
    {"kind": "hold", "control": ")" + x3000 +
                                            R"(", "duration": "1 s"},
    {"kind": "hold", "control": "load", "duration": "1 s", "\u001b[31m)" +
                                            x3000 + R"(": 1},
    {"kind": "hold", "control": "load", "duration": "1 s",
     "until": ["\u001b[31mload >= 5 N", ")" +
                                            x3000 + R"(", "load => 5 N\u009b", "load >= 5 \u001bN"]}])"));
  ASSERT_EQ(found.size(), 7u) << all_messages(found);
  EXPECT_TRUE(has_problem(found, "/stages/0/kind", R"(unknown stage kind "\u001b]0;pwned\u0007xxx)"));
  EXPECT_TRUE(has_problem(found, "/stages/1/control", R"(unknown control "xxxx)"));
  EXPECT_TRUE(has_problem(found, "/stages/2/\x1b[31m" + x3000, R"(unknown key "\u001b[31mxxx)"));
  EXPECT_TRUE(has_problem(found, "/stages/3/until/0", R"(unknown channel "\u001b[31mload")"));
  EXPECT_TRUE(has_problem(found, "/stages/3/until/1", R"(got "xxxx)"));
  EXPECT_TRUE(has_problem(found, "/stages/3/until/2", R"(comparison >= or <= in "load => 5 N\xC2\x9B")"));
  EXPECT_TRUE(has_problem(found, "/stages/3/until/3", R"(at "\x1BN")"));
  for (const auto& d : found) {
    EXPECT_LT(d.message.size(), 200u) << d.message.substr(0, 300);
    EXPECT_EQ(d.message.find_first_of("\x1b\x07"), std::string::npos) << d.message.substr(0, 300);
  }
  const std::string shown = all_messages(found);
  EXPECT_EQ(shown.find_first_of("\x1b\x07"), std::string::npos);
  EXPECT_NE(shown.find("/stages/2/\\x1B[31mxxx"), std::string::npos) << shown.substr(0, 300);
  // The text cuts the long key in its pointer as in its message; the pointer itself stays whole for --json.
  std::istringstream lines(shown);
  for (std::string line; std::getline(lines, line);) EXPECT_LT(line.size(), 300u) << line.substr(0, 300);
}

// A parameter mentioned only in a comment or the description, where nothing is substituted, had counted as
// used, and a misspelt override passed the guard against unused parameters.
TEST(Compile, AParameterMentionedOnlyInACommentOrTheDescriptionIsNotUsed) {
  for (const std::string& mention : {std::string(R"("description": "at $confning",)"),
                                     std::string(R"("comment": {"note": ["at $confning"]},)")}) {
    const auto found = problems(protocol_with(R"([
      {"kind": "hold", "control": "load", "duration": "1 s", "comment": "hold at $confning"}])",
                                              R"("parameters": {"confning": "1 MPa"},)" + mention));
    EXPECT_TRUE(has_problem(found, "/parameters/confning", "parameter \"confning\" is not used"))
        << all_messages(found);
  }
}

// Counts are JSON integers (docs/protocol-format.md): "10" as text is refused; a parameter's text value (from
// --set) still counts.
TEST(Compile, ACountWrittenAsTextIsRefused) {
  const auto found = problems(protocol_with(R"([
    {"kind": "cycle", "control": "load", "mean": "1 kN", "amplitude": "0.1 kN", "frequency": "1 Hz",
     "count": "10"}])"));
  EXPECT_TRUE(has_problem(found, "/stages/0/count", "expected a positive whole number, got \"10\""))
      << all_messages(found);
}

// A string parameter ("n": "3600") had passed for a count through "$n", and a --set value with a space or a
// sign (" 3600", "+3600") too: counts are JSON integers. Only a --set value, text by nature, may give one, as
// digits only.
TEST(Compile, OnlyASetValueOfDigitsIsACountGivenAsText) {
  const auto with_count = [](const std::string& parameter) {
    return protocol_with(R"([
    {"kind": "cycle", "control": "load", "mean": "1 kN", "amplitude": "0.1 kN", "frequency": "1 Hz",
     "count": "$n"}])",
                         R"("parameters": {"n": )" + parameter + "},");
  };
  auto found = problems(with_count(R"("3600")"));
  EXPECT_TRUE(has_problem(found, "/stages/0/count",
                          "expected a positive whole number, got \"3600\" (from $n = \"3600\", parameter of "
                          "test.json); a count is a JSON integer (3600, not \"3600\")"))
      << all_messages(found);
  LoadOptions options;
  options.parameters["n"] = "3600";
  EXPECT_EQ(compile(with_count("10"), options).stages[0].segment.cycles, 3600u);
  for (const char* set : {" 3600", "3600 ", "+3600", "36 00", "-5", "0x10", ""}) {
    options.parameters["n"] = set;
    found = problems(with_count("10"), options);
    EXPECT_TRUE(has_problem(found, "/stages/0/count", "; a count given with --set is digits only"))
        << "--set n=\"" << set << "\": " << all_messages(found);
  }
}

// A press's segment holds at most 16 end conditions (the wire format's QUEUE): validate refuses more, with
// the place, where before only the run did, at the press, with no place.
TEST(Compile, AStageWithMoreEndConditionsThanAPressHoldsIsRefused) {
  const auto stage_with = [](int conditions) {
    std::string list;
    for (int i = 0; i < conditions; ++i)
      list += (i ? ", " : "") + ("\"load >= " + std::to_string(100 + i) + " N\"");
    return protocol_with(R"([{"kind": "ramp", "control": "position", "rate": "1 mm/min", "until": [)" + list +
                         "]}]");
  };
  EXPECT_EQ(compile(stage_with(16)).stages[0].segment.until.size(), 16u);
  const auto found = problems(stage_with(17));
  EXPECT_TRUE(has_problem(found, "/stages/0/until", "17 conditions, more than the 16"))
      << all_messages(found);
}

// A stage remembers where it is written, for the refusals only a press can make at run time (a sine faster
// than its servo loop runs): the file that holds it, a base file for a stage reached through `extends`.
TEST(Compile, EachStageKnowsItsPlaceInItsFile) {
  const auto plan = compile(protocol_with(
      "[\n    {\"kind\": \"hold\", \"control\": \"load\", \"duration\": \"1 s\"},"
      "\n  {\"name\": \"again\", \"kind\": \"hold\", \"control\": \"load\", \"duration\": \"2 s\"}]"));
  ASSERT_EQ(plan.stages.size(), 2u);
  EXPECT_EQ(plan.stages[0].source_place, "test.json:9:5");
  EXPECT_EQ(plan.stages[1].source_place, "test.json:10:3");
}

TEST(Compile, DiagnosticsCarryLineAndColumn) {
  const std::string text = protocol_with("[\n    {\"kind\": \"hold\", \"control\": \"load\", \"duration\": \"1 m\"}]");
  const auto found = problems(text);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].line, 9);
  EXPECT_EQ(found[0].column, 53);
  EXPECT_EQ(format(found[0]), "test.json:9:53: /stages/0/duration: " + found[0].message);
}

// A number beyond a double's range was located where its text first appears, which was inside a string as
// often ("x1e400"); it is located at the number.
TEST(LoadProtocol, ANumberBeyondRangeIsLocatedAtTheNumberNotInAString) {
  auto found = problems("{\n \"a\": \"x1e400\", \"v\": 1e400 }");
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(format(found[0]), "test.json:2:22: JSON value out of range: number overflow parsing '1e400'");
  found = problems("{\"a\": [\"-1e400\", 1, -1e400]}");
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].column, 21) << format(found[0]);
}

// A bare number below a double's range became 0 without a word ("to": 1e-400 a target of 0), where the
// string "1e-400" is refused; a subnormal number (1e-320) is a double still.
TEST(LoadProtocol, ANumberBelowADoublesRangeIsRefusedAtTheNumber) {
  const auto found = problems(protocol_with(R"([
    {"kind": "step", "control": "strain", "to": 1e-400, "rate": "1e-3 1/s"}])"));
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(format(found[0]),
            "test.json:9:49: JSON value out of range: '1e-400' is too small for a double (below about 5e-324): "
            "it would be 0");
  EXPECT_EQ(compile(protocol_with(R"([
    {"kind": "step", "control": "strain", "to": 1e-320, "rate": "1e-3 1/s"}])"))
                .stages[0]
                .segment.target,
            1e-320);
  compile(protocol_with(R"([{"kind": "step", "control": "strain", "to": 0e-400, "rate": "1e-3 1/s"}])"));
}

class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : path_(std::filesystem::temp_directory_path() / ("pressrig-protocol-" + name + "-" +
                                                        std::to_string(reinterpret_cast<std::uintptr_t>(this)))) {
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(path_ / name) << text;
    return (path_ / name).string();
  }

 private:
  std::filesystem::path path_;
};

TEST(Extends, ChildOverridesParametersAndNameOfItsBase) {
  TempDir dir("extends");
  dir.write("base.json", protocol_with(parametrised_stages, R"("parameters": {"p": "4 MPa", "n": 3600},)"));
  const auto child = dir.write("child.json", R"({"format": "pressrig-protocol/1", "extends": "base.json",
    "name": "child", "parameters": {"n": 10}})");
  const auto plan = load_protocol(child);
  EXPECT_EQ(plan.name, "child");
  EXPECT_EQ(plan.stages[1].segment.cycles, 10u);
  EXPECT_NEAR(plan.stages[1].segment.mean, 4e6 * cup_area, 1e-9);
  EXPECT_EQ(plan.source_path, child);

  LoadOptions options;
  options.parameters["p"] = "0.1 MPa";  // declared by the base, set through the child
  EXPECT_NEAR(load_protocol(child, options).stages[1].segment.mean, 0.1e6 * cup_area, 1e-9);
}

// A child that replaces the stages may leave some of its base's parameters unused: that is no misspelling
// of the child's, and the base is not the child author's to edit (a first version of the unused-parameter
// check refused it, at the base's lines).
TEST(Extends, AChildThatReplacesTheStagesMayLeaveItsBasesParametersUnused) {
  TempDir dir("extends-own-stages");
  dir.write("base.json", protocol_with(parametrised_stages, R"("parameters": {"p": "4 MPa", "n": 3600},)"));
  const auto child = dir.write("child.json", R"({"format": "pressrig-protocol/1", "extends": "base.json",
    "name": "child", "stages": [{"kind": "hold", "control": "position", "duration": "1 s"}]})");
  EXPECT_EQ(load_protocol(child).stages.size(), 1u);
}

TEST(Extends, ProblemsInTheBaseNameTheBaseFile) {
  TempDir dir("extends-bad");
  const auto base = dir.write("base.json", protocol_with(parametrised_stages, R"("parameters": {"p": "4 MPa", "n": 3600},)"));
  const auto child = dir.write("child.json", R"({"format": "pressrig-protocol/1", "extends": "base.json",
    "parameters": {"p": "4 mm"}})");
  try {
    load_protocol(child);
    FAIL();
  } catch (const ProtocolError& error) {
    ASSERT_FALSE(error.diagnostics().empty());
    EXPECT_EQ(error.diagnostics()[0].file, base);
    EXPECT_NE(error.diagnostics()[0].message.find("parameter of " + child), std::string::npos)
        << format(error.diagnostics());
  }
}

TEST(Extends, AStageOfTheBaseIsPlacedInTheBaseFile) {
  TempDir dir("extends-place");
  const auto base = dir.write(
      "base.json", protocol_with(parametrised_stages, R"("parameters": {"p": "4 MPa", "n": 3600},)"));
  const auto child = dir.write("child.json", R"({"format": "pressrig-protocol/1", "extends": "base.json"})");
  const auto plan = load_protocol(child);
  ASSERT_FALSE(plan.stages.empty());
  EXPECT_TRUE(plan.stages[0].source_place.starts_with(base + ":")) << plan.stages[0].source_place;
}

TEST(Extends, DetectsCycles) {
  TempDir dir("extends-cycle");
  dir.write("a.json", R"({"format": "pressrig-protocol/1", "extends": "b.json"})");
  const auto b = dir.write("b.json", R"({"format": "pressrig-protocol/1", "extends": "a.json"})");
  try {
    load_protocol(b);
    FAIL();
  } catch (const ProtocolError& error) {
    EXPECT_NE(format(error.diagnostics()).find("(a cycle)"), std::string::npos) << format(error.diagnostics());
  }
}

TEST(LoadProtocol, UnreadableFileIsAnIoError) {
  EXPECT_THROW(load_protocol("/nonexistent/protocol.json"), ProtocolIoError);
  EXPECT_THROW(load_protocol(std::filesystem::temp_directory_path().string()), ProtocolIoError);
}

}  // namespace
