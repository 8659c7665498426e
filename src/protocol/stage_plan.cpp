#include "protocol/stage_plan.hpp"

#include <cmath>
#include <numbers>

namespace pressrig::protocol {

double Acquisition::stream_rate() const {
  if (log_spaced) return log_stream_rate;
  if (!(rate < slow_stream_rate)) return rate;
  // The whole-millisecond periods from 100 ms down to 10 (a stream of 100 Hz at most, which any frame gives),
  // the slowest stream first.
  for (int period_ms = static_cast<int>(1000.0 / slow_stream_rate); period_ms >= 10; --period_ms) {
    const double stream = 1000.0 / period_ms;
    const double multiple = stream / rate;
    if (std::abs(multiple - std::round(multiple)) <= 1e-9 * multiple) return stream;
  }
  return slow_stream_rate;
}

double Sample::area() const { return std::numbers::pi * cup_diameter * cup_diameter / 4.0; }

double Sample::volume_fraction(double current_height) const {
  if (mass <= 0.0 || density <= 0.0 || current_height <= 0.0) return std::nan("");
  return mass / (density * area() * current_height);
}

frame::SpecimenGeometry Sample::geometry() const { return {height, area(), grain_diameter}; }

std::string to_string(StageKind kind) {
  switch (kind) {
    case StageKind::ramp: return "ramp";
    case StageKind::hold: return "hold";
    case StageKind::cycle: return "cycle";
    case StageKind::step: return "step";
  }
  return "unknown";
}

std::string to_string(StageControl control) {
  switch (control) {
    case StageControl::position: return "position";
    case StageControl::load: return "load";
    case StageControl::stress: return "stress";
    case StageControl::strain: return "strain";
  }
  return "unknown";
}

}  // namespace pressrig::protocol
