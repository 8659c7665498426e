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

}  // namespace
}  // namespace pressrig::engine
