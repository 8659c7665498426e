// End to end through `pressrig run`: the same protocol and seed on the in-process press, over TCP and over a
// pty to `pressrig sim` record HDF5 files whose sample columns are identical bit for bit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>

#include "record/run_file.hpp"
#include "tests/support/child_process.hpp"

namespace pressrig::test {
namespace {

const std::string exe = PRESSRIG_EXE;
const std::string smoke = std::string(PRESSRIG_SOURCE_DIR) + "/protocols/smoke.json";

template <typename T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// `press` is "sim", "tcp" or "pty"; `server_flags` go to `pressrig sim`, `uri_options` after its URI.
// The run's samples; its events' messages in `events` when given.
record::SampleColumns record_run(const std::string& press, const std::vector<std::string>& server_flags = {},
                                 const std::string& uri_options = "",
                                 std::vector<std::string>* events = nullptr) {
  const std::string file = scratch_path(".h5");
  std::vector<std::string> args{"run", smoke, "--out", file, "--quiet"};
  Finished run;
  if (press == "sim") {
    args.insert(args.end(), {"--specimen", "granular", "--seed", "5"});  // the server's own, on the wire
    run = run_to_end(exe, args);
  } else {
    // No --once: a host that resumes comes back on a second connection.
    std::vector<std::string> server_args{"sim", "--specimen", "granular", "--seed", "5"};
    if (press == "tcp")
      server_args.insert(server_args.end(), {"--listen", "tcp://127.0.0.1:0"});
    else
      server_args.insert(server_args.end(), {"--pty", scratch_path(".pty")});
    server_args.insert(server_args.end(), server_flags.begin(), server_flags.end());
    SimServer server(exe, server_args);
    EXPECT_FALSE(server.uri().empty()) << server.errors();
    args.insert(args.end(), {"--press", server.uri() + uri_options});
    run = run_to_end(exe, args);
  }
  EXPECT_EQ(run.exit_code, 0) << press << ": " << run.out << run.err;
  const auto run_file = record::RunFile::open(file);
  record::SampleColumns samples = run_file.samples();
  if (events != nullptr)
    for (const record::EventRow& event : run_file.events())
      events->push_back(event.kind + ": " + event.message);
  std::remove(file.c_str());
  return samples;
}

TEST(WireRecorded, SmokeRunFilesHoldIdenticalSamplesInProcessOverTcpAndOverAPty) {
  const record::SampleColumns in_process = record_run("sim");
  ASSERT_GT(in_process.size(), 500u);
  for (const std::string press : {"tcp", "pty"}) {
    const record::SampleColumns wire = record_run(press);
    EXPECT_TRUE(same_bits(wire.time, in_process.time)) << press;
    EXPECT_TRUE(same_bits(wire.position, in_process.position)) << press;
    EXPECT_TRUE(same_bits(wire.load, in_process.load)) << press;
    EXPECT_TRUE(same_bits(wire.stress, in_process.stress)) << press;
    EXPECT_TRUE(same_bits(wire.strain, in_process.strain)) << press;
    EXPECT_TRUE(same_bits(wire.setpoint, in_process.setpoint)) << press;
    EXPECT_TRUE(same_bits(wire.stage, in_process.stage)) << press;
    EXPECT_TRUE(same_bits(wire.sequence, in_process.sequence)) << press;
  }
}

// A credit window above 1 (?window=4: the frame runs up to four slices ahead of the host) gives up the
// lock-step's identical bits for throughput, but the run is the same run: every stage, each sample once and
// in order, the clock going forward.
TEST(WireRecorded, ACreditWindowAboveOneRunsTheWholeProtocol) {
  const record::SampleColumns in_process = record_run("sim");
  const record::SampleColumns ahead = record_run("tcp", {}, "?window=4");
  ASSERT_GT(ahead.size(), 500u);
  EXPECT_EQ(*std::max_element(ahead.stage.begin(), ahead.stage.end()),
            *std::max_element(in_process.stage.begin(), in_process.stage.end()));
  for (std::size_t i = 1; i < ahead.size(); ++i) {
    ASSERT_GT(ahead.sequence[i], ahead.sequence[i - 1]) << "row " << i;
    ASSERT_GE(ahead.time[i], ahead.time[i - 1]) << "row " << i;
  }
  EXPECT_NEAR(static_cast<double>(ahead.size()), static_cast<double>(in_process.size()),
              0.05 * static_cast<double>(in_process.size()));
}

// The frame held (its clock runs only on credit) while the link was down; the host reconnected, asked for the
// stream after its last clock mark, and the run went on as if nothing had happened, but for the event that
// says so.
TEST(WireRecorded, DroppedLinkIsResumedAndTheFileIsStillIdentical) {
  const record::SampleColumns in_process = record_run("sim");
  for (const std::string press : {"tcp", "pty"}) {
    std::vector<std::string> events;
    const record::SampleColumns resumed = record_run(press, {"--drop-after", "4"}, "?resume=3", &events);
    std::size_t resumptions = 0;
    for (const std::string& event : events)
      if (event.starts_with("press_event: press: link resumed after ") &&
          event.find(" s from the clock mark at 3.9 s: link lost at frame time 3.9 s") != std::string::npos)
        ++resumptions;
    EXPECT_EQ(resumptions, 1u) << press << ": the drop happened, and was resumed, once";
    EXPECT_TRUE(same_bits(resumed.time, in_process.time)) << press;
    EXPECT_TRUE(same_bits(resumed.load, in_process.load)) << press;
    EXPECT_TRUE(same_bits(resumed.strain, in_process.strain)) << press;
    EXPECT_TRUE(same_bits(resumed.sequence, in_process.sequence)) << press;
  }
}

}  // namespace
}  // namespace pressrig::test
