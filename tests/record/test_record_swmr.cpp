#include <gtest/gtest.h>

#include <chrono>
#include <set>
#include <vector>

#include "child_writer.hpp"
#include "record/run_file.hpp"

namespace pressrig::record {
namespace {

using namespace std::chrono_literals;
using testing::ChildWriter;
using testing::ScratchDirectory;
using testing::synthetic_sample;

// Every row present must be exactly the row the writer appended there: a prefix, with no garbage or holes.
void expect_consistent_prefix(const SampleColumns& samples, std::size_t from = 0) {
  for (std::size_t row = from; row < samples.size(); ++row) {
    const RecordedSample expected = synthetic_sample(row);
    ASSERT_EQ(samples.sequence[row], expected.sequence) << "row " << row;
    ASSERT_EQ(samples.time[row], expected.time) << "row " << row;
    ASSERT_EQ(samples.position[row], expected.position) << "row " << row;
    ASSERT_EQ(samples.load[row], expected.load) << "row " << row;
    ASSERT_EQ(samples.stress[row], expected.stress) << "row " << row;
    ASSERT_EQ(samples.strain[row], expected.strain) << "row " << row;
    ASSERT_EQ(samples.setpoint[row], expected.setpoint) << "row " << row;
    ASSERT_EQ(samples.stage[row], expected.stage) << "row " << row;
    if (row > 0) {
      ASSERT_GT(samples.time[row], samples.time[row - 1]) << "row " << row;
    }
  }
}

TEST(RunFileSwmr, AReaderInAnotherProcessSeesAGrowingConsistentPrefixWhileTheRunIsRecorded) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("live.h5");
  constexpr std::uint64_t batch = 400;
  constexpr std::uint64_t total = 200 * batch;  // about 1.6 s of pauses
  ChildWriter child = testing::start_child_writer(path, batch, 8ms, total);
  ASSERT_GT(child.pid, 0);
  std::uint64_t progress = 0;
  ASSERT_TRUE(testing::next_progress(child, progress, 10s)) << "child did not create the file";
  ASSERT_EQ(progress, 0u);

  RunFile run = RunFile::open(path);
  EXPECT_EQ(run.attribute("end_status"), "running");
  std::set<std::size_t> sizes_while_running;
  std::size_t checked = 0;
  bool finished = false;
  const auto give_up = std::chrono::steady_clock::now() + 60s;
  while (!finished && std::chrono::steady_clock::now() < give_up) {
    while (testing::next_progress(child, progress, 0ms))
      if (progress == testing::child_finished) finished = true;
    const std::size_t before = run.samples().size();
    run.refresh();
    ASSERT_GE(run.samples().size(), before);
    expect_consistent_prefix(run.samples(), checked);
    checked = run.samples().size();
    if (!finished && run.samples().size() < total) sizes_while_running.insert(run.samples().size());
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_EQ(testing::wait_child(child), 0);
  // Growing: the reader saw several different partial lengths, not just the empty and the finished file.
  sizes_while_running.erase(0);
  EXPECT_GE(sizes_while_running.size(), 2u);

  run.refresh();
  EXPECT_EQ(run.samples().size(), total);
  EXPECT_EQ(run.attribute("end_status"), "completed");
  expect_consistent_prefix(run.samples(), checked);
}

TEST(RunFileSwmr, AWriterKilledMidRunLeavesAReadableFileWithEverythingFlushedBeforeTheKill) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("killed.h5");
  ChildWriter child = testing::start_child_writer(path, 250, 2ms, 0);
  ASSERT_GT(child.pid, 0);

  struct Report {
    std::chrono::steady_clock::time_point received;
    std::uint64_t appended;
  };
  std::vector<Report> reports;
  const auto start = std::chrono::steady_clock::now();
  std::uint64_t progress = 0;
  while (std::chrono::steady_clock::now() - start < 2500ms) {
    if (testing::next_progress(child, progress, 100ms)) {
      ASSERT_NE(progress, testing::child_create_failed);
      reports.push_back({std::chrono::steady_clock::now(), progress});
    }
  }
  const auto killed_at = std::chrono::steady_clock::now();
  ASSERT_TRUE(testing::kill_child(child));
  ASSERT_FALSE(reports.empty());

  // A report is received after its samples were appended, so these were appended over a second before the kill.
  std::uint64_t appended_a_second_before = 0;
  for (const auto& report : reports)
    if (killed_at - report.received > 1s) appended_a_second_before = report.appended;
  ASSERT_GT(appended_a_second_before, 0u) << "the child made no progress in its first 1.5 s";

  const RunFile run = RunFile::open(path);
  EXPECT_EQ(run.attribute("end_status"), "running");
  EXPECT_EQ(run.attribute("format"), "pressrig-run");
  EXPECT_GE(run.samples().size(), appended_a_second_before);
  EXPECT_LE(run.samples().size(), reports.back().appended);
  expect_consistent_prefix(run.samples());
  ASSERT_EQ(run.plan().size(), 4u);
}

}  // namespace
}  // namespace pressrig::record
