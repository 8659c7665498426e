// SimulatedFrame: construction, commands and segment sequencing. The per-tick physics is in
// simulated_frame_tick.cpp.
#include "sim/frame/simulated_frame.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace pressrig::sim {
namespace {

bool finite(double value) { return std::isfinite(value); }

}  // namespace

SimulatedFrame::SimulatedFrame(const FrameParameters& parameters, std::unique_ptr<SpecimenModel> specimen,
                               std::uint64_t seed)
    : parameters_(parameters), specimen_(std::move(specimen)), noise_(seed) {
  parameters_.validate();
  if (!specimen_) throw std::invalid_argument("SimulatedFrame: no specimen model given");
  gauge_length_ = specimen_->geometry().height;
  if (!(gauge_length_ > 0.0)) throw std::invalid_argument("SimulatedFrame: specimen height must be > 0");
  tick_ = 1.0 / parameters_.servo_rate;
  compliance_ = 1.0 / parameters_.frame_stiffness;
  integral_gain_ = 4.0 * std::numbers::pi * std::numbers::pi * parameters_.control_bandwidth *
                   parameters_.integral_bandwidth;
  // The seed is in the identity so that a host driving this frame over the wire can record it.
  identity_ = {"pressrig",
               "SimulatedFrame (" + specimen_->name() + ", seed " + std::to_string(seed) + ")",
               parameters_.serial,
               "pressrig-sim 1",
               parameters_.load_capacity,
               parameters_.stroke,
               parameters_.max_speed,
               parameters_.servo_rate,
               parameters_.servo_rate};
  stream_divider_ = static_cast<std::uint32_t>(std::max(1.0, std::round(parameters_.servo_rate / 100.0)));
  measure();
}

frame::Sample SimulatedFrame::current() const {
  return {sequence_, time(), measured_position_, measured_load_, measured_strain_, setpoint_, mode_, tag_};
}

frame::FrameEvent SimulatedFrame::event(frame::FrameEventKind kind) const {
  frame::FrameEvent result;
  result.kind = kind;
  result.time = time();
  result.tag = tag_;
  return result;
}

FrameStatus SimulatedFrame::check_commandable() const {
  if (state_ == FrameState::inactive) return FrameStatus::rejected("frame is not active");
  if (state_ == FrameState::estopped) return FrameStatus::rejected("frame is e-stopped (reset_estop first)");
  return FrameStatus::ok();
}

FrameStatus SimulatedFrame::activate(const std::vector<frame::LimitDetector>& limits) {
  if (state_ != FrameState::inactive) return FrameStatus::rejected("frame is already active");
  for (const auto& limit : limits) {
    if (std::isnan(limit.lower) || std::isnan(limit.upper) || limit.lower > limit.upper) {
      std::ostringstream why;
      why << "limit " << limit.id << " on " << frame::to_string(limit.channel) << ": bounds [" << limit.lower
          << ", " << limit.upper << "] are not an interval";
      return FrameStatus::rejected(why.str());
    }
  }
  limits_.clear();
  for (const auto& limit : limits) limits_.push_back({limit, false});
  ticks_ = 0;
  sequence_ = 0;
  stream_countdown_ = stream_divider_;
  queue_.clear();
  pending_events_.clear();
  limit_hold_ = false;
  unloading_ = false;
  tag_ = 0;
  state_ = FrameState::idle;
  hold_position();
  return FrameStatus::ok();
}

FrameStatus SimulatedFrame::deactivate() {
  if (state_ == FrameState::inactive) return FrameStatus::ok();
  abort_queue(pending_events_);
  velocity_ = 0.0;
  state_ = FrameState::inactive;
  return FrameStatus::ok();
}

// Names the rates the frame can stream at, so that the operator can pick one for the protocol.
std::string SimulatedFrame::stream_rate_refusal(double asked) const {
  std::ostringstream text;
  text.precision(6);
  text << "stream rate " << asked << " Hz: this frame streams at its servo rate of " << parameters_.servo_rate
       << " Hz divided by a whole number (";
  for (int n = 1; n <= 5; ++n) text << parameters_.servo_rate / n << ", ";
  text << "... Hz)";
  return text.str();
}

FrameStatus SimulatedFrame::validate(const frame::Segment& s) const {
  const auto reject = [&](const std::string& what) {
    return FrameStatus::rejected(frame::to_string(s.kind) + " segment (tag " + std::to_string(s.tag) +
                                 "): " + what);
  };
  const double divider = parameters_.servo_rate / s.stream_rate;
  if (!(s.stream_rate > 0.0) || s.stream_rate > parameters_.servo_rate ||
      std::abs(divider - std::round(divider)) > 1e-6 * divider)
    return reject(stream_rate_refusal(s.stream_rate));
  // The frame streams every divider-th servo step, counted in 32 bits: a rate so low that the divider does
  // not fit passes the whole-number check above (1e303 is whole) and would overflow the count's conversion.
  if (!(divider <= static_cast<double>(std::numeric_limits<std::uint32_t>::max()))) {
    std::ostringstream text;
    text << "stream rate " << s.stream_rate << " Hz: the servo rate of " << parameters_.servo_rate
         << " Hz divided by it, " << divider << ", is more than a stream divider holds ("
         << std::numeric_limits<std::uint32_t>::max() << ")";
    return reject(text.str());
  }
  if (!std::isnan(s.duration) && !(s.duration >= 0.0)) return reject("duration must be >= 0 s or unset");
  if (std::isinf(s.target)) return reject("target must be finite or unset");
  if (s.until.size() > frame::max_until_conditions)
    return reject(std::to_string(s.until.size()) + " end conditions, more than the " +
                  std::to_string(frame::max_until_conditions) + " a segment holds");
  for (const auto& condition : s.until)
    if (!finite(condition.threshold)) return reject("an end condition's threshold is not finite");
  switch (s.kind) {
    case frame::SegmentKind::hold: break;
    case frame::SegmentKind::ramp:
      if (!(finite(s.rate) && s.rate != 0.0))
        return reject("rate must be finite and non-zero");
      break;
    case frame::SegmentKind::step:
      if (!finite(s.target)) return reject("target is required");
      if (!std::isnan(s.rate) && !std::isinf(s.rate) && !(s.rate != 0.0))
        return reject("rate must be non-zero (or unset for an immediate step)");
      break;
    case frame::SegmentKind::sine:
      if (!(finite(s.amplitude) && s.amplitude >= 0.0)) return reject("amplitude must be finite and >= 0");
      if (!(s.frequency > 0.0 && s.frequency * 10.0 <= parameters_.servo_rate)) {
        std::ostringstream why;
        why.precision(6);
        why << "frequency " << s.frequency << " Hz: this frame's servo loop (" << parameters_.servo_rate
            << " Hz) runs sines of more than 0 and at most " << parameters_.servo_rate / 10.0 << " Hz";
        return reject(why.str());
      }
      if (std::isinf(s.mean)) return reject("mean must be finite or unset");
      break;
  }
  return FrameStatus::ok();
}

FrameStatus SimulatedFrame::queue(const frame::Segment& segment) {
  if (auto status = check_commandable(); !status) return status;
  if (auto status = validate(segment); !status) return status;
  queue_.push_back(segment);
  return FrameStatus::ok();
}

FrameStatus SimulatedFrame::start() {
  if (auto status = check_commandable(); !status) return status;
  if (state_ == FrameState::running) return FrameStatus::rejected("segments are already running");
  if (state_ == FrameState::paused) return FrameStatus::rejected("segments are held (use resume)");
  if (queue_.empty()) return FrameStatus::rejected("segment queue is empty");
  unloading_ = false;
  begin_next_segment(pending_events_);
  return FrameStatus::ok();
}

FrameStatus SimulatedFrame::hold() {
  if (auto status = check_commandable(); !status) return status;
  if (state_ == FrameState::running) state_ = FrameState::paused;
  return FrameStatus::ok();
}

FrameStatus SimulatedFrame::resume() {
  if (auto status = check_commandable(); !status) return status;
  if (state_ == FrameState::running) return FrameStatus::ok();
  if (state_ != FrameState::paused) return FrameStatus::rejected("no held segment to resume");
  if (limit_hold_) {
    // Back to the segment's own control, from where its waveform was frozen.
    switch_mode(segment_.mode, generator_.setpoint());
    limit_hold_ = false;
  }
  state_ = FrameState::running;
  return FrameStatus::ok();
}

FrameStatus SimulatedFrame::stop() {
  if (auto status = check_commandable(); !status) return status;
  abort_queue(pending_events_);
  hold_position();
  return FrameStatus::ok();
}

FrameStatus SimulatedFrame::estop() {
  if (state_ == FrameState::inactive) return FrameStatus::ok();  // the drive is off: nothing to cut
  if (state_ != FrameState::estopped) enter_estop(pending_events_, "e-stop commanded");
  return FrameStatus::ok();
}

FrameStatus SimulatedFrame::reset_estop() {
  if (state_ != FrameState::estopped) return FrameStatus::rejected("frame is not e-stopped");
  state_ = FrameState::idle;
  hold_position();
  return FrameStatus::ok();
}

void SimulatedFrame::switch_mode(frame::ControlMode mode, double setpoint) {
  mode_ = mode;
  setpoint_ = setpoint;
  previous_setpoint_ = setpoint;
  integral_velocity_ = 0.0;
}

void SimulatedFrame::hold_position() {
  unloading_ = false;
  switch_mode(frame::ControlMode::position, measured_position_);
}

void SimulatedFrame::begin_next_segment(std::vector<frame::FrameEvent>& events) {
  limit_hold_ = false;
  if (queue_.empty()) {
    state_ = FrameState::idle;
    events.push_back(event(frame::FrameEventKind::queue_empty));
    return;
  }
  segment_ = std::move(queue_.front());
  queue_.pop_front();
  // Bumpless transfer: a new mode starts from the measured value, the same mode from the last setpoint.
  if (segment_.mode != mode_) switch_mode(segment_.mode, measured(segment_.mode));
  previous_setpoint_ = setpoint_;
  generator_.begin(segment_, setpoint_, parameters_.servo_rate);
  tag_ = segment_.tag;
  stream_divider_ = static_cast<std::uint32_t>(std::round(parameters_.servo_rate / segment_.stream_rate));
  if (stream_countdown_ > stream_divider_) stream_countdown_ = stream_divider_;
  state_ = FrameState::running;
  events.push_back(event(frame::FrameEventKind::segment_started));
}

void SimulatedFrame::abort_queue(std::vector<frame::FrameEvent>& events) {
  if (state_ == FrameState::running || state_ == FrameState::paused) {
    auto done = event(frame::FrameEventKind::segment_done);
    done.segment_end = frame::SegmentEnd::stopped;
    events.push_back(done);
    state_ = FrameState::idle;
  }
  queue_.clear();
  limit_hold_ = false;
  unloading_ = false;
}

void SimulatedFrame::enter_estop(std::vector<frame::FrameEvent>& events, const std::string& why) {
  abort_queue(events);
  state_ = FrameState::estopped;
  velocity_ = 0.0;
  auto stopped = event(frame::FrameEventKind::estop);
  stopped.message = why;
  events.push_back(stopped);
}

double SimulatedFrame::measured(frame::ControlMode mode) const {
  switch (mode) {
    case frame::ControlMode::position: return measured_position_;
    case frame::ControlMode::load: return measured_load_;
    case frame::ControlMode::strain: return servo_strain_;
  }
  return 0.0;
}

double SimulatedFrame::measured(frame::Channel channel) const {
  switch (channel) {
    case frame::Channel::time: return time();
    case frame::Channel::position: return measured_position_;
    case frame::Channel::load: return measured_load_;
    case frame::Channel::strain: return measured_strain_;
  }
  return 0.0;
}

}  // namespace pressrig::sim
