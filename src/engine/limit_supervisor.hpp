// LimitSupervisor: the host's watch over the protocol's software limits, sample by sample.
//
// The frame's own limit detectors (armed from the same limits, slightly wider, see frame_detectors()) act first
// and in the controller; this is the second line that ends the run when a sample leaves the envelope. Owned and
// called by the engine's thread; check() is on the sample path, so it only compares numbers.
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
  explicit LimitSupervisor(const protocol::Limits& limits) : limits_(limits) {}

  std::optional<LimitTrip> check(const frame::Sample& sample) const;

  // Detectors for the frame controller: the same envelope widened by `margin` (a fraction), action unload, so
  // the frame itself unloads if the host is too slow to react.
  std::vector<frame::LimitDetector> frame_detectors(double margin = 0.05) const;

 private:
  protocol::Limits limits_;
};

}  // namespace pressrig::engine
