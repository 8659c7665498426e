#include "sim/frame/segment_generator.hpp"

#include <limits>

namespace pressrig::sim {
namespace {

// Whole ticks needed to cover `seconds`, tolerant of the rounding in e.g. 0.3 * 1000. Saturates: a duration
// beyond 2^63 ticks (2.9e8 years at 1 kHz) runs as long as one without an end, where the plain cast would be
// undefined and in practice gave 0, a stage that ended at once.
std::uint64_t ticks_covering(double seconds, double servo_rate) {
  const double ticks = std::ceil(seconds * servo_rate - 1e-6);
  if (!(ticks < 9.2e18)) return std::numeric_limits<std::uint64_t>::max();
  return ticks > 0.0 ? static_cast<std::uint64_t>(ticks) : 0;
}

}  // namespace

void SegmentGenerator::begin(const frame::Segment& segment, double start_setpoint, double servo_rate) {
  *this = SegmentGenerator{};
  kind_ = segment.kind;
  tick_ = 1.0 / servo_rate;
  setpoint_ = start_setpoint;
  start_ = start_setpoint;
  if (std::isfinite(segment.duration)) duration_ticks_ = ticks_covering(segment.duration, servo_rate);

  switch (segment.kind) {
    case frame::SegmentKind::hold: break;
    case frame::SegmentKind::ramp:
    case frame::SegmentKind::step: {
      bounded_ = std::isfinite(segment.target);
      target_ =
          bounded_ ? (segment.target_is_relative ? start_setpoint + segment.target : segment.target) : 0.0;
      jump_ = bounded_ && !std::isfinite(segment.rate);
      if (bounded_) {
        velocity_ = (target_ >= start_setpoint ? 1.0 : -1.0) * std::abs(segment.rate);
        if (target_ == start_setpoint) jump_ = true;  // already there: done on the first tick
      } else {
        velocity_ = segment.rate;
      }
      break;
    }
    case frame::SegmentKind::sine:
      mean_ = std::isfinite(segment.mean) ? segment.mean : start_setpoint;
      amplitude_ = segment.amplitude;
      angular_frequency_ = 2.0 * std::numbers::pi * segment.frequency;
      if (segment.cycles > 0)
        cycle_ticks_ = ticks_covering(static_cast<double>(segment.cycles) / segment.frequency, servo_rate);
      break;
  }
}

}  // namespace pressrig::sim
