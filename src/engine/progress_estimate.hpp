// What a run's progress report says at one instant: the running stage's cycle count and the protocol time
// still planned, from the stage plan's estimates and the frame's clock.
//
// A pure function of its arguments; the run engine calls it on its own thread after every poll.
#pragma once

#include <cstdint>

#include "drivers/frame_types.hpp"
#include "engine/run_observer.hpp"
#include "protocol/stage_plan.hpp"

namespace pressrig::engine {

// `stage`: the running stage's index (past the plan's end: the safe ending, which has no estimate);
// `stage_start` and `frame_time`: frame s; `last`: the latest sample, for the readings.
RunProgress progress_at(const protocol::StagePlan& plan, std::uint32_t stage, double stage_start,
                        double frame_time, const frame::Sample& last);

}  // namespace pressrig::engine
