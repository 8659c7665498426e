// SimulatedFrame: an emulated servo frame controller (segment generator, servo loop, limit detectors, sample
// stream) pressing on a SpecimenModel through a compliant load train.
//
// Lifecycle: constructed from FrameParameters, a specimen and a seed (throws std::invalid_argument on bad
// parameters; never afterwards). inactive --activate()--> active (idle | running | paused | estopped)
// --deactivate()--> inactive. activate() zeroes the frame clock and the sample sequence and arms the limit
// detectors; start() runs the queued segments; when the queue runs dry the frame keeps the last setpoint in
// the last mode.
//
// Time: virtual only. advance(until) runs servo ticks (1/servo_rate each) until the frame clock reaches
// `until` and appends the samples and events produced; events caused by commands are delivered by the next
// advance(). Same parameters, seed and command sequence (at the same frame times) => bit-identical output.
//
// Threading: one thread calls everything (the in-process press, or the wire server's session).
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <vector>

#include "drivers/frame_types.hpp"
#include "sim/frame/frame_parameters.hpp"
#include "sim/frame/frame_status.hpp"
#include "sim/frame/noise_source.hpp"
#include "sim/frame/segment_generator.hpp"
#include "sim/specimen/specimen_model.hpp"

namespace pressrig::sim {

enum class FrameState : std::uint8_t { inactive, idle, running, paused, estopped };

class SimulatedFrame {
 public:
  SimulatedFrame(const FrameParameters& parameters, std::unique_ptr<SpecimenModel> specimen, std::uint64_t seed);

  const frame::FrameIdentity& identity() const { return identity_; }
  const FrameParameters& parameters() const { return parameters_; }
  const SpecimenModel& specimen() const { return *specimen_; }

  FrameStatus activate(const std::vector<frame::LimitDetector>& limits);
  FrameStatus deactivate();
  FrameStatus queue(const frame::Segment& segment);
  FrameStatus start();
  FrameStatus hold();
  FrameStatus resume();
  FrameStatus stop();
  FrameStatus estop();
  FrameStatus reset_estop();

  void advance(double until_time, std::vector<frame::Sample>& samples, std::vector<frame::FrameEvent>& events);

  double time() const { return static_cast<double>(ticks_) / parameters_.servo_rate; }
  bool idle() const { return queue_.empty() && state_ != FrameState::running && state_ != FrameState::paused; }
  FrameState state() const { return state_; }
  frame::ControlMode mode() const { return mode_; }
  double setpoint() const { return setpoint_; }
  // The measured channels at the current tick, as the next sample would carry them.
  frame::Sample current() const;

 private:
  struct ArmedLimit {
    frame::LimitDetector detector;
    bool tripped = false;
  };

  void tick(std::vector<frame::Sample>& samples, std::vector<frame::FrameEvent>& events);
  void update_setpoint();
  void drive_crosshead();
  void load_specimen();
  void measure();
  void check_segment_end(std::vector<frame::FrameEvent>& events);
  void check_limits(std::vector<frame::FrameEvent>& events);
  void check_break(std::vector<frame::FrameEvent>& events);

  void begin_next_segment(std::vector<frame::FrameEvent>& events);
  void abort_queue(std::vector<frame::FrameEvent>& events);
  void enter_estop(std::vector<frame::FrameEvent>& events, const std::string& why);
  void hold_position();
  void switch_mode(frame::ControlMode mode, double setpoint);
  void apply_limit_action(frame::LimitAction action, std::vector<frame::FrameEvent>& events);
  double measured(frame::ControlMode mode) const;  // what the servo of that mode closes its loop on
  double measured(frame::Channel channel) const;   // what the stream, the end conditions and limits read
  frame::FrameEvent event(frame::FrameEventKind kind) const;
  FrameStatus check_commandable() const;
  FrameStatus validate(const frame::Segment& segment) const;
  std::string stream_rate_refusal(double asked) const;

  FrameParameters parameters_;
  std::unique_ptr<SpecimenModel> specimen_;
  NoiseSource noise_;
  frame::FrameIdentity identity_;
  double tick_;                 // s
  double compliance_;           // m/N
  double gauge_length_;         // m
  double integral_gain_;        // 1/s^2: (2 pi f_control)(2 pi f_integral)

  FrameState state_ = FrameState::inactive;
  std::uint64_t ticks_ = 0;
  std::uint64_t sequence_ = 0;
  std::uint32_t stream_divider_ = 10;
  std::uint32_t stream_countdown_ = 10;

  // Segment queue and the running segment.
  std::deque<frame::Segment> queue_;
  frame::Segment segment_;
  SegmentGenerator generator_;
  bool limit_hold_ = false;  // a `hold` limit replaced the segment's control by a position hold
  bool unloading_ = false;   // an `unload` limit is ramping the load to zero

  // Servo.
  frame::ControlMode mode_ = frame::ControlMode::position;
  double setpoint_ = 0.0;
  double previous_setpoint_ = 0.0;
  double integral_velocity_ = 0.0;  // m/s, the servo's integral term; reset on every mode switch
  std::uint32_t tag_ = 0;

  // Mechanics (true values).
  double position_ = 0.0;      // crosshead, m
  double velocity_ = 0.0;      // m/s
  double compression_ = 0.0;   // specimen shortening, m
  double load_ = 0.0;          // N
  double stiffness_ = 0.0;     // specimen tangent, N/m

  // Measurements.
  double measured_position_ = 0.0;
  double measured_load_ = 0.0;
  double measured_strain_ = 0.0;  // the specimen's, as recorded and supervised
  double servo_strain_ = 0.0;     // the load train's compression over the gauge length: the strain servo's

  std::vector<ArmedLimit> limits_;
  bool break_reported_ = false;
  std::vector<frame::FrameEvent> pending_events_;  // produced by commands, delivered by advance()
};

}  // namespace pressrig::sim
