// AcquisitionFilter: decides which streamed samples of a stage are kept, per the stage's acquisition
// settings.
//
// Every stage keeps its first sample. Uniform acquisition that streams at its own rate keeps every sample;
// one the frame streams faster (Acquisition::stream_rate(): below protocol::slow_stream_rate) keeps, for each
// instant k / rate after the stage start, the first sample within half a stream period before it or after it
// (one sample per instant; exact when the stream rate is a multiple of the rate).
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
  double next_offset_ = 0.0;  // s after stage start of the next log-spaced instant
  double growth_ = 1.0;       // ratio between successive log-spaced instants
  bool thinned_ = false;      // uniform sampling slower than the stream
  double slack_ = 0.0;        // s: a sample this much before an instant counts as at it (thinned)
  double instant_ = 1.0;      // index k of the next instant k / rate to keep a sample at (thinned)
};

}  // namespace pressrig::engine
