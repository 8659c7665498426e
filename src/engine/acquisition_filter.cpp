#include "engine/acquisition_filter.hpp"

#include <algorithm>
#include <cmath>

namespace pressrig::engine {

void AcquisitionFilter::begin_stage(const protocol::Acquisition& acquisition, double stage_start_time) {
  acquisition_ = acquisition;
  stage_start_ = stage_start_time;
  first_pending_ = true;
  next_offset_ = std::max(acquisition.log_first, 1e-9);
  growth_ = std::pow(10.0, 1.0 / std::max(acquisition.log_per_decade, 1));
  thinned_ = !acquisition.log_spaced && acquisition.rate < acquisition.stream_rate();
  if (thinned_) {
    instant_ = 1.0;
    slack_ = 0.5 / acquisition.stream_rate();
  }
}

bool AcquisitionFilter::keep(double time) {
  if (first_pending_) {
    first_pending_ = false;
    return true;
  }
  const double offset = time - stage_start_;
  if (thinned_) {
    if (offset < instant_ / acquisition_.rate - slack_) return false;
    // The next instant after the ones this sample stands for (a gap in the stream may pass several). Kept as
    // an index, so that a long stage does not drift, and advanced by one at least, so that a sample on a tie
    // between two ticks cannot leave the next one standing for the same instant.
    instant_ = std::max(instant_ + 1.0, std::floor((offset + slack_) * acquisition_.rate) + 1.0);
    return true;
  }
  if (!acquisition_.log_spaced) return true;
  if (offset + 1e-12 < next_offset_) return false;
  // Skip the instants this sample already passed: the stream may be coarser than the early log spacing.
  while (next_offset_ <= offset + 1e-12) next_offset_ *= growth_;
  return true;
}

}  // namespace pressrig::engine
