// The DEM run file's flushing: sparse records durable as they come; and when the disk fills up mid-run, the
// recording stops, the tables are cut back to the last flush, the file says "failed" with the reason, and
// finish() reports it.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "dem_scene/dem_run_file.hpp"
#include "dem_scene_test_support.hpp"
#include "record/run_recorder.hpp"

namespace pressrig::dem_scene {
namespace {

using testing::RunFileReader;
using testing::ScratchDir;

constexpr int finish_threw = 0;  // exit codes of the child
constexpr int finish_claimed_success = 10;
constexpr int not_failed_before_finish = 11;
constexpr int setup_failed = 12;
constexpr std::uint64_t flushed_rows = 11;

dem::ThermoRow thermo_row(std::uint64_t step) {
  dem::ThermoRow row{};
  row.step = step;
  row.time = 1e-8 * static_cast<double>(step);
  row.pressure = 1e6 + static_cast<double>(step);
  return row;
}

// In a child process: 11 thermo rows recorded and flushed, a 12th recorded, then the file size capped
// (RLIMIT_FSIZE, so that writes fail with EFBIG as on a full disk) before a contact snapshot of 19 MB, then
// more rows, then finish() with the cap lifted. The child writes finish()'s message to `message_path`.
int record_onto_a_full_disk(const std::string& path, const std::string& message_path) {
  const pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    signal(SIGXFSZ, SIG_IGN);
    try {
      DemRunFile file(path, DemRunInfo{"full_disk", "full.json", "{}", "", "test", "2026-12-21T00:00:00Z",
                                       4000, 1e-8, 1e-7, 1000, 1, "", "", "", 0});
      const dem::SceneCallbacks cb = file.callbacks();
      for (std::uint64_t step = 0; step < flushed_rows; ++step) {
        cb.thermo(thermo_row(step));
        cb.records_done(step);  // as run_scene calls it after each step's records: not due yet
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1100));
      cb.records_done(flushed_rows - 1);  // a second since the start: flushes the 11 rows
      cb.thermo(thermo_row(flushed_rows));
      const rlimit cap{std::filesystem::file_size(path) + 65536, RLIM_INFINITY};
      setrlimit(RLIMIT_FSIZE, &cap);
      const std::vector<dem::ContactRow> snapshot(200'000,
                                                  dem::ContactRow{1, 2, {1, 0, 0}, {1, 0, 0}, 1e-7, true});
      cb.contacts(20, 2e-7, snapshot);
      for (std::uint64_t step = flushed_rows + 1; step < 100; ++step) cb.thermo(thermo_row(step));
      std::this_thread::sleep_for(std::chrono::milliseconds(1100));
      cb.thermo(thermo_row(100));
      cb.records_done(100);
      const bool failed_before_finish = file.failed();
      const rlimit lifted{RLIM_INFINITY, RLIM_INFINITY};
      setrlimit(RLIMIT_FSIZE, &lifted);
      dem::SceneResult result;
      result.steps_done = 1000;
      try {
        file.finish(result, end_completed, "2026-12-21T00:00:09Z");
      } catch (const record::RecorderError& failure) {
        std::ofstream(message_path) << failure.what();
        _exit(failed_before_finish ? finish_threw : not_failed_before_finish);
      }
      _exit(finish_claimed_success);
    } catch (...) {
      _exit(setup_failed);
    }
  }
  int status = 0;
  if (waitpid(pid, &status, 0) != pid || !WIFEXITED(status)) return -1;
  return WEXITSTATUS(status);
}

TEST(DemRunFileFailure, AFullDiskEndsTheRecordingAndKeepsTheFlushedRowsReadable) {
  ScratchDir dir;
  const std::string path = dir.file("full.h5");
  ASSERT_EQ(record_onto_a_full_disk(path, dir.file("message.txt")), finish_threw);
  std::ostringstream message;
  message << std::ifstream(dir.file("message.txt")).rdbuf();
  EXPECT_NE(message.str().find(path), std::string::npos) << message.str();

  RunFileReader file(path);
  ASSERT_TRUE(file.valid());
  const auto root = file.root_attributes();
  EXPECT_EQ(root.at("end_status"), "failed");
  EXPECT_EQ(root.at("blowup_message").rfind("recording failed (run ended completed): ", 0), 0u)
      << root.at("blowup_message");
  EXPECT_EQ(root.at("steps_done"), "1000");
  EXPECT_EQ(root.at("end_time"), "2026-12-21T00:00:09Z");
  const auto steps = file.uint64s("/thermo/step");
  ASSERT_EQ(steps.size(), flushed_rows);
  for (std::uint64_t row = 0; row < flushed_rows; ++row) EXPECT_EQ(steps[row], row);
  EXPECT_EQ(file.doubles("/thermo/pressure").back(), 1e6 + 10);
  EXPECT_EQ(file.uint64s("/contacts/step").size(), 0u);
  EXPECT_EQ(file.shape("/contacts/force_on_i"), (std::vector<hsize_t>{0, 3}));
}

// Records more than a second apart (a large system's thermo rows) are each durable once their step's records
// are done, not a record later: read by a SWMR reader while the writer, in a child process, waits.
TEST(DemRunFileFlush, SparseRecordsAreFlushedAsTheyCome) {
  ScratchDir dir;
  const std::string path = dir.file("sparse.h5");
  const std::string written = dir.file("written");
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    try {
      DemRunFile file(path, DemRunInfo{"sparse", "sparse.json", "{}", "", "test", "2026-12-21T00:00:00Z",
                                       4000, 1e-8, 1e-7, 1000, 1, "", "", "", 0});
      const dem::SceneCallbacks cb = file.callbacks();
      for (std::uint64_t step = 0; step < 3; ++step) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1050));
        cb.thermo(thermo_row(step));
        cb.records_done(step);
      }
      std::ofstream(written) << "3 rows";
      std::this_thread::sleep_for(std::chrono::seconds(60));  // until killed, with the file open for writing
    } catch (...) {
    }
    _exit(setup_failed);
  }
  for (int waited = 0; waited < 200 && !std::filesystem::exists(written); ++waited)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const bool wrote = std::filesystem::exists(written);
  std::vector<std::uint64_t> steps;
  if (wrote) steps = RunFileReader(path, true).uint64s("/thermo/step");
  ::kill(child, SIGKILL);
  waitpid(child, nullptr, 0);
  ASSERT_TRUE(wrote);
  EXPECT_EQ(steps, (std::vector<std::uint64_t>{0, 1, 2}));
}

// The first writer runs in a child process, as a second `pressrig dem` onto the same file would meet it: in
// one process HDF5 itself refuses to truncate a file it has open, across processes nothing of HDF5's does
// once the file is written in SWMR mode.
TEST(DemRunFileWriters, ASecondWriterOfTheSameFileIsRefusedAndTheFirstFinishesIntact) {
  ScratchDir dir;
  const std::string path = dir.file("shared.h5"), ready = dir.file("ready"), go = dir.file("go");
  const DemRunInfo info{"shared", "shared.json",
                        "{}",     "",
                        "test",   "2026-12-21T00:00:00Z",
                        4000,     1e-8,
                        1e-7,     1000,
                        1,        "",
                        "",       "",
                        0};
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    try {
      DemRunFile first(path, info);
      const dem::SceneCallbacks cb = first.callbacks();
      for (std::uint64_t step = 0; step < 5; ++step) cb.thermo(thermo_row(step));
      std::ofstream(ready) << "writing";
      for (int waited = 0; waited < 400 && !std::filesystem::exists(go); ++waited)
        std::this_thread::sleep_for(std::chrono::milliseconds(25));
      for (std::uint64_t step = 5; step < 8; ++step) cb.thermo(thermo_row(step));
      dem::SceneResult result;
      result.steps_done = 8;
      first.finish(result, end_completed, "2026-12-21T00:00:01Z");
      _exit(0);
    } catch (...) {
      _exit(setup_failed);
    }
  }
  for (int waited = 0; waited < 400 && !std::filesystem::exists(ready); ++waited)
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  std::string refusal = "no refusal";
  try {
    DemRunFile second(path, info);
  } catch (const record::RecorderError& refused) {
    refusal = refused.what();
  }
  std::ofstream(go) << "finish";
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  EXPECT_NE(refusal.find("another pressrig run is writing it"), std::string::npos) << refusal;
  EXPECT_EQ(RunFileReader(path).uint64s("/thermo/step"),
            (std::vector<std::uint64_t>{0, 1, 2, 3, 4, 5, 6, 7}));
  // The first has ended: the file may be replaced, and the new one starts empty.
  EXPECT_NO_THROW(DemRunFile(path, info));
  EXPECT_TRUE(RunFileReader(path).uint64s("/thermo/step").empty());
}

// `pressrig dem` without --overwrite checks for the file before it builds the grains, but another process
// may create one meanwhile: the creation itself refuses it then, and leaves its bytes.
TEST(DemRunFileWriters, RefusingAnExistingFileThrowsFileExistsAndLeavesIt) {
  ScratchDir dir;
  const std::string path = dir.write("earlier.h5", "an earlier run's file");
  const DemRunInfo info{"new", "new.json", "{}", "", "test", "2026-12-25T00:00:00Z", 1, 1e-8, 1e-7, 10,
                        1,     "",         "",   "", 0};
  EXPECT_THROW(DemRunFile(path, info, record::ExistingFile::refuse), record::FileExistsError);
  std::ostringstream kept;
  kept << std::ifstream(path).rdbuf();
  EXPECT_EQ(kept.str(), "an earlier run's file");
  const std::string fresh = dir.file("fresh.h5");
  EXPECT_NO_THROW(DemRunFile(fresh, info, record::ExistingFile::refuse));
  EXPECT_TRUE(RunFileReader(fresh).valid());
}

}  // namespace
}  // namespace pressrig::dem_scene
