// Every injected fault, end to end: `pressrig sim` with the fault, `pressrig run` over TCP or a pty. The run
// ends with the documented exit code and a message that says what happened and when; the HDF5 file is
// complete and readable and keeps the samples that arrived before the fault.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <thread>

#include "record/run_file.hpp"
#include "tests/support/child_process.hpp"

namespace pressrig::test {
namespace {

const std::string exe = PRESSRIG_EXE;
const std::string smoke = std::string(PRESSRIG_SOURCE_DIR) + "/protocols/smoke.json";
constexpr double fault_time = 4.0;  // s of frame time; smoke.json runs about 13 s

struct FaultCase {
  std::string name;
  std::vector<std::string> server_flags;
  std::string uri_options;
  int exit_code;
  std::string message;  // part of the run's end message
};

std::ostream& operator<<(std::ostream& out, const FaultCase& c) {
  return out << c.name;
}

struct FaultRun {
  Finished run;
  std::string file;
};

void run_with_fault(const std::string& transport, const FaultCase& fault, FaultRun& result) {
  std::vector<std::string> server_args{"sim", "--specimen", "granular", "--seed", "5", "--once"};
  if (transport == "tcp") {
    server_args.insert(server_args.end(), {"--listen", "tcp://127.0.0.1:0"});
  } else {
    server_args.insert(server_args.end(), {"--pty", scratch_path(".pty")});
  }
  server_args.insert(server_args.end(), fault.server_flags.begin(), fault.server_flags.end());
  SimServer server(exe, server_args);
  ASSERT_FALSE(server.uri().empty()) << server.errors();
  result.file = scratch_path(".h5");
  result.run = run_to_end(
      exe, {"run", smoke, "--press", server.uri() + fault.uri_options, "--out", result.file, "--quiet"});
}

class WireFaults : public ::testing::TestWithParam<std::tuple<std::string, FaultCase>> {};

TEST_P(WireFaults, RunEndsAsDocumentedAndTheFileKeepsWhatArrived) {
  const auto& [transport, fault] = GetParam();
  FaultRun result;
  run_with_fault(transport, fault, result);
  EXPECT_EQ(result.run.exit_code, fault.exit_code) << result.run.out << result.run.err;
  EXPECT_NE(result.run.out.find(fault.message), std::string::npos) << result.run.out << result.run.err;
  // --quiet: the summary says it once; the engine's log line no longer repeats it on stderr
  EXPECT_EQ(result.run.err.find("[engine]"), std::string::npos) << result.run.err;

  const record::RunFile file = record::RunFile::open(result.file);
  EXPECT_EQ(file.attribute("end_status"), fault.exit_code == 3 ? "limit_tripped" : "failed");
  EXPECT_NE(file.attribute("end_message").find(fault.message), std::string::npos)
      << file.attribute("end_message");
  const auto& samples = file.samples();
  ASSERT_GT(samples.size(), 100u);
  const double last = *std::max_element(samples.time.begin(), samples.time.end());
  if (fault.exit_code == 4) {
    // Everything up to the fault arrived and was kept; nothing after it was invented.
    EXPECT_GT(last, fault_time - 0.2);
    EXPECT_LT(last, fault_time + 0.2);
  }
  for (std::size_t i = 1; i < samples.size(); ++i) EXPECT_GT(samples.sequence[i], samples.sequence[i - 1]);
  const bool recorded = std::any_of(
      file.events().begin(), file.events().end(),
      [&](const record::EventRow& e) { return e.message.find(fault.message) != std::string::npos; });
  EXPECT_TRUE(recorded) << "no event says \"" << fault.message << "\"";
  std::remove(result.file.c_str());
}

const std::string at = std::to_string(fault_time);

INSTANTIATE_TEST_SUITE_P(
    Injected, WireFaults,
    ::testing::Combine(
        ::testing::Values("tcp", "pty"),
        ::testing::Values(FaultCase{"drop", {"--drop-after", at}, "", 4, "link lost"},
                          FaultCase{"corrupt", {"--corrupt-at", at}, "", 4, "checksum mismatch"},
                          FaultCase{"truncate", {"--truncate-at", at}, "", 4, "unreadable line"},
                          FaultCase{"gap", {"--gap-at", at}, "", 4, "sequence gap"},
                          FaultCase{"stall", {"--stall-at", at}, "?stall=0.5", 4, "stream stalled"},
                          FaultCase{"trip", {"--trip-limit-at", at}, "", 3, "limit detector 1 tripped"},
                          FaultCase{"break", {"--break-at", at}, "", 4, "specimen break"})),
    [](const auto& info) { return std::get<0>(info.param) + "_" + std::get<1>(info.param).name; });

// The stall is called once the frame has been silent for the timeout, not before, and is placed at the frame
// time where the stream stopped. (How much later than the timeout it is called depends on the host's load, so
// that is not asserted.)
TEST(WireFaultsTiming, StalledStreamIsCalledAfterItsTimeoutAtTheFrameTimeItStopped) {
  FaultRun result;
  run_with_fault("tcp", FaultCase{"stall", {"--stall-at", at}, "?stall=0.5", 4, "stream stalled"}, result);
  ASSERT_EQ(result.run.exit_code, 4) << result.run.out << result.run.err;
  const std::string said = "nothing from the frame for ";
  const std::size_t where = result.run.out.find(said);
  ASSERT_NE(where, std::string::npos) << result.run.out;
  double silent = 0.0, frame_time = 0.0;
  ASSERT_EQ(std::sscanf(result.run.out.c_str() + where + said.size(), "%lf s after frame time %lf s", &silent,
                        &frame_time),
            2)
      << result.run.out;
  EXPECT_GE(silent, 0.5);
  EXPECT_GT(frame_time, fault_time - 0.2);
  EXPECT_LT(frame_time, fault_time + 0.2);
  std::remove(result.file.c_str());
}

// A stream that stalls on a working link (the frame answers, but streams nothing more) is resumed once, as a
// pulled cable would be, and not again until a clock mark comes: it was resumed 18 times until the engine's
// own silence check ended the run, the stall missing from its end message.
TEST(WireFaultsTiming, AStallThatAResumeDoesNotEndIsResumedOnce) {
  // (no --once: the frame takes the host's second connection)
  SimServer server(exe, {"sim", "--specimen", "granular", "--seed", "5", "--listen", "tcp://127.0.0.1:0",
                         "--stall-at", at});
  ASSERT_FALSE(server.uri().empty()) << server.errors();
  FaultRun result;
  result.file = scratch_path(".h5");
  result.run = run_to_end(
      exe, {"run", smoke, "--press", server.uri() + "?stall=0.5&resume=2", "--out", result.file, "--quiet"});
  ASSERT_EQ(result.run.exit_code, 4) << result.run.out << result.run.err;
  EXPECT_NE(result.run.out.find("stream stalled"), std::string::npos) << result.run.out;
  EXPECT_NE(result.run.out.find("resumed once already for a stall and no clock mark came since"),
            std::string::npos)
      << result.run.out;
  const record::RunFile file = record::RunFile::open(result.file);
  const auto resumes = std::count_if(
      file.events().begin(), file.events().end(),
      [](const record::EventRow& e) { return e.message.find("link resumed") != std::string::npos; });
  EXPECT_EQ(resumes, 1);
  std::remove(result.file.c_str());
}

TEST(WireFaultsTiming, SlowRepliesWithinTheTimeoutStillComplete) {
  FaultRun result;
  run_with_fault("tcp", FaultCase{"delay", {"--delay-replies", "0.02"}, "", 0, "completed"}, result);
  EXPECT_EQ(result.run.exit_code, 0) << result.run.out << result.run.err;
  std::remove(result.file.c_str());
}

// The frame on the wire has its own specimen and seed (5 here); the host's --seed default (1) and pace are
// not the frame's, so the file records the frame's identity and none of the host's own.
TEST(WireRunFile, RecordsTheFramesSeedNotTheHosts) {
  FaultRun result;
  run_with_fault("tcp", FaultCase{"none", {}, "", 0, "completed"}, result);
  ASSERT_EQ(result.run.exit_code, 0) << result.run.out << result.run.err;
  const record::RunFile file = record::RunFile::open(result.file);
  EXPECT_NE(file.attribute("press").find("SimulatedFrame (granular, seed 5)"), std::string::npos)
      << file.attribute("press");
  EXPECT_EQ(file.attribute("seed"), "");
  EXPECT_EQ(file.attribute("speed"), "");
  EXPECT_EQ(file.attribute("specimen_model"), "");
  std::remove(result.file.c_str());
}

TEST(WireFaultsTiming, RepliesLaterThanTheTimeoutFailTheLinkBeforeAnyFile) {
  FaultRun result;
  run_with_fault("tcp", FaultCase{"delay", {"--delay-replies", "1"}, "?timeout=0.2", 4, ""}, result);
  EXPECT_EQ(result.run.exit_code, 4) << result.run.out << result.run.err;
  EXPECT_NE(result.run.err.find("no reply to HELLO"), std::string::npos) << result.run.err;
  std::error_code none;
  EXPECT_FALSE(std::filesystem::exists(result.file, none)) << result.file;
}

TEST(WireLink, NobodyListeningIsAPressFailure) {
  const Finished run =
      run_to_end(exe, {"run", smoke, "--press", "tcp://127.0.0.1:1", "--out", scratch_path(".h5")});
  EXPECT_EQ(run.exit_code, 4);
  EXPECT_NE(run.err.find("tcp://127.0.0.1:1"), std::string::npos) << run.err;
}

// A second run on the serial line a run is using (the pty `pressrig sim` serves) is refused at once, naming
// the device; the first run completes, its frame untouched (the second's HELLO had reset it under the run).
TEST(WireLink, ASecondRunOnTheSerialLineARunUsesIsRefusedAndTheFirstCompletes) {
  const std::string pty = scratch_path(".pty");
  SimServer server(exe, {"sim", "--specimen", "granular", "--seed", "5", "--speed", "5x", "--pty", pty});
  ASSERT_FALSE(server.uri().empty()) << server.errors();
  const std::string file = scratch_path(".h5"), out = scratch_path(".out"), err = scratch_path(".err");
  const pid_t first = spawn(exe, {"run", smoke, "--press", server.uri(), "--out", file}, out, err);
  // It names its file once it has configured the frame: from then on it holds the line.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (read_text(out).find("recording to") == std::string::npos &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const Finished second =
      run_to_end(exe, {"run", smoke, "--press", server.uri(), "--out", scratch_path(".h5"), "--quiet"});
  EXPECT_EQ(second.exit_code, 4) << second.out << second.err;
  EXPECT_NE(second.err.find("serial:" + pty + " "), std::string::npos) << second.err;
  EXPECT_NE(second.err.find("another process holds this device"), std::string::npos) << second.err;
  EXPECT_EQ(wait_bounded(first, std::chrono::seconds(30)), 0) << read_text(out) << read_text(err);
  EXPECT_EQ(record::RunFile::open(file).attribute("end_status"), "completed");
  for (const std::string& path : {file, out, err}) std::remove(path.c_str());
}

TEST(SimCommand, AHostNameToListenOnIsRefusedSayingWhy) {
  const Finished refused = run_to_end(exe, {"sim", "--listen", "tcp://nosuchhost.invalid:5025"});
  EXPECT_EQ(refused.exit_code, 64);  // a bad flag, before anything is set up
  EXPECT_NE(refused.err.find("\"nosuchhost.invalid\" is not a numeric IP address"), std::string::npos)
      << refused.err;
}

TEST(SimCommand, BadFlagsAreUsageErrors) {
  EXPECT_EQ(run_to_end(exe, {"sim"}).exit_code, 64);
  EXPECT_EQ(run_to_end(exe, {"sim", "--listen", "udp://x:1"}).exit_code, 64);
  EXPECT_EQ(run_to_end(exe, {"sim", "--listen", "tcp://127.0.0.1:0", "--drop-after", "soon"}).exit_code, 64);
  EXPECT_EQ(run_to_end(exe, {"sim", "--listen", "tcp://127.0.0.1:0", "--specimen", "jelly"}).exit_code, 64);
  const Finished help = run_to_end(exe, {"sim", "--help"});
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("--trip-limit-at"), std::string::npos);
}

}  // namespace
}  // namespace pressrig::test
