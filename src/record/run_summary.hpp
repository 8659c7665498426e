// RunSummary: the figures `pressrig inspect` reports about a run file, computed from a RunFile.
//
// Lifecycle: summarize() is a pure function of an opened RunFile; the result is a plain value. Threading: any
// thread, no shared state.
#pragma once

#include <cstdint>
#include <optional>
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
  bool in_plan = false;     // a stage of /plan (not the safe ending, nor a tag no stage has)
  // Of a stage of the plan: its samples after the event that ended the protocol (those of a frame that held
  // or ran on until the stop reached it), which are no part of the stage as planned.
  std::uint64_t samples_after_ending = 0;
};

struct RunSummary {
  std::string end_status;  // as in the file: "running" for an interrupted run
  bool interrupted = false;  // the writer never finished the file (it crashed or was killed), or still runs
  std::uint64_t samples = 0;
  double first_time = 0.0, last_time = 0.0;  // s; 0 when there are no samples
  double min_load = 0.0, max_load = 0.0;      // N
  double min_stress = 0.0, max_stress = 0.0;  // Pa
  std::vector<StageSummary> stages;           // stages that have samples, in stage order
  std::optional<EventRow> ending;             // protocol_ending(run)
};

RunSummary summarize(const RunFile& run);

// The event that ended the run's protocol: the first limit_trip, abort or error, or press_event the frame
// reported (a specimen break, a watchdog hold, an e-stop, a fault, a stage it stopped on its own; not the
// driver's own `press: ` notes, a link resumed), in the order recorded. The stage_end that follows it comes
// when the stop reached the frame, which may be seconds later (a frame that held on its watchdog); what was
// sampled between them is no part of the stage as planned. None for a run that completed, one that ended
// before its first stage, or a file that lost its events; nor when the event's time is not finite.
std::optional<EventRow> protocol_ending(const RunFile& run);

}  // namespace pressrig::record
