// The command vocabulary of a frame controller: what any frame, real or simulated, accepts and reports.
//
// Plain value types, standard library only, shared by the Press interface (drivers/), the wire codec and the
// frame emulator (sim/). Everything is SI: positions in m, loads in N, strains dimensionless, times in s.
//
// Sign convention (a compression press): position is the crosshead's travel into the specimen from the
// frame's zero, load is the compressive force, strain is the specimen's shortening over its gauge length.
// All three are positive in compression.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace pressrig::frame {

enum class ControlMode : std::uint8_t { position, load, strain };

// Channels a frame measures; stress is derived by the host from load and the specimen area.
enum class Channel : std::uint8_t { time, position, load, strain };

enum class Comparison : std::uint8_t { greater_equal, less_equal };

// A condition that ends a segment early when a measured channel crosses a threshold.
struct ChannelCondition {
  Channel channel = Channel::load;
  Comparison comparison = Comparison::greater_equal;
  double threshold = 0.0;  // SI unit of the channel
};

enum class SegmentKind : std::uint8_t {
  ramp,  // move the setpoint at `rate` towards `target` (or without bound when target is NaN)
  hold,  // keep the setpoint where it is
  sine,  // setpoint = mean + amplitude * sin(2 pi f t), starting at the mean and rising
  step,  // move to `target` at `rate`; ends when the target is reached
};

inline constexpr double no_value = std::numeric_limits<double>::quiet_NaN();

// The most `until` conditions one segment may hold. The wire format's QUEUE carries no more, and every press
// and the protocol compiler keep to it, so that a file that validates runs on every press.
inline constexpr std::size_t max_until_conditions = 16;

// One entry of the frame's segment queue. The frame runs segments back to back; each ends on the first of:
// target reached (ramp/step with a finite target), `duration` elapsed, `cycles` completed (sine), or any of the
// `until` conditions met.
struct Segment {
  SegmentKind kind = SegmentKind::hold;
  ControlMode mode = ControlMode::position;

  double target = no_value;  // ramp/step: the setpoint to reach (SI unit of `mode`)
  bool target_is_relative = false;  // target is an increment from the setpoint at segment start
  double rate = no_value;  // ramp/step: |d setpoint/dt| (unit of `mode` per s)

  double mean = no_value;       // sine: SI unit of `mode`
  double amplitude = no_value;  // sine
  double frequency = no_value;  // sine, Hz
  std::uint64_t cycles = 0;     // sine: cycles to run (0 = bounded only by duration/conditions)

  double duration = no_value;  // s; NaN = no time bound
  std::vector<ChannelCondition> until;

  double stream_rate = 100.0;  // Hz: the sample stream's rate while this segment runs
  std::uint32_t tag = 0;       // echoed in every sample and event of this segment (the host's stage index)
};

// Why a segment ended, reported with its `segment_done` event.
enum class SegmentEnd : std::uint8_t { target_reached, duration, cycles, condition, stopped };

enum class LimitAction : std::uint8_t {
  indicate,  // report only
  hold,      // hold position where it is
  unload,    // ramp the load down to zero, then hold
  stop,      // stop the segment queue, hold position
  estop,     // cut drive power at once
};

// A limit detector armed in the frame controller: trips when the channel leaves [lower, upper].
struct LimitDetector {
  std::uint32_t id = 0;
  Channel channel = Channel::load;
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  LimitAction action = LimitAction::hold;
};

// One sample of the frame's stream. `time` is the frame's own clock: the only clock a run follows.
struct Sample {
  std::uint64_t sequence = 0;  // consecutive from 0; a gap means samples were lost
  double time = 0.0;           // s since the frame was activated
  double position = 0.0;       // m
  double load = 0.0;           // N
  double strain = 0.0;         // 1
  double setpoint = 0.0;       // SI unit of `mode`
  ControlMode mode = ControlMode::position;
  std::uint32_t tag = 0;       // tag of the segment running when the sample was taken
};

enum class FrameEventKind : std::uint8_t {
  segment_started,
  segment_done,
  queue_empty,
  limit_tripped,
  specimen_break,
  watchdog,
  estop,
  fault,
};

struct FrameEvent {
  FrameEventKind kind = FrameEventKind::fault;
  double time = 0.0;  // frame clock, s
  std::uint32_t tag = 0;
  SegmentEnd segment_end = SegmentEnd::stopped;  // segment_done only
  std::uint32_t limit_id = 0;                   // limit_tripped only
  double value = no_value;                      // limit_tripped: the channel value that tripped it
  std::string message;
};

// What a frame says about itself on identification.
struct FrameIdentity {
  std::string vendor;
  std::string model;
  std::string serial;
  std::string firmware;
  double load_capacity = 0.0;   // N
  double stroke = 0.0;          // m, usable crosshead travel
  double max_speed = 0.0;       // m/s
  double servo_rate = 0.0;      // Hz
  double max_stream_rate = 0.0; // Hz
};

// The specimen the host tells the frame about: the gauge length turns travel into strain; the simulated
// frame also builds its specimen model from it.
struct SpecimenGeometry {
  double height = 0.0;         // m, initial height = strain gauge length
  double area = 0.0;           // m^2, loaded cross-section
  double grain_diameter = 0.0; // m (0 when not granular)
};

std::string to_string(ControlMode);
std::string to_string(Channel);
std::string to_string(SegmentKind);
std::string to_string(SegmentEnd);
std::string to_string(LimitAction);
std::string to_string(FrameEventKind);

// The SI unit of a mode's setpoint and of a channel's value: "m", "N", "1" (strain), "s" (time).
const char* si_unit(ControlMode);
const char* si_unit(Channel);

}  // namespace pressrig::frame
