// AcquisitionFilter: decides which streamed samples of a stage are kept, per the stage's acquisition
// settings.
//
// Every stage keeps its first sample. Uniform acquisition at or above protocol::min_stream_rate keeps every
// sample (the frame streams at the stage's rate); slower, the frame streams at min_stream_rate and the filter
// keeps the first sample within half a stream period of each instant k / rate after the stage start.
// Log-spaced acquisition keeps one sample per log-spaced instant after the stage start, so a relaxation hold
// is dense after the step and sparse later. Owned and called by the engine's thread only.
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
  double next_offset_ = 0.0;  // s after stage start of the next instant to keep a sample at
  double growth_ = 1.0;       // ratio between successive log-spaced instants
  bool thinned_ = false;      // uniform sampling slower than the stream
  double slack_ = 0.0;        // s: a sample this much before an instant counts as at it (thinned)
};

}  // namespace pressrig::engine
