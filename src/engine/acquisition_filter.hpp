// AcquisitionFilter: decides which streamed samples of a stage are kept, per the stage's acquisition settings.
//
// Uniform acquisition keeps every sample (the frame already streams at the stage's rate). Log-spaced acquisition
// keeps the first sample of the stage and then one sample per log-spaced instant after the stage start, so a
// relaxation hold is dense after the step and sparse later. Owned and called by the engine's thread only.
#pragma once

#include "protocol/stage_plan.hpp"

namespace pressrig::engine {

class AcquisitionFilter {
 public:
  void begin_stage(const protocol::Acquisition& acquisition, double stage_start_time);
  // True when the sample taken at frame time `time` is to be kept.
  bool keep(double time);

 private:
  protocol::Acquisition acquisition_;
  double stage_start_ = 0.0;
  bool first_pending_ = true;
  double next_offset_ = 0.0;  // s after stage start of the next log-spaced sample
  double growth_ = 1.0;       // ratio between successive log-spaced instants
};

}  // namespace pressrig::engine
