// `pressrig analyze` end to end: a run file written with RunRecorder, then the command's text and JSON.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "analysis/analysis_report.hpp"
#include "analysis/relaxation_fit.hpp"
#include "cli/commands.hpp"
#include "cli/exit_codes.hpp"
#include "record/run_recorder.hpp"
#include "tests/support/event_damage.hpp"

namespace pressrig::cli {
namespace {

namespace fs = std::filesystem;

constexpr double fill_height = 0.0762;
constexpr double diameter = 0.0508;
const double area = std::numbers::pi * diameter * diameter / 4.0;

class AnalyzeCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    directory_ =
        fs::temp_directory_path() / ("pressrig_analyze_" + std::to_string(::getpid()) + "_" +
                                     ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(directory_);
  }
  void TearDown() override { fs::remove_all(directory_); }

  std::string path(const std::string& name) const { return (directory_ / name).string(); }

  int run(const Args& args) {
    out_.str("");
    err_.str("");
    return analyze_command(args, out_, err_);
  }

  fs::path directory_;
  std::ostringstream out_, err_;
};

protocol::PlannedStage stage(std::uint32_t index, const char* name, protocol::StageKind kind,
                             protocol::StageControl control) {
  protocol::PlannedStage s;
  s.index = index;
  s.name = name;
  s.kind = kind;
  s.control = control;
  s.segment.tag = index;
  return s;
}

// Cycles at 0.5 MPa, a release to zero, then a 0.18 s strain step and a log-spaced relaxation hold.
void write_run(const std::string& file, bool with_analysable_stages,
               record::EndStatus end = record::EndStatus::completed, const std::string& end_message = "",
               const std::vector<record::RunEvent>& more_events = {}) {
  using protocol::StageControl;
  using protocol::StageKind;
  protocol::StagePlan plan;
  plan.name = "analyze-test";
  plan.sample.cup_diameter = diameter;
  plan.sample.height = fill_height;
  plan.sample.grain_diameter = 355e-6;
  plan.sample.mass = 0.6 * 2500.0 * area * fill_height;
  plan.sample.density = 2500.0;
  auto cycle = stage(1, "oscillate", StageKind::cycle, StageControl::stress);
  cycle.segment.kind = frame::SegmentKind::sine;
  cycle.segment.mode = frame::ControlMode::load;
  cycle.segment.mean = 0.5e6 * area;
  cycle.segment.amplitude = 0.5e6 * area;
  cycle.segment.frequency = 1.0;
  if (with_analysable_stages) {
    plan.stages = {stage(0, "load", StageKind::ramp, StageControl::stress), cycle,
                   stage(2, "release", StageKind::ramp, StageControl::stress),
                   stage(3, "step", StageKind::step, StageControl::strain),
                   stage(4, "relax", StageKind::hold, StageControl::strain)};
  } else {
    plan.stages = {stage(0, "approach", StageKind::ramp, StageControl::position)};
  }
  record::RunMetadata meta;
  meta.software_version = "test";
  auto recorder = record::RunRecorder::create(file, plan, meta);
  std::uint64_t sequence = 0;
  double clock = 0.0;
  auto add = [&](std::uint32_t tag, double dt, double stress, double strain) {
    record::RecordedSample s;
    clock += dt;
    s.time = clock;
    s.stress = stress;
    s.load = stress * area;
    s.strain = strain;
    s.position = strain * fill_height;
    s.stage = tag;
    s.sequence = sequence++;
    recorder->append(s);
  };
  for (int i = 0; i < 50; ++i) add(0, 0.1, 0.5e6 * (i + 1) / 50.0, 0.005);
  if (with_analysable_stages) {
    const double start = clock;
    recorder->add_event({start, record::EventKind::stage_start, 1, "oscillate"});
    for (int i = 0; i < 100 * 50; ++i) {
      const double t = clock + 0.02 - start;
      add(1, 0.02, 0.5e6 * (1 + std::sin(2 * std::numbers::pi * t)), 0.008 + 5e-5 * std::log(t));
    }
    for (int i = 0; i < 50; ++i) add(2, 0.1, 0.5e6 * (1.0 - (i + 1) / 50.0), 0.01);
    for (int i = 0; i < 18; ++i) add(3, 0.01, 0.2e6 * (i + 1) / 18.0, 0.01 + 1.76e-3 * (i + 1) / 18.0);
    const double step_end = clock;
    for (int k = 0; k <= 100; ++k) {
      const double t = 1e-2 * std::pow(10.0, k / 20.0);
      add(4, step_end + t - clock, 0.2e6 * analysis::relaxation_model(t, 0.9, 0.09, 2e-3, 1.4), 0.01176);
    }
  }
  for (const record::RunEvent& event : more_events) recorder->add_event(event);
  std::string error;
  ASSERT_TRUE(recorder->finish(end, end_message, error)) << error;
}

TEST_F(AnalyzeCommand, HelpAndUsageErrors) {
  EXPECT_EQ(run({"--help"}), exit_ok);
  EXPECT_NE(out_.str().find("usage: pressrig analyze"), std::string::npos);
  EXPECT_EQ(run({}), exit_usage);
  EXPECT_NE(err_.str().find("no run file"), std::string::npos);
  EXPECT_EQ(run({"a.h5", "--frobnicate"}), exit_usage);
  EXPECT_NE(err_.str().find("--frobnicate"), std::string::npos);
  EXPECT_EQ(run({"a.h5", "b.h5"}), exit_usage);
}

TEST_F(AnalyzeCommand, UnreadableFilesExitWithIoError) {
  EXPECT_EQ(run({path("missing.h5")}), exit_io_error);
  EXPECT_NE(err_.str().find("missing.h5"), std::string::npos);
  std::ofstream(path("not-a-run.h5")) << "this is not HDF5\n";
  EXPECT_EQ(run({path("not-a-run.h5")}), exit_io_error);
  EXPECT_TRUE(out_.str().empty());
  // A valid HDF5 file that is not a run file.
  const hid_t empty = H5Fcreate(path("empty.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(empty, 0);
  H5Fclose(empty);
  EXPECT_EQ(run({path("empty.h5")}), exit_io_error);
  EXPECT_NE(err_.str().find("empty.h5"), std::string::npos) << err_.str();
}

TEST_F(AnalyzeCommand, ReportsFitsSlopesAndVolumeFraction) {
  write_run(path("run.h5"), true);
  ASSERT_EQ(run({path("run.h5")}), exit_ok) << err_.str();
  const std::string text = out_.str();
  EXPECT_NE(text.find("Relaxation holds"), std::string::npos) << text;
  EXPECT_NE(text.find("fit ok"), std::string::npos) << text;
  EXPECT_NE(text.find("m per e-fold"), std::string::npos) << text;
  EXPECT_NE(text.find("volume fraction 0.60"), std::string::npos) << text;  // 0.6 / (1 - 0.01) = 0.606
  // A stress cycle's measured amplitude and mean in the unit it was given in, not in newtons beside MPa.
  EXPECT_NE(text.find("measured: amplitude 0.5 MPa, mean 0.5 MPa"), std::string::npos) << text;
  // The samples left out are the hold's first 0.18 s (t < T after the step's end), not the step's own:
  // t = 1e-2 10^(k/20) < 0.18 s for k = 0 .. 25.
  EXPECT_NE(text.find("(26 within the step's duration, 0.18 s, after its end left out)"), std::string::npos)
      << text;

  ASSERT_EQ(run({path("run.h5"), "--json"}), exit_ok) << err_.str();
  const nlohmann::json json = nlohmann::json::parse(out_.str());
  ASSERT_EQ(json["relaxations"].size(), 1u);
  const auto& fit = json["relaxations"][0]["fit"];
  EXPECT_EQ(fit["status"], "ok");
  EXPECT_NEAR(fit["tau1_s"]["value"].get<double>(), 1.4, 1e-3);
  EXPECT_NEAR(fit["C"]["value"].get<double>(), 2e-3, 1e-5);
  ASSERT_EQ(json["compactions"].size(), 1u);
  EXPECT_NEAR(json["compactions"][0]["log_slope"]["b_strain_per_efold"]["value"].get<double>(), 5e-5, 1e-6);
  EXPECT_NEAR(json["compactions"][0]["duration_s"].get<double>(), 100.0, 1e-9);  // from the stage_start event
  ASSERT_EQ(json["releases"].size(), 1u);
  EXPECT_NEAR(json["releases"][0]["volume_fraction"].get<double>(), 0.6 / 0.99, 1e-6);
  EXPECT_NEAR(json["volume_fraction_vs_amplitude"][0]["stress_amplitude_Pa"].get<double>(), 0.5e6, 1.0);
}

TEST_F(AnalyzeCommand, ARunThatEndedEarlySaysSoFirst) {
  write_run(path("run.h5"), true);
  ASSERT_EQ(run({path("run.h5")}), exit_ok) << err_.str();
  EXPECT_EQ(out_.str().find("the run ended"), std::string::npos) << out_.str();  // completed: no such note

  write_run(path("aborted.h5"), true, record::EndStatus::aborted, "operator abort");
  ASSERT_EQ(run({path("aborted.h5"), "--json"}), exit_ok) << err_.str();
  const nlohmann::json json = nlohmann::json::parse(out_.str());
  ASSERT_FALSE(json["notes"].empty());
  const std::string note = json["notes"][0];
  EXPECT_NE(
      note.find("the run ended aborted (operator abort) in stage 4 (relax), its last sample at frame time"),
      std::string::npos)
      << note;
  EXPECT_EQ(json["relaxations"].size(), 1u);  // what was recorded is still analysed
}

// A wire frame that held on its watchdog (the host paused) streamed its hold, tagged with the cycle stage it
// held in, until the stop reached it: the cycles were averaged and fitted across the hold, with a note that
// they "cover only what was recorded". The analysis of a stage stops at the event that ended the protocol,
// not at the driver's own notes (a link resumed).
TEST_F(AnalyzeCommand, AStageIsAnalysedOnlyUpToTheEventThatEndedTheProtocol) {
  const std::string watchdog = "the frame reported watchdog: no line from the host for 2 s: holding";
  write_run(path("held.h5"), true, record::EndStatus::failed, watchdog,
            {{20.0, record::EventKind::press_event, 1, "press: link resumed after 0.05 s"},
             {55.0, record::EventKind::press_event, 1, watchdog}});
  ASSERT_EQ(run({path("held.h5"), "--json"}), exit_ok) << err_.str();
  const nlohmann::json json = nlohmann::json::parse(out_.str());
  ASSERT_EQ(json["compactions"].size(), 1u);
  EXPECT_NEAR(json["compactions"][0]["duration_s"].get<double>(), 50.0, 0.03);  // 5 s .. 55 s, not 100 s
  ASSERT_FALSE(json["notes"].empty());
  const std::string note = json["notes"][0];
  EXPECT_NE(note.find("the run ended failed (" + watchdog +
                      "): its protocol was ended by press_event at frame "
                      "time 55 s in stage 1 (oscillate): that stage's figures cover 5.02 .. 55 s, and the"),
            std::string::npos)
      << note;
  EXPECT_NE(
      note.find("samples of the plan's stages recorded after it (before the safe ending began) are left out"),
      std::string::npos)
      << note;
  EXPECT_TRUE(json["relaxations"].empty());  // the hold came after the end: the frame ran on into it
  EXPECT_TRUE(json["releases"].empty());
}

// A finished file with rows past its valid table (here one time of the hold made NaN, as a damaged block
// reads) is analysed up to them and says so first: until 2026-12-25 the hold's fit covered a cut hold with
// no word of it.
TEST_F(AnalyzeCommand, ADamagedFileSaysItsFiguresCoverOnlyTheRowsBeforeTheDamage) {
  write_run(path("damaged.h5"), true);
  {
    const hid_t file = H5Fopen(path("damaged.h5").c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    const hid_t time = H5Dopen2(file, "/data/time", H5P_DEFAULT);
    ASSERT_GE(time, 0);
    const hid_t space = H5Dget_space(time);
    hsize_t rows = 0;
    H5Sget_simple_extent_dims(space, &rows, nullptr);
    const hsize_t at = rows - 10, one = 1;
    H5Sselect_hyperslab(space, H5S_SELECT_SET, &at, nullptr, &one, nullptr);
    const hid_t memory = H5Screate_simple(1, &one, nullptr);
    const double not_a_number = std::nan("");
    EXPECT_GE(H5Dwrite(time, H5T_NATIVE_DOUBLE, memory, space, H5P_DEFAULT, &not_a_number), 0);
    H5Sclose(memory);
    H5Sclose(space);
    H5Dclose(time);
    H5Fclose(file);
  }
  ASSERT_EQ(run({path("damaged.h5"), "--json"}), exit_ok) << err_.str();
  const nlohmann::json json = nlohmann::json::parse(out_.str());
  ASSERT_FALSE(json["notes"].empty());
  const std::string note = json["notes"][0];
  EXPECT_NE(note.find("the file is DAMAGED: its sample datasets hold 10 rows after the last valid sample"),
            std::string::npos)
      << note;
}

// A finished file whose events read as zeros (the recovery `truncate -s` that inspect recommends) had its
// stage boundaries taken from the sample tags with no word of it: the relaxation's Ds(0) and t = 0 moved, and
// the fits were shown as if whole. They need those boundaries and are refused; what needs none is kept.
TEST_F(AnalyzeCommand, AFileThatLostItsEventsRefusesTheFitsThatNeedStageBoundaries) {
  write_run(path("lost-events.h5"), true);
  ASSERT_EQ(run({path("lost-events.h5"), "--json"}), exit_ok) << err_.str();
  ASSERT_EQ(nlohmann::json::parse(out_.str())["relaxations"].size(), 1u);  // intact: fitted
  test::zero_event_rows(path("lost-events.h5"));

  ASSERT_EQ(run({path("lost-events.h5"), "--json"}), exit_ok) << err_.str();
  const nlohmann::json json = nlohmann::json::parse(out_.str());
  ASSERT_GE(json["notes"].size(), 3u);
  EXPECT_NE(json["notes"][0].get<std::string>().find(
                "the file is DAMAGED: /events holds 1 rows without a kind after its last event (0 read): the "
                "stage boundaries they held are unknown"),
            std::string::npos)
      << json["notes"];
  EXPECT_TRUE(json["relaxations"].empty());
  const std::string notes = json["notes"].dump();
  EXPECT_NE(notes.find("stage 4 (relax): not fitted: the step's and the hold's stage_start"),
            std::string::npos)
      << notes;
  ASSERT_EQ(json["compactions"].size(), 1u);
  EXPECT_NE(notes.find("stage 1 (oscillate): its stage_start is not among the events the damaged file kept: "
                       "t = 0 is its first sample's time"),
            std::string::npos)
      << notes;
  EXPECT_EQ(json["releases"].size(), 1u);  // from the samples alone

  ASSERT_EQ(run({path("lost-events.h5")}), exit_ok) << err_.str();
  const std::string text = out_.str();
  const auto read_first = text.find("Read first\n  the file is DAMAGED: /events");
  ASSERT_NE(read_first, std::string::npos) << text;
  EXPECT_LT(read_first, text.find("Cycle stages")) << "before the figures it qualifies:\n" << text;
}

TEST_F(AnalyzeCommand, NothingToAnalyseIsNotAnError) {
  write_run(path("plain.h5"), false);
  ASSERT_EQ(run({path("plain.h5")}), exit_ok) << err_.str();
  EXPECT_NE(out_.str().find("Nothing to analyse"), std::string::npos) << out_.str();
  ASSERT_EQ(run({path("plain.h5"), "--json"}), exit_ok);
  EXPECT_TRUE(nlohmann::json::parse(out_.str())["nothing_to_analyse"].get<bool>());
}

TEST(AnalysisReport, LadderTableListsEachRelease) {
  analysis::RunAnalysis result;
  for (int rung = 0; rung < 3; ++rung) {
    analysis::ReleaseResult release;
    release.stage = 3 * rung + 2;
    release.cycle_stage = 3 * rung;
    release.final_height = 0.075 - 0.001 * rung;
    release.volume_fraction = 0.60 + 0.01 * rung;
    release.cycle_stress_amplitude = 0.5e6 * (rung + 1);
    result.releases.push_back(release);
  }
  std::ostringstream text;
  analysis::write_text_report(text, result, {fill_height, diameter, 0.2, 2500.0}, "ladder.h5");
  const std::string report = text.str();
  ASSERT_NE(report.find("Volume fraction vs amplitude"), std::string::npos) << report;
  const std::string table = report.substr(report.find("Volume fraction vs amplitude"));
  EXPECT_NE(table.find("0.6000"), std::string::npos) << table;
  EXPECT_NE(table.find("0.6200"), std::string::npos) << table;
  EXPECT_LT(table.find("0.6000"), table.find("1.5")) << "rows in run order:\n" << table;

  const nlohmann::json json = analysis::to_json(result, {fill_height, diameter, 0.2, 2500.0}, "ladder.h5");
  ASSERT_EQ(json["volume_fraction_vs_amplitude"].size(), 3u);
  EXPECT_DOUBLE_EQ(json["volume_fraction_vs_amplitude"][2]["stress_amplitude_Pa"].get<double>(), 1.5e6);
  EXPECT_TRUE(json["releases"][0]["final_load_N"].is_null());  // NaN is written as null
}

// A run cut short before its relaxation hold: the report says there is nothing with samples, and points to
// the note that names the hold, instead of denying that the run has one.
TEST(AnalysisReport, NothingToAnalysePointsToTheNotesWhenAStageHadNoSamples) {
  analysis::RunAnalysis result;
  result.notes.push_back("stage 4 (relax): relaxation hold without samples (run ended early?)");
  std::ostringstream text;
  analysis::write_text_report(text, result, {fill_height, diameter, 0.2, 2500.0}, "cut.h5");
  EXPECT_NE(text.str().find("Nothing to analyse: no relaxation hold (strain hold after a strain step), cycle "
                            "stage or release with samples in this run; see the notes below."),
            std::string::npos)
      << text.str();
}

// A protocol that gave no mass or density records 0 for them: "mass 0 kg, grain density 0 kg/m^3" read as
// measurements.
TEST(AnalysisReport, AMassOrDensityTheProtocolDidNotGiveIsUnknown) {
  std::ostringstream text;
  analysis::write_text_report(text, {}, {fill_height, diameter, 0.0, 0.0}, "bare.h5");
  EXPECT_NE(text.str().find("mm, mass unknown, grain density unknown\n"), std::string::npos) << text.str();
  std::ostringstream given;
  analysis::write_text_report(given, {}, {fill_height, diameter, 0.2, 2500.0}, "given.h5");
  EXPECT_NE(given.str().find("mm, mass 0.2 kg, grain density 2500 kg/m^3\n"), std::string::npos)
      << given.str();
}

}  // namespace
}  // namespace pressrig::cli
