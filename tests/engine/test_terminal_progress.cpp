// The operator's status line: what is left of the protocol, known or not.
#include <gtest/gtest.h>

#include <sstream>

#include "engine/terminal_progress.hpp"

namespace pressrig::engine {
namespace {

std::string first_status_line(const RunProgress& progress) {
  std::ostringstream out;
  TerminalProgress terminal(out, false);  // plain: one line now, the next after its interval
  terminal.on_progress(progress);
  return out.str();
}

TEST(TerminalProgress, WhatIsLeftIsATimeALowerBoundOrUnknown) {
  RunProgress progress;
  progress.stage_name = "stage 2/2 wait";
  progress.elapsed = 12.0;
  progress.remaining = 30.0;
  EXPECT_NE(first_status_line(progress).find("t 0:00:12  left 0:00:30  load"), std::string::npos)
      << first_status_line(progress);
  progress.remaining_is_lower_bound = true;  // a later stage's length depends on the specimen
  EXPECT_NE(first_status_line(progress).find("left >0:00:30  load"), std::string::npos);
  progress.remaining = 0.0;  // nothing known is left: ">0:00:00.00" said nothing
  EXPECT_NE(first_status_line(progress).find("left unknown  load"), std::string::npos)
      << first_status_line(progress);
}

// A run the operator paused says so first on its line, and only then.
TEST(TerminalProgress, APausedRunSaysSoFirst) {
  RunProgress progress;
  progress.stage_name = "stage 2/2 wait";
  EXPECT_EQ(first_status_line(progress).find("PAUSED"), std::string::npos) << first_status_line(progress);
  progress.paused = true;
  EXPECT_EQ(first_status_line(progress).rfind("PAUSED  stage 2/2 wait  t ", 0), 0u)
      << first_status_line(progress);
}

// The cycle running, as an operator counts it: until 2026-12-25 the line showed the cycles completed, "cycle
// 0/10" during the first and "cycle 9/10" during the last, never 10/10.
TEST(TerminalProgress, TheCycleShownIsTheOneRunning) {
  RunProgress progress;
  progress.stage_name = "stage 1/1 oscillate";
  progress.cycle_count = 10;
  progress.cycle = 0;
  EXPECT_NE(first_status_line(progress).find("cycle 1/10"), std::string::npos) << first_status_line(progress);
  progress.cycle = 9;
  EXPECT_NE(first_status_line(progress).find("cycle 10/10"), std::string::npos)
      << first_status_line(progress);
  progress.cycle = 10;  // the stage's last report, all done
  EXPECT_NE(first_status_line(progress).find("cycle 10/10"), std::string::npos)
      << first_status_line(progress);
}

// A stream buffer that counts how often it is flushed, as a pipe or a log file is.
class CountingFlushes : public std::stringbuf {
 public:
  int flushes = 0;

 protected:
  int sync() override {
    ++flushes;
    return std::stringbuf::sync();
  }
};

TEST(TerminalProgress, APlainStatusLineIsFlushedAsItIsWritten) {
  CountingFlushes buffer;
  std::ostream out(&buffer);
  TerminalProgress terminal(out, false, 0.0);  // a line at every report
  RunProgress progress;
  progress.stage_name = "stage 1/1 hold";
  terminal.on_progress(progress);
  EXPECT_EQ(buffer.flushes, 1);
  terminal.on_progress(progress);
  EXPECT_EQ(buffer.flushes, 2);
  EXPECT_NE(buffer.str().find("stage 1/1 hold"), std::string::npos);
}

}  // namespace
}  // namespace pressrig::engine
