// SegmentGenerator: the setpoint waveform of the running segment, as a frame controller computes it.
//
// begin() is called by SimulatedFrame when a segment starts, with the setpoint it starts from (already
// converted to the segment's mode, so mode switches are bumpless) and relative targets resolved against it.
// next() is called once per servo tick while the segment runs (not while held); it is inline, allocation
// free and never throws. Time is counted in whole ticks so results do not depend on accumulated rounding.
// Single-threaded.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>

#include "drivers/frame_types.hpp"

namespace pressrig::sim {

class SegmentGenerator {
 public:
  void begin(const frame::Segment& segment, double start_setpoint, double servo_rate);

  double next() {
    ++ticks_;
    const double t = static_cast<double>(ticks_) * tick_;
    switch (kind_) {
      case frame::SegmentKind::hold: break;
      case frame::SegmentKind::ramp:
      case frame::SegmentKind::step:
        if (jump_) {
          setpoint_ = target_;
          target_reached_ = true;
        } else {
          setpoint_ = start_ + velocity_ * t;
          if (bounded_ && (setpoint_ - target_) * velocity_ >= 0.0) {
            setpoint_ = target_;
            target_reached_ = true;
          }
        }
        break;
      case frame::SegmentKind::sine:
        if (cycle_ticks_ != 0 && ticks_ >= cycle_ticks_) {
          setpoint_ = mean_;
          cycles_done_ = true;
        } else {
          setpoint_ = mean_ + amplitude_ * std::sin(angular_frequency_ * t);
        }
        break;
    }
    return setpoint_;
  }

  double setpoint() const { return setpoint_; }
  std::uint64_t ticks() const { return ticks_; }
  bool target_reached() const { return target_reached_; }
  bool cycles_done() const { return cycles_done_; }
  bool duration_done() const { return ticks_ >= duration_ticks_; }

 private:
  frame::SegmentKind kind_ = frame::SegmentKind::hold;
  double tick_ = 1e-3;
  std::uint64_t ticks_ = 0;
  std::uint64_t duration_ticks_ = std::numeric_limits<std::uint64_t>::max();
  std::uint64_t cycle_ticks_ = 0;
  double setpoint_ = 0.0;
  double start_ = 0.0;
  double target_ = 0.0;
  double velocity_ = 0.0;  // signed d setpoint / dt
  bool bounded_ = false;
  bool jump_ = false;
  double mean_ = 0.0;
  double amplitude_ = 0.0;
  double angular_frequency_ = 0.0;
  bool target_reached_ = false;
  bool cycles_done_ = false;
};

}  // namespace pressrig::sim
