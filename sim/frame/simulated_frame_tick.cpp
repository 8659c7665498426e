// SimulatedFrame: one servo tick (setpoint, servo law, crosshead, compliant load train, measurement, end
// conditions, limits, stream). The hot path: no allocation except when an event or sample is appended, no
// virtual call except the specimen's step().
#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "sim/frame/simulated_frame.hpp"

namespace pressrig::sim {
namespace {

double quantise(double value, double resolution) {
  return resolution > 0.0 ? std::round(value / resolution) * resolution : value;
}

double clamp_magnitude(double value, double limit) { return std::clamp(value, -limit, limit); }

}  // namespace

void SimulatedFrame::advance(double until_time, std::vector<frame::Sample>& samples,
                             std::vector<frame::FrameEvent>& events) {
  if (!pending_events_.empty()) {
    events.insert(events.end(), pending_events_.begin(), pending_events_.end());
    pending_events_.clear();
  }
  if (!(until_time > time())) return;
  const auto target_ticks = static_cast<std::uint64_t>(std::floor(until_time * parameters_.servo_rate + 1e-6));
  while (ticks_ < target_ticks) tick(samples, events);
}

void SimulatedFrame::tick(std::vector<frame::Sample>& samples, std::vector<frame::FrameEvent>& events) {
  ++ticks_;
  update_setpoint();
  drive_crosshead();
  load_specimen();
  measure();
  if (state_ == FrameState::running) check_segment_end(events);
  if (state_ != FrameState::inactive) {
    check_limits(events);
    check_break(events);
    if (--stream_countdown_ == 0) {
      stream_countdown_ = stream_divider_;
      samples.push_back(current());
      ++sequence_;
    }
  }
}

void SimulatedFrame::update_setpoint() {
  if (state_ == FrameState::running) {
    setpoint_ = generator_.next();
  } else if (unloading_) {
    const double step = parameters_.unload_rate * tick_;
    if (std::abs(setpoint_) <= step) {
      hold_position();  // unloaded: keep the crosshead where the load reached zero
    } else {
      setpoint_ -= std::copysign(step, setpoint_);
    }
  }
}

// Velocity command = feed-forward of the setpoint's rate + proportional + integral feedback on the error, all
// divided by the plant gain d(measured)/d(crosshead travel) so that every mode closes the loop at the same
// bandwidth. The proportional part is capped at the speed from which the crosshead can still stop within the
// remaining error (sqrt(2 a e)), which keeps large steps from overshooting under the acceleration limit; the
// integral only runs while the crosshead is not saturated (anti-windup).
void SimulatedFrame::drive_crosshead() {
  if (state_ == FrameState::inactive || state_ == FrameState::estopped) {
    velocity_ = 0.0;
    return;
  }
  double plant_gain = 1.0;
  switch (mode_) {
    case frame::ControlMode::position: break;
    case frame::ControlMode::load: {
      const double specimen = std::max(stiffness_, parameters_.min_stiffness);
      plant_gain = specimen * parameters_.frame_stiffness / (specimen + parameters_.frame_stiffness);
      break;
    }
    case frame::ControlMode::strain:
      plant_gain = parameters_.frame_stiffness / ((stiffness_ + parameters_.frame_stiffness) * gauge_length_);
      break;
  }
  // The measurement is from the end of the last tick: compare it with the setpoint of that tick (comparing with
  // this tick's would count the setpoint's increment twice, once here and once in the feed-forward).
  const double feed_forward = (setpoint_ - previous_setpoint_) / (tick_ * plant_gain);
  const double travel_error = (previous_setpoint_ - measured(mode_)) / plant_gain;
  previous_setpoint_ = setpoint_;
  const double proportional = 2.0 * std::numbers::pi * parameters_.control_bandwidth * std::abs(travel_error);
  const double stoppable = std::sqrt(2.0 * parameters_.max_acceleration * std::abs(travel_error));
  double command =
      feed_forward + std::copysign(std::min(proportional, stoppable), travel_error) + integral_velocity_;
  // (by the specimen's load, not its stiffness: a soft specimen touched is no gap to seek across)
  const bool seeking_contact = mode_ == frame::ControlMode::load && !(load_ > 0.0);
  if (seeking_contact) command = clamp_magnitude(command, parameters_.contact_approach_speed);

  const double max_change = parameters_.max_acceleration * tick_;
  const double wanted = velocity_ + clamp_magnitude(command - velocity_, max_change);
  const bool saturated = wanted != command || std::abs(wanted) > parameters_.max_speed;
  velocity_ = clamp_magnitude(wanted, parameters_.max_speed);
  if (!saturated && !seeking_contact) integral_velocity_ += integral_gain_ * tick_ * travel_error;
  position_ += velocity_ * tick_;
}

// Series load train: compression = travel - gap - load * compliance. Linearising the specimen about the last
// tick (load F0, stiffness K, compression c0) gives c = (x - C (F0 - K c0)) / (1 + C K), unconditionally
// stable for any specimen stiffness.
void SimulatedFrame::load_specimen() {
  const double travel = position_ - parameters_.initial_gap;
  const double compression =
      (travel - compliance_ * (load_ - stiffness_ * compression_)) / (1.0 + compliance_ * stiffness_);
  compression_ = compression;
  load_ = specimen_->step(compression, tick_);
  stiffness_ = specimen_->tangent_stiffness();
}

void SimulatedFrame::measure() {
  measured_load_ =
      quantise(load_ + parameters_.load_noise * noise_.next_gaussian(), parameters_.load_resolution);
  measured_position_ =
      quantise(position_ + parameters_.position_noise * noise_.next_gaussian(), parameters_.position_resolution);
  // The strain channel reads the specimen: a platen that has lifted off it leaves it at its permanent set,
  // and the gap above it is no strain of the specimen's (it read as a 26 % extension until 2026-12-24). The
  // strain servo closes its loop on the load train's compression instead, which follows the crosshead there
  // too: on the specimen's reading it would drive the crosshead to the stroke limit for any strain below the
  // set.
  const double compression_strain = compression_ / gauge_length_;
  const double permanent_set = 1.0 - specimen_->rest_height() / gauge_length_;
  const double noise = parameters_.strain_noise * noise_.next_gaussian();
  servo_strain_ = quantise(compression_strain + noise, parameters_.strain_resolution);
  measured_strain_ =
      quantise(std::max(compression_strain, permanent_set) + noise, parameters_.strain_resolution);
}

void SimulatedFrame::check_segment_end(std::vector<frame::FrameEvent>& events) {
  frame::SegmentEnd end = frame::SegmentEnd::stopped;
  bool ended = true;
  if (generator_.target_reached()) {
    end = frame::SegmentEnd::target_reached;
  } else if (generator_.cycles_done()) {
    end = frame::SegmentEnd::cycles;
  } else if (generator_.duration_done()) {
    end = frame::SegmentEnd::duration;
  } else {
    ended = false;
    for (const auto& condition : segment_.until) {
      const double value = measured(condition.channel);
      const bool met = condition.comparison == frame::Comparison::greater_equal ? value >= condition.threshold
                                                                                 : value <= condition.threshold;
      if (met) {
        end = frame::SegmentEnd::condition;
        ended = true;
        break;
      }
    }
  }
  if (!ended) return;
  auto done = event(frame::FrameEventKind::segment_done);
  done.segment_end = end;
  events.push_back(done);
  begin_next_segment(events);
}

void SimulatedFrame::check_limits(std::vector<frame::FrameEvent>& events) {
  if (state_ != FrameState::estopped) {
    const double half_stroke = 0.5 * parameters_.stroke;
    const bool overload = std::abs(measured_load_) > parameters_.load_capacity;
    const bool overtravel = std::abs(measured_position_) > half_stroke;
    if (overload || overtravel) {
      std::ostringstream why;
      if (overload)
        why << "load " << measured_load_ << " N beyond the frame capacity " << parameters_.load_capacity << " N";
      else
        why << "position " << measured_position_ << " m beyond the stroke +-" << half_stroke << " m";
      auto fault = event(frame::FrameEventKind::fault);
      fault.value = overload ? measured_load_ : measured_position_;
      fault.message = why.str();
      events.push_back(fault);
      enter_estop(events, "hard limit: " + why.str());
    }
  }
  for (auto& armed : limits_) {
    if (armed.tripped) continue;
    const auto& detector = armed.detector;
    const double value = measured(detector.channel);
    if (value >= detector.lower && value <= detector.upper) continue;
    armed.tripped = true;
    auto tripped = event(frame::FrameEventKind::limit_tripped);
    tripped.limit_id = detector.id;
    tripped.value = value;
    const char* unit = detector.channel == frame::Channel::load       ? " N"
                       : detector.channel == frame::Channel::position ? " m"
                       : detector.channel == frame::Channel::time     ? " s"
                                                                      : "";  // strain: a ratio
    std::ostringstream why;
    why << "limit " << detector.id << ": " << frame::to_string(detector.channel) << " = " << value << unit
        << " outside [" << detector.lower << ", " << detector.upper << "]" << unit << ", action "
        << frame::to_string(detector.action);
    tripped.message = why.str();
    events.push_back(tripped);
    apply_limit_action(detector.action, events);
  }
}

void SimulatedFrame::apply_limit_action(frame::LimitAction action, std::vector<frame::FrameEvent>& events) {
  if (state_ == FrameState::estopped) return;  // nothing is safer than an e-stop
  switch (action) {
    case frame::LimitAction::indicate: break;
    case frame::LimitAction::hold:
      if (state_ == FrameState::running || state_ == FrameState::paused) {
        state_ = FrameState::paused;
        limit_hold_ = true;
      }
      hold_position();
      break;
    case frame::LimitAction::unload:
      abort_queue(events);
      switch_mode(frame::ControlMode::load, measured_load_);
      unloading_ = true;
      break;
    case frame::LimitAction::stop:
      abort_queue(events);
      hold_position();
      break;
    case frame::LimitAction::estop: enter_estop(events, "limit action"); break;
  }
}

void SimulatedFrame::check_break(std::vector<frame::FrameEvent>& events) {
  if (break_reported_ || !specimen_->broken()) return;
  break_reported_ = true;
  auto broke = event(frame::FrameEventKind::specimen_break);
  broke.value = measured_load_;
  broke.message = specimen_->name() + " specimen broke";
  events.push_back(broke);
  if (state_ == FrameState::estopped) return;
  abort_queue(events);
  hold_position();
}

}  // namespace pressrig::sim
