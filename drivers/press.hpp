// The Press interface: how the run engine drives a frame, whatever carries the bytes.
//
// Lifecycle (after ros2_control's hardware interface):
//   unconfigured --configure()--> configured --activate()--> active --deactivate()--> configured
//   any state --fault--> failed (every call then returns a non-ok status; deactivate() still tries to make the
//   frame safe)
// configure() identifies the frame and tells it the specimen; activate() zeroes the frame clock, arms the limit
// detectors and starts the sample stream; segments are queued and started only while active.
//
// Threading: one thread (the engine's) calls every method; none is re-entrant. poll() is the only call that
// waits: it returns the samples and events that arrived, waiting at most `max_wait` of host time for the first.
// A simulated press advances its virtual clock inside poll(), so pacing is the press's business.
//
// Errors: methods do not throw once configure() has succeeded; they return a PressStatus. configure() throws
// PressError with context (what, which press) for a misconfiguration.
#pragma once

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <vector>

#include "drivers/frame_types.hpp"

namespace pressrig {

class PressError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class PressStatusCode {
  ok,
  not_active,      // call made in the wrong lifecycle state
  rejected,        // the frame refused the command (reason in message)
  link_lost,       // transport closed or timed out
  protocol_error,  // a reply or sample that could not be parsed, or a sequence gap
  frame_fault,     // the frame reported a fault / e-stop
};

struct PressStatus {
  PressStatusCode code = PressStatusCode::ok;
  std::string message;

  bool ok() const { return code == PressStatusCode::ok; }
  static PressStatus success() { return {}; }
};

std::string to_string(PressStatusCode);

// What a press says of its own link, for the run's record: a lost connection it resumed, say.
struct PressNote {
  double time = 0.0;  // s, frame clock: where in the stream it happened
  std::string message;
};

struct PollResult {
  std::vector<frame::Sample> samples;
  std::vector<frame::FrameEvent> events;
  std::vector<PressNote> notes;
  PressStatus status;
};

class Press {
 public:
  virtual ~Press() = default;

  virtual void configure(const frame::SpecimenGeometry& specimen) = 0;
  virtual const frame::FrameIdentity& identity() const = 0;
  // A one-line human description of the press, recorded with the run ("sim: elastic specimen, seed 1").
  virtual std::string description() const = 0;

  virtual PressStatus activate(const std::vector<frame::LimitDetector>& limits) = 0;
  virtual PressStatus deactivate() = 0;

  // Segment queue. start() runs queued segments in order; hold() freezes the current setpoint (the segment's
  // clock stops); resume() continues; stop() empties the queue and holds position.
  virtual PressStatus queue(const frame::Segment& segment) = 0;
  virtual PressStatus start() = 0;
  virtual PressStatus hold() = 0;
  virtual PressStatus resume() = 0;
  virtual PressStatus stop() = 0;
  virtual PressStatus estop() = 0;

  // Appends to `out` what arrived; returns with out.status not ok if the link or frame failed.
  virtual void poll(PollResult& out, std::chrono::milliseconds max_wait) = 0;

  // Host seconds this press may go without handing over a sample while it still judges its link itself (a
  // stall timeout, a reconnection window), which the run engine's own silence check adds to its allowance:
  // the press's failure, with the samples it holds and the cause, comes first. 0 for a press with no link.
  virtual double self_supervised_silence() const { return 0.0; }

  // Whether the press's clock runs only as fast as it is polled (a simulation at full speed, a virtual-clock
  // frame on the host's credit), with nothing of its own to pace it: while the operator's pause holds such a
  // press, the run engine paces its polls to the host clock, or the hold would pass hours of frame time in
  // seconds, every sample recorded. A paced or real-clock press paces itself.
  virtual bool runs_as_fast_as_polled() const { return false; }

  // The operator's abort flag, which a signal handler may set at any time: a press that can wait long inside
  // poll() (a lost link's reconnection window) stops waiting when it is set, and fails. The run engine gives
  // it before its first poll and takes it back (nullptr) when run() ends; the flag outlives that.
  virtual void watch_abort(const std::atomic<bool>* /*requested*/) {}
};

}  // namespace pressrig
