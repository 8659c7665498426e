// RunSummary: the figures `pressrig inspect` reports about a run file, computed from a RunFile.
//
// Lifecycle: summarize() is a pure function of an opened RunFile; the result is a plain value. Threading: any
// thread, no shared state.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "record/run_file.hpp"

namespace pressrig::record {

struct StageSummary {
  std::uint32_t stage = 0;
  std::string name;  // from /plan; "" when the stage index is not in the plan
  std::uint64_t samples = 0;
  double first_time = 0.0;  // s
  double last_time = 0.0;   // s
};

struct RunSummary {
  std::string end_status;  // as in the file: "running" for an interrupted run
  bool interrupted = false;  // the writer never finished the file (it crashed or was killed), or still runs
  std::uint64_t samples = 0;
  double first_time = 0.0, last_time = 0.0;  // s; 0 when there are no samples
  double min_load = 0.0, max_load = 0.0;      // N
  double min_stress = 0.0, max_stress = 0.0;  // Pa
  std::vector<StageSummary> stages;           // stages that have samples, in stage order
};

RunSummary summarize(const RunFile& run);

}  // namespace pressrig::record
