#include "engine/limit_supervisor.hpp"

#include <cmath>
#include <sstream>

#include "protocol/display.hpp"

namespace pressrig::engine {

namespace {

std::string describe(const char* channel, double value, double limit, const char* unit, double scale) {
  std::ostringstream text;
  text.precision(6);
  text << channel << ' ' << value * scale << ' ' << unit << " exceeds the limit " << limit * scale << ' ' << unit;
  return text.str();
}

bool is_set(double limit) { return std::isfinite(limit) && limit > 0.0; }

}  // namespace

std::optional<LimitTrip> LimitSupervisor::check(const frame::Sample& sample) {
  if (is_set(limits_.max_load) && std::abs(sample.load) > limits_.max_load)
    return LimitTrip{describe("load", sample.load, limits_.max_load, "kN", 1e-3)};
  if (is_set(limits_.max_stroke) && std::abs(sample.position) > limits_.max_stroke)
    return LimitTrip{describe("position", sample.position, limits_.max_stroke, "mm", 1e3)};
  return check_speed(sample);
}

std::optional<LimitTrip> LimitSupervisor::check_speed(const frame::Sample& sample) {
  if (!is_set(limits_.max_speed) || !std::isfinite(sample.time) || !std::isfinite(sample.position))
    return std::nullopt;
  if (!span_started_) {
    span_started_ = true;
    span_time_ = sample.time;
    span_position_ = sample.position;
    return std::nullopt;
  }
  const double span = sample.time - span_time_;
  if (span < speed_span * (1.0 - 1e-9)) return std::nullopt;  // 0.05 + 0.05 may sum to 0.0999...
  const double travel = std::abs(sample.position - span_position_);
  span_time_ = sample.time;
  span_position_ = sample.position;
  if (travel <= (1.0 + speed_margin) * limits_.max_speed * span + position_allowance) return std::nullopt;
  std::ostringstream text;
  text.precision(3);
  text << "crosshead speed " << protocol::show_speed(travel / span) << " over " << span
       << " s exceeds the limit max speed " << protocol::show_speed(limits_.max_speed);
  return LimitTrip{text.str()};
}

std::vector<frame::LimitDetector> LimitSupervisor::frame_detectors(double margin) const {
  std::vector<frame::LimitDetector> detectors;
  const double widen = 1.0 + margin;
  if (is_set(limits_.max_load)) {
    frame::LimitDetector load;
    load.id = 1;
    load.channel = frame::Channel::load;
    load.lower = -limits_.max_load * widen;
    load.upper = limits_.max_load * widen;
    load.action = frame::LimitAction::unload;
    detectors.push_back(load);
  }
  if (is_set(limits_.max_stroke)) {
    frame::LimitDetector stroke;
    stroke.id = 2;
    stroke.channel = frame::Channel::position;
    stroke.lower = -limits_.max_stroke * widen;
    stroke.upper = limits_.max_stroke * widen;
    stroke.action = frame::LimitAction::stop;
    detectors.push_back(stroke);
  }
  return detectors;
}

}  // namespace pressrig::engine
