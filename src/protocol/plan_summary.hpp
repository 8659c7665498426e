// The dry-run summary of a stage plan, as `pressrig validate` and `pressrig run` show it before a run:
// every stage with its key figures in lab units, the estimated duration, and peak load/stress against the
// limits. Pure output functions, called on the caller's thread.
#pragma once

#include <iosfwd>

#include <nlohmann/json.hpp>

#include "protocol/stage_plan.hpp"

namespace pressrig::protocol {

void print_plan_summary(const StagePlan& plan, std::ostream& out);

// The same content as JSON, SI values (for `validate --json` and scripts).
nlohmann::json plan_summary_json(const StagePlan& plan);

// Why `stage` may never end (a hold, or cycles without a count, bounded by no duration: only its `until`
// ends it, or nothing), or empty. Ramps end at their target or run into a limit.
std::string open_ended(const PlannedStage& stage);

// Why `stage`'s cycles cannot be averaged from its samples (uniform sampling at fewer than 4 samples per
// cycle: the cycle averages `analyze` forms would alias the oscillation), or empty.
std::string sparsely_sampled(const PlannedStage& stage);

// Why `stage`'s sample stream may be refused when the run starts (a rate whose period is no whole number of
// milliseconds, which a frame on a 1 kHz servo clock, the embedded simulated press among them, cannot
// stream), or empty. Not an error: a frame with another servo rate may give it. `validate` said "valid" of 15
// Hz, and the run then stopped before it started.
std::string off_the_millisecond_grid(const PlannedStage& stage);

// "" when every stage's length is known from the protocol, else " plus N stage(s) whose length depends on the
// specimen": what a plan's estimated duration leaves out.
std::string unknown_length_note(const StagePlan& plan);

}  // namespace pressrig::protocol
