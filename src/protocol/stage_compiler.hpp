// Compiles one stage object of a protocol file to a PlannedStage, and one acquisition object to an
// Acquisition. Internal to compile_protocol(); runs on the loading thread.
//
// Stages are compiled in plan order: the compiler carries what is known of the frame's state from one stage to
// the next (FrameState), so relative steps get absolute limits checks and ramps get duration estimates.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "protocol/field_reader.hpp"
#include "protocol/stage_plan.hpp"

namespace pressrig::protocol {

// What the protocol alone tells about the frame at a stage boundary (nullopt = depends on the specimen).
struct FrameState {
  std::optional<double> position;  // m
  std::optional<double> load;      // N
  std::optional<double> strain;    // 1
};

struct StageContext {
  const Sample& sample;
  const Limits& limits;
  const Acquisition& default_acquisition;
};

// Reads {"rate": "50 Hz"} or {"log": {"first": "1 ms", "per_decade": 20}}; starts from `defaults`.
std::optional<Acquisition> read_acquisition(FieldReader& reader, const Acquisition& defaults);

// `reader` reads the stage object; `name_prefix` is "" or "ladder[3]/". Updates `state` and `peak_load`.
std::optional<PlannedStage> compile_stage(FieldReader& reader, const std::string& name_prefix, std::uint32_t index,
                                          const StageContext& context, FrameState& state, double& peak_load);

}  // namespace pressrig::protocol
