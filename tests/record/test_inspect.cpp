#include <gtest/gtest.h>
#include <hdf5.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "child_writer.hpp"
#include "cli/commands.hpp"
#include "cli/exit_codes.hpp"
#include "tests/support/event_damage.hpp"

namespace pressrig::cli {
namespace {

using record::testing::ScratchDirectory;
using record::testing::synthetic_sample;

struct Outcome {
  int code;
  std::string out;
  std::string err;
};

Outcome inspect(const Args& args) {
  std::ostringstream out, err;
  const int code = inspect_command(args, out, err);
  return {code, out.str(), err.str()};
}

// 3000 samples: 1000 in each of stages 0, 1, 2 (see synthetic_sample), and two events.
std::string write_completed_run(const ScratchDirectory& scratch) {
  const std::string path = scratch.file("completed.h5");
  auto recorder =
      record::RunRecorder::create(path, record::testing::compaction_plan(), record::testing::run_metadata());
  recorder->add_event({0.0, record::EventKind::run_start, -1, "go"});
  for (std::uint64_t i = 0; i < 3000; ++i) recorder->append(synthetic_sample(i));
  recorder->add_event({2.999, record::EventKind::run_end, -1, "done"});
  std::string error;
  EXPECT_TRUE(recorder->finish(record::EndStatus::completed, "all stages done", error)) << error;
  return path;
}

TEST(InspectCommand, SummarizesACompletedRunAsText) {
  ScratchDirectory scratch;
  const std::string path = write_completed_run(scratch);
  const Outcome result = inspect({path});
  ASSERT_EQ(result.code, exit_ok) << result.err;
  EXPECT_NE(result.out.find("compaction-test"), std::string::npos);
  EXPECT_NE(result.out.find(record::testing::compaction_plan().source_sha256), std::string::npos);
  EXPECT_NE(result.out.find("completed: all stages done"), std::string::npos);
  EXPECT_NE(result.out.find("sim: elastic specimen, seed 42"), std::string::npos);
  EXPECT_NE(result.out.find("seed 18446744073709551557"), std::string::npos);
  EXPECT_NE(result.out.find("glass beads"), std::string::npos);
  EXPECT_NE(result.out.find("samples         3000 from 0 s to 2.999 s"), std::string::npos) << result.out;
  EXPECT_NE(result.out.find("[1] ladder[0]/oscillate: 1000 samples, 1 s .. 1.999 s"), std::string::npos)
      << result.out;
  EXPECT_NE(result.out.find("run_end  done"), std::string::npos) << result.out;
  EXPECT_EQ(result.out.find("INTERRUPTED"), std::string::npos);
}

// A run on a frame over the wire: the host knows no seed or pace of that frame, so the file has none, and
// inspect says where the frame's own identity is instead of printing the embedded press's defaults.
TEST(InspectCommand, AWirePressRunRecordsNoSeedOfItsOwn) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("wire.h5");
  record::RunMetadata meta = record::testing::run_metadata();
  meta.press = "wire press tcp://127.0.0.1:5025 (pressrig SimulatedFrame (elastic, seed 5))";
  meta.press_uri = "tcp://127.0.0.1:5025";
  meta.specimen_model.clear();
  meta.seed.reset();
  meta.speed.clear();
  auto recorder = record::RunRecorder::create(path, record::testing::compaction_plan(), meta);
  for (std::uint64_t i = 0; i < 10; ++i) recorder->append(synthetic_sample(i));
  std::string error;
  ASSERT_TRUE(recorder->finish(record::EndStatus::completed, "done", error)) << error;

  const Outcome text = inspect({path});
  ASSERT_EQ(text.code, exit_ok) << text.err;
  EXPECT_NE(text.out.find("specimen model  not recorded: the frame was on the wire (its own is in press)"),
            std::string::npos)
      << text.out;
  EXPECT_EQ(text.out.find("seed 1,"), std::string::npos) << text.out;
  const Outcome json = inspect({"--json", path});
  ASSERT_EQ(json.code, exit_ok) << json.err;
  const auto report = nlohmann::json::parse(json.out);
  EXPECT_TRUE(report["seed"].is_null());
  EXPECT_EQ(report["speed"], "");
}

TEST(InspectCommand, JsonCarriesTheSameSummary) {
  ScratchDirectory scratch;
  const std::string path = write_completed_run(scratch);
  const Outcome result = inspect({"--json", path});
  ASSERT_EQ(result.code, exit_ok) << result.err;
  const auto report = nlohmann::json::parse(result.out);
  EXPECT_EQ(report["protocol_name"], "compaction-test");
  EXPECT_EQ(report["end_status"], "completed");
  EXPECT_EQ(report["interrupted"], false);
  EXPECT_EQ(report["seed"].get<std::uint64_t>(), 18446744073709551557ULL);
  EXPECT_EQ(report["format_version"], 1);
  EXPECT_EQ(report["samples"]["count"], 3000);
  EXPECT_EQ(report["samples"]["last_time"].get<double>(), synthetic_sample(2999).time);
  ASSERT_EQ(report["stages"].size(), 3u);
  EXPECT_EQ(report["stages"][2]["name"], "relax");
  EXPECT_EQ(report["stages"][2]["samples"], 1000);
  ASSERT_EQ(report["events"].size(), 2u);
  EXPECT_EQ(report["events"][0]["kind"], "run_start");

  double min_load = synthetic_sample(0).load, max_load = min_load;
  for (std::uint64_t i = 0; i < 3000; ++i) {
    min_load = std::min(min_load, synthetic_sample(i).load);
    max_load = std::max(max_load, synthetic_sample(i).load);
  }
  EXPECT_EQ(report["load"]["min"].get<double>(), min_load);
  EXPECT_EQ(report["load"]["max"].get<double>(), max_load);
  EXPECT_EQ(report["sample"]["cup_diameter"].get<double>(), 0.0508);
}

TEST(InspectCommand, JsonOfAFileWithInvalidUtf8IsStillJson) {
  // a stored string with a byte that is not UTF-8 (a file edited or corrupted by hand) made nlohmann's
  // dump() throw, and inspect --json exit 1 as an internal error
  ScratchDirectory scratch;
  const std::string path = scratch.file("latin1.h5");
  auto recorder =
      record::RunRecorder::create(path, record::testing::compaction_plan(), record::testing::run_metadata());
  recorder->add_event({0.0, record::EventKind::run_start, -1, "caf\xe9 started"});
  for (std::uint64_t i = 0; i < 10; ++i) recorder->append(synthetic_sample(i));
  std::string error;
  ASSERT_TRUE(recorder->finish(record::EndStatus::completed, "", error)) << error;
  const Outcome result = inspect({"--json", path});
  ASSERT_EQ(result.code, exit_ok) << result.err;
  const auto report = nlohmann::json::parse(result.out);
  EXPECT_NE(result.out.find("caf\xef\xbf\xbd started"), std::string::npos) << "U+FFFD in place of the byte";
  EXPECT_EQ(report["end_status"], "completed");
}

TEST(InspectCommand, SaysClearlyThatAKilledRunIsInterrupted) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("interrupted.h5");
  ASSERT_TRUE(record::testing::make_interrupted_run(path, 2000));

  const Outcome text = inspect({path});
  ASSERT_EQ(text.code, exit_ok) << text.err;
  EXPECT_NE(text.out.find("INTERRUPTED"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("samples         2000"), std::string::npos) << text.out;
  EXPECT_NE(text.err.find("interrupted"), std::string::npos);

  const auto report = nlohmann::json::parse(inspect({path, "--json"}).out);
  EXPECT_EQ(report["interrupted"], true);
  EXPECT_EQ(report["end_status"], "running");
  EXPECT_EQ(report["samples"]["count"], 2000);
}

// A file inspect calls DAMAGED exited 0 with nothing on stderr, as an intact one does, while its help
// promised exit 5 for a damaged file: a script checking the code took it for a whole run. It is still
// summarised.
TEST(InspectCommand, ADamagedFileIsSummarisedButExitsWithIoErrorSayingWhy) {
  ScratchDirectory scratch;
  const std::string path = write_completed_run(scratch);
  test::zero_event_rows(path, 1);

  const Outcome text = inspect({path});
  EXPECT_EQ(text.code, exit_io_error);
  EXPECT_NE(text.out.find("file            DAMAGED: /events holds 1 rows without a kind"), std::string::npos)
      << text.out;
  EXPECT_NE(text.out.find("samples         3000"), std::string::npos) << text.out;
  EXPECT_EQ(text.err,
            "pressrig inspect: '" + path +
                "' is DAMAGED: /events holds 1 rows without a kind after its last event; the summary is "
                "of what comes before them\n");

  const Outcome json = inspect({"--json", path});
  EXPECT_EQ(json.code, exit_io_error);
  EXPECT_TRUE(nlohmann::json::parse(json.out)["damaged"].get<bool>());
  EXPECT_NE(json.err.find("is DAMAGED"), std::string::npos) << json.err;
}

// A frame that held on its watchdog streamed its hold tagged with the stage it held in: inspect showed them
// all as that stage's samples. The stage's line says how many came after the event that ended the protocol
// (not after a note of the driver's own, a link resumed).
TEST(InspectCommand, AStageSaysHowManySamplesCameAfterTheEventThatEndedTheProtocol) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("held.h5");
  const std::string watchdog = "the frame reported watchdog: no line from the host for 2 s: holding";
  auto recorder =
      record::RunRecorder::create(path, record::testing::compaction_plan(), record::testing::run_metadata());
  for (std::uint64_t i = 0; i < 3000; ++i) recorder->append(synthetic_sample(i));
  recorder->add_event({0.5, record::EventKind::press_event, 0, "press: link resumed after 0.05 s"});
  recorder->add_event({1.5005, record::EventKind::press_event, 1, watchdog});
  std::string error;
  ASSERT_TRUE(recorder->finish(record::EndStatus::failed, watchdog, error)) << error;

  const Outcome text = inspect({path});
  ASSERT_EQ(text.code, exit_ok) << text.err;
  EXPECT_NE(text.out.find("[0] approach: 1000 samples, 0 s .. 0.999 s\n"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("[1] ladder[0]/oscillate: 1000 samples, 1 s .. 1.999 s; ended by press_event at "
                          "1.5005 s: 501 samples to then, 499 after it, before the safe ending began\n"),
            std::string::npos)
      << text.out;

  const auto report = nlohmann::json::parse(inspect({"--json", path}).out);
  EXPECT_EQ(report["stages"][1]["samples_after_ending"], 499);
  EXPECT_EQ(report["stages"][0]["samples_after_ending"], 0);
  EXPECT_EQ(report["protocol_ending"]["kind"], "press_event");
  EXPECT_EQ(report["protocol_ending"]["time"].get<double>(), 1.5005);
}

// The safe ending (tag 4 of a 4-stage plan) and a tag no stage has were counted as stages with samples: a
// tripped 2-stage run whose second stage never ran read "2 planned, 2 with samples".
TEST(InspectCommand, CountsOnlyPlannedStagesAndNamesTheSafeEndingAndAStrayTagApart) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("tripped.h5");
  auto recorder =
      record::RunRecorder::create(path, record::testing::compaction_plan(), record::testing::run_metadata());
  for (std::uint64_t i = 0; i < 30; ++i) {
    record::RecordedSample sample = synthetic_sample(i);
    sample.stage = i < 10 ? 0 : i < 20 ? 4 : 9;
    recorder->append(sample);
  }
  std::string error;
  ASSERT_TRUE(recorder->finish(record::EndStatus::limit_tripped, "software limit", error)) << error;

  const Outcome text = inspect({path});
  ASSERT_EQ(text.code, exit_ok) << text.err;
  EXPECT_NE(
      text.out.find("stages          4 planned, 1 with samples, + safe ending, + 1 tag of no stage in the "
                    "plan (9)\n"),
      std::string::npos)
      << text.out;
  EXPECT_NE(text.out.find("[4] (safe ending: the engine's unload): 10 samples"), std::string::npos)
      << text.out;
  EXPECT_NE(text.out.find("[9] (not in plan): 10 samples"), std::string::npos) << text.out;

  const auto report = nlohmann::json::parse(inspect({"--json", path}).out);
  EXPECT_EQ(report["planned_stages"], 4);
  EXPECT_EQ(report["planned_stages_with_samples"], 1);
  EXPECT_EQ(report["safe_ending_has_samples"], true);
  EXPECT_EQ(report["stray_stage_tags"], nlohmann::json::array({9}));
  EXPECT_EQ(report["stages"][1]["safe_ending"], true);
  EXPECT_EQ(report["stages"][2]["in_plan"], false);
}

// --json named the units of load and stress only ("sample": {"area": 0.00203, ...} and every time bare), and
// the text printed a mass and density the protocol never gave as "mass 0 kg, density 0 kg/m^3", and a sample
// of no material as "sample          : cup diameter ...". A grain diameter the protocol did not give read
// "grain diameter 0 m".
TEST(InspectCommand, NamesUnitsInJsonAndSaysWhatIsUnknownInText) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("bare.h5");
  protocol::StagePlan plan = record::testing::compaction_plan();
  plan.sample.material.clear();
  plan.sample.mass = 0.0;
  plan.sample.density = 0.0;
  plan.sample.grain_diameter = 0.0;
  auto recorder = record::RunRecorder::create(path, plan, record::testing::run_metadata());
  recorder->add_event({0.0, record::EventKind::run_start, -1, "go"});
  for (std::uint64_t i = 0; i < 10; ++i) recorder->append(synthetic_sample(i));
  std::string error;
  ASSERT_TRUE(recorder->finish(record::EndStatus::completed, "done", error)) << error;

  const Outcome text = inspect({path});
  ASSERT_EQ(text.code, exit_ok) << text.err;
  EXPECT_NE(text.out.find("sample          material not recorded: cup diameter 0.0508 m"), std::string::npos)
      << text.out;
  EXPECT_NE(text.out.find(", grain diameter unknown, mass unknown, density unknown, area "), std::string::npos)
      << text.out;

  const auto report = nlohmann::json::parse(inspect({"--json", path}).out);
  EXPECT_EQ(report["sample"]["units"]["area"], "m^2");
  EXPECT_EQ(report["sample"]["units"]["cup_diameter"], "m");
  EXPECT_EQ(report["sample"]["units"]["density"], "kg/m^3");
  EXPECT_EQ(report["sample"]["area"].get<double>(), plan.sample.area());  // the value stays where it was
  EXPECT_EQ(report["samples"]["units"], "s");
  EXPECT_EQ(report["stages"][0]["units"], "s");
  EXPECT_EQ(report["events"][0]["units"], "s");
  EXPECT_EQ(report["load"]["units"], "N");
}

TEST(InspectCommand, AFileThatIsNotHdf5IsAnIoError) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("notes.h5");
  std::ofstream(path) << "plain text\n";
  const Outcome result = inspect({path});
  EXPECT_EQ(result.code, exit_io_error);
  EXPECT_NE(result.err.find(path), std::string::npos);
  EXPECT_NE(result.err.find("not a readable HDF5 file"), std::string::npos) << result.err;
}

TEST(InspectCommand, AnHdf5FileOfAnotherKindIsAnIoError) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("other.h5");
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  H5Fclose(file);
  const Outcome result = inspect({path});
  EXPECT_EQ(result.code, exit_io_error);
  EXPECT_NE(result.err.find("not a pressrig run file"), std::string::npos) << result.err;
}

TEST(InspectCommand, AMissingFileIsAnIoErrorNamingIt) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("absent.h5");
  const Outcome result = inspect({path});
  EXPECT_EQ(result.code, exit_io_error);
  EXPECT_NE(result.err.find(path), std::string::npos);
  EXPECT_NE(result.err.find("no such file"), std::string::npos);
}

TEST(InspectCommand, BadArgumentsAreUsageErrorsAndHelpSucceeds) {
  EXPECT_EQ(inspect({}).code, exit_usage);
  EXPECT_EQ(inspect({"--yaml", "run.h5"}).code, exit_usage);
  EXPECT_EQ(inspect({"a.h5", "b.h5"}).code, exit_usage);
  const Outcome help = inspect({"--help"});
  EXPECT_EQ(help.code, exit_ok);
  EXPECT_NE(help.out.find("usage: pressrig inspect"), std::string::npos);
}

}  // namespace
}  // namespace pressrig::cli
