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

}  // namespace pressrig::protocol
