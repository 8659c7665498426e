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
}

bool AcquisitionFilter::keep(double time) {
  if (!acquisition_.log_spaced) return true;
  if (first_pending_) {
    first_pending_ = false;
    return true;
  }
  const double offset = time - stage_start_;
  if (offset + 1e-12 < next_offset_) return false;
  // Skip the instants this sample already passed: the stream may be coarser than the early log spacing.
  while (next_offset_ <= offset + 1e-12) next_offset_ *= growth_;
  return true;
}

}  // namespace pressrig::engine
