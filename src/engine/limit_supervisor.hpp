// LimitSupervisor: the host's watch over the protocol's software limits, sample by sample.
//
// The frame's own limit detectors (armed from the same limits, slightly wider, see frame_detectors()) act
// first and in the controller; this is the second line that ends the run when a sample leaves the envelope.
// Owned and called by the engine's thread; check() is on the sample path, so it only compares numbers. It is
// given every streamed sample in order and keeps where the current crosshead-speed span began.
//
// The measured crosshead speed is supervised when the protocol gives max_speed. max_rate bounds only what a
// stage commands, at load time: in load and stress control the speed is the specimen's (a soft packing's 1
// Hz cycles run the crosshead at 80-140 mm/min), and in strain control the crosshead also takes up the
// frame's deflection. The speed is measured over spans of at least speed_span of frame time, since two
// samples 1 ms apart differ by the position sensor's noise (1 um of it reads as 60 mm/min), and trips above
// max_speed widened by speed_margin (as the frame detectors are) plus position_allowance over the span.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "drivers/frame_types.hpp"
#include "protocol/stage_plan.hpp"

namespace pressrig::engine {

struct LimitTrip {
  std::string what;  // "load 2105.3 N exceeds the limit 2000 N"
};

class LimitSupervisor {
 public:
  static constexpr double speed_span = 0.1;           // s of frame time
  static constexpr double speed_margin = 0.05;        // fraction of max_speed
  static constexpr double position_allowance = 5e-6;  // m over a span: a few um of sensor noise

  explicit LimitSupervisor(const protocol::Limits& limits) : limits_(limits) {}

  std::optional<LimitTrip> check(const frame::Sample& sample);

  // Detectors for the frame controller: the same envelope widened by `margin` (a fraction), action unload, so
  // the frame itself unloads if the host is too slow to react.
  std::vector<frame::LimitDetector> frame_detectors(double margin = 0.05) const;

 private:
  std::optional<LimitTrip> check_speed(const frame::Sample& sample);

  protocol::Limits limits_;
  bool span_started_ = false;
  double span_time_ = 0.0;      // s, frame clock
  double span_position_ = 0.0;  // m
};

}  // namespace pressrig::engine
