#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <fstream>
#include <map>
#include <string>

#include "record/h5_attributes.hpp"
#include "record/run_file.hpp"
#include "record_fixtures.hpp"

namespace pressrig::record {
namespace {

using testing::compaction_plan;
using testing::run_metadata;
using testing::ScratchDirectory;
using testing::synthetic_sample;

void expect_sample_row(const SampleColumns& columns, std::size_t row, std::uint64_t i) {
  const RecordedSample expected = synthetic_sample(i);
  ASSERT_LT(row, columns.size());
  EXPECT_EQ(columns.time[row], expected.time);
  EXPECT_EQ(columns.position[row], expected.position);
  EXPECT_EQ(columns.load[row], expected.load);
  EXPECT_EQ(columns.stress[row], expected.stress);
  EXPECT_EQ(columns.strain[row], expected.strain);
  EXPECT_EQ(columns.setpoint[row], expected.setpoint);
  EXPECT_EQ(columns.stage[row], expected.stage);
  EXPECT_EQ(columns.sequence[row], expected.sequence);
}

// docs/file-format.md's tables of /sample and /data: what a reader that knows nothing of pressrig (HDFView,
// MATLAB, a NeXus tool) takes each number to be.
TEST(RunRecorderRoundTrip, EveryDatasetCarriesTheUnitsTheFormatDocumentGives) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("units.h5");
  {
    auto recorder = RunRecorder::create(path, compaction_plan(), run_metadata());
    for (std::uint64_t i = 0; i < 10; ++i) recorder->append(synthetic_sample(i));
    std::string error;
    ASSERT_TRUE(recorder->finish(EndStatus::completed, "done", error)) << error;
  }
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const auto attributes_of = [&](const std::string& name) {
    const hid_t object = H5Oopen(file, name.c_str(), H5P_DEFAULT);
    EXPECT_GE(object, 0) << name;
    if (object < 0) return std::map<std::string, std::string>{};
    auto attributes = h5::read_attributes(object, name);
    H5Oclose(object);
    return attributes;
  };
  const std::map<std::string, std::string> documented = {
      {"/sample/cup_diameter", "m"}, {"/sample/height", "m"},       {"/sample/grain_diameter", "m"},
      {"/sample/mass", "kg"},        {"/sample/density", "kg/m^3"}, {"/sample/area", "m^2"},
      {"/data/time", "s"},           {"/data/position", "m"},       {"/data/load", "N"},
      {"/data/stress", "Pa"},        {"/data/strain", "1"},         {"/data/stage", "1"},
      {"/data/sequence", "1"}};
  for (const auto& [name, units] : documented) {
    const auto attributes = attributes_of(name);
    EXPECT_EQ(attributes.count("units") ? attributes.at("units") : "(none)", units) << name;
    if (name.rfind("/data/", 0) == 0) {
      EXPECT_TRUE(attributes.count("long_name")) << name;
    }
  }
  // The setpoint's unit is the frame mode's, which the rows' stages say: the attribute names each.
  const auto setpoint = attributes_of("/data/setpoint");
  ASSERT_TRUE(setpoint.count("units"));
  for (const char* unit : {"m (position)", "N (load", "1 (strain)"})
    EXPECT_NE(setpoint.at("units").find(unit), std::string::npos) << setpoint.at("units");
  EXPECT_EQ(attributes_of("/events").at("time_units"), "s");
  const auto plan = attributes_of("/plan");
  for (const char* field : {"target_units", "rate_units", "mean_units", "amplitude_units", "frequency_units",
                            "cycles_units", "duration_units", "sample_rate_units", "stream_rate_units"})
    EXPECT_TRUE(plan.count(field)) << field;
  EXPECT_EQ(plan.at("frequency_units"), "Hz");
  EXPECT_EQ(plan.at("duration_units").substr(0, 2), "s ") << plan.at("duration_units");  // "s (NaN = ...)"
  H5Fclose(file);
}

TEST(RunRecorderRoundTrip, SamplesEventsPlanAndSampleBlockReadBackExactly) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("run.h5");
  // Not a multiple of the block size, so a partly filled block has to reach the file too.
  constexpr std::uint64_t count = 40'000 + 123;
  {
    auto recorder = RunRecorder::create(path, compaction_plan(), run_metadata());
    recorder->add_event({0.0, EventKind::run_start, -1, "run started"});
    for (std::uint64_t i = 0; i < count; ++i) recorder->append(synthetic_sample(i));
    recorder->add_event({1.5, EventKind::stage_end, 1, "cycles done"});
    recorder->add_event({2.0, EventKind::run_end, -1, ""});
    std::string error;
    ASSERT_TRUE(recorder->finish(EndStatus::completed, "all stages done", error)) << error;
    EXPECT_EQ(recorder->samples_written(), count);
  }

  const RunFile run = RunFile::open(path);
  ASSERT_EQ(run.samples().size(), count);
  for (std::uint64_t i : {std::uint64_t{0}, std::uint64_t{1}, std::uint64_t{16383}, std::uint64_t{16384},
                          count / 2, count - 1})
    expect_sample_row(run.samples(), i, i);
  for (std::size_t row = 0; row < count; ++row) {
    ASSERT_EQ(run.samples().sequence[row], row + 7) << "row " << row;
    ASSERT_EQ(run.samples().time[row], synthetic_sample(row).time) << "row " << row;
  }

  ASSERT_EQ(run.events().size(), 3u);
  EXPECT_EQ(run.events()[0].kind, "run_start");
  EXPECT_EQ(run.events()[0].stage, -1);
  EXPECT_EQ(run.events()[0].message, "run started");
  EXPECT_EQ(run.events()[1].time, 1.5);
  EXPECT_EQ(run.events()[1].kind, "stage_end");
  EXPECT_EQ(run.events()[1].stage, 1);
  EXPECT_EQ(run.events()[2].kind, "run_end");

  const auto plan = compaction_plan();
  ASSERT_EQ(run.plan().size(), 4u);
  EXPECT_EQ(run.plan()[0].name, "approach");
  EXPECT_EQ(run.plan()[0].kind, "ramp");
  EXPECT_EQ(run.plan()[0].control, "stress");
  EXPECT_EQ(run.plan()[0].target, 1013.5);
  EXPECT_EQ(run.plan()[0].rate, 10.0);
  EXPECT_TRUE(std::isnan(run.plan()[0].mean));
  EXPECT_EQ(run.plan()[1].name, "ladder[0]/oscillate");
  EXPECT_EQ(run.plan()[1].kind, "cycle");
  EXPECT_EQ(run.plan()[1].cycles, 3600u);
  EXPECT_EQ(run.plan()[1].frequency, 1.0);
  EXPECT_EQ(run.plan()[2].index, 2u);
  EXPECT_EQ(run.plan()[2].control, "strain");
  EXPECT_EQ(run.plan()[2].duration, 60.0);
  // which targets are increments, and the rates the stages keep and stream at (a probe found neither)
  EXPECT_FALSE(run.plan()[0].target_is_relative);
  EXPECT_TRUE(run.plan()[3].target_is_relative);
  EXPECT_EQ(run.plan()[3].target, 1.76e-3);
  EXPECT_EQ(run.plan()[0].sample_rate, 100.0);
  EXPECT_EQ(run.plan()[0].stream_rate, 100.0);
  EXPECT_EQ(run.plan()[1].sample_rate, 0.5);
  EXPECT_EQ(run.plan()[1].stream_rate, 10.0);
  EXPECT_TRUE(std::isnan(run.plan()[2].sample_rate));
  EXPECT_EQ(run.plan()[2].stream_rate, 1000.0);

  EXPECT_EQ(run.sample().cup_diameter, plan.sample.cup_diameter);
  EXPECT_EQ(run.sample().height, plan.sample.height);
  EXPECT_EQ(run.sample().grain_diameter, plan.sample.grain_diameter);
  EXPECT_EQ(run.sample().mass, plan.sample.mass);
  EXPECT_EQ(run.sample().density, plan.sample.density);
  EXPECT_EQ(run.sample().material, "glass beads");
}

TEST(RunRecorderAttributes, RootAttributesDescribeTheRunAndItsEnd) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("attributes.h5");
  const auto plan = compaction_plan();
  const auto meta = run_metadata();
  auto recorder = RunRecorder::create(path, plan, meta);
  recorder->append(synthetic_sample(0));

  // While the run goes on the file says so.
  EXPECT_EQ(RunFile::open(path).attribute("end_status"), "running");

  std::string error;
  ASSERT_TRUE(recorder->finish(EndStatus::limit_tripped, "load limit 300 kN", error)) << error;
  const RunFile run = RunFile::open(path);
  EXPECT_EQ(run.attribute("format"), "pressrig-run");
  EXPECT_EQ(run.attribute("format_version"), "1");
  EXPECT_EQ(run.attribute("software_version"), meta.software_version);
  EXPECT_EQ(run.attribute("start_time_utc"), meta.start_time_utc);
  EXPECT_EQ(run.attribute("press"), meta.press);
  EXPECT_EQ(run.attribute("press_uri"), "sim");
  EXPECT_EQ(run.attribute("specimen_model"), "elastic");
  EXPECT_EQ(run.attribute("seed"), "18446744073709551557");
  EXPECT_EQ(run.attribute("speed"), "max");
  EXPECT_EQ(run.attribute("protocol_name"), plan.name);
  EXPECT_EQ(run.attribute("protocol_path"), plan.source_path);
  EXPECT_EQ(run.attribute("protocol_text"), plan.source_text);
  EXPECT_EQ(run.attribute("protocol_sha256"), plan.source_sha256);
  EXPECT_EQ(run.attribute("end_status"), "limit_tripped");
  EXPECT_EQ(run.attribute("end_message"), "load limit 300 kN");
  EXPECT_EQ(run.attribute("end_time_utc").size(), 20u);  // YYYY-MM-DDThh:mm:ssZ
  EXPECT_EQ(run.attribute("end_time_utc").back(), 'Z');
  EXPECT_EQ(run.attribute("no_such_attribute"), "");
}

TEST(RunRecorderAttributes, EveryEndStatusIsWrittenByItsName) {
  ScratchDirectory scratch;
  for (EndStatus status : {EndStatus::completed, EndStatus::aborted, EndStatus::limit_tripped, EndStatus::failed}) {
    const std::string path = scratch.file(to_string(status) + ".h5");
    auto recorder = RunRecorder::create(path, compaction_plan(), run_metadata());
    std::string error;
    ASSERT_TRUE(recorder->finish(status, "", error)) << error;
    EXPECT_EQ(RunFile::open(path).attribute("end_status"), to_string(status));
  }
  EXPECT_EQ(to_string(EndStatus::limit_tripped), "limit_tripped");
  EXPECT_EQ(to_string(EventKind::press_event), "press_event");
}

TEST(RunRecorderLifecycle, DestroyingAnUnfinishedRecorderFinishesItAsFailedKeepingTheSamples) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("dropped.h5");
  {
    auto recorder = RunRecorder::create(path, compaction_plan(), run_metadata());
    for (std::uint64_t i = 0; i < 500; ++i) recorder->append(synthetic_sample(i));
  }
  const RunFile run = RunFile::open(path);
  EXPECT_EQ(run.attribute("end_status"), "failed");
  EXPECT_NE(run.attribute("end_message").find("destroyed"), std::string::npos);
  EXPECT_EQ(run.samples().size(), 500u);
}

TEST(RunRecorderLifecycle, SecondFinishFailsAndLaterAppendsAreIgnored) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("twice.h5");
  auto recorder = RunRecorder::create(path, compaction_plan(), run_metadata());
  recorder->append(synthetic_sample(0));
  std::string error;
  ASSERT_TRUE(recorder->finish(EndStatus::aborted, "operator", error)) << error;
  recorder->append(synthetic_sample(1));
  EXPECT_FALSE(recorder->finish(EndStatus::completed, "", error));
  EXPECT_NE(error.find("already"), std::string::npos);
  const RunFile run = RunFile::open(path);
  EXPECT_EQ(run.samples().size(), 1u);
  EXPECT_EQ(run.attribute("end_status"), "aborted");
}

TEST(RunRecorderStrings, LongMessagesAreCutAtACharacterBoundary) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("strings.h5");
  std::string long_message;
  while (long_message.size() < 400) long_message += "\xc3\xa9";  // "é", two bytes each
  auto recorder = RunRecorder::create(path, compaction_plan(), run_metadata());
  recorder->add_event({0.25, EventKind::press_event, 2, long_message});
  std::string error;
  ASSERT_TRUE(recorder->finish(EndStatus::completed, long_message + long_message + long_message, error)) << error;

  const RunFile run = RunFile::open(path);
  ASSERT_EQ(run.events().size(), 1u);
  const std::string& stored = run.events()[0].message;
  EXPECT_EQ(stored.size(), 254u);  // 255 bytes would split the 128th character
  EXPECT_EQ(stored, long_message.substr(0, 254));
  // end_message has 1024 bytes with its terminator: 1023 would split the 512th character
  const std::string end_message = run.attribute("end_message");
  EXPECT_EQ(end_message.size(), 1022u);
  EXPECT_EQ(end_message, (long_message + long_message + long_message).substr(0, 1022));
}

TEST(RunRecorderErrors, CreateInAMissingDirectoryNamesThePathAndTheSystemsReason) {
  const std::string path = "/nonexistent-pressrig-dir/sub/run.h5";
  try {
    RunRecorder::create(path, compaction_plan(), run_metadata());
    FAIL() << "create() succeeded in a missing directory";
  } catch (const RecorderError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_NE(message.find("cannot create the file: No such file or directory"), std::string::npos)
        << message;
  }
}

TEST(RunRecorderErrors, CreateOverADirectoryFails) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("is-a-directory.h5");
  std::filesystem::create_directory(path);
  EXPECT_THROW(RunRecorder::create(path, compaction_plan(), run_metadata()), RecorderError);
}

TEST(RunFileErrors, MissingAndForeignFilesAreReportedWithTheirName) {
  ScratchDirectory scratch;
  const std::string missing = scratch.file("missing.h5");
  try {
    RunFile::open(missing);
    FAIL() << "opened a missing file";
  } catch (const RecorderError& error) {
    EXPECT_NE(std::string(error.what()).find(missing), std::string::npos);
    EXPECT_NE(std::string(error.what()).find("no such file"), std::string::npos);
  }

  const std::string text = scratch.file("notes.h5");
  std::ofstream(text) << "this is not HDF5\n";
  try {
    RunFile::open(text);
    FAIL() << "opened a text file";
  } catch (const RecorderError& error) {
    EXPECT_NE(std::string(error.what()).find(text), std::string::npos);
    EXPECT_NE(std::string(error.what()).find("not a readable HDF5 file"), std::string::npos);
  }
}

}  // namespace
}  // namespace pressrig::record
