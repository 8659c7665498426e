// FrameSession: the simulated frame's side of the pressrig wire protocol
// (docs/wire-protocol.md). Bytes from the host go in; reply, sample, event and clock lines come out.
//
// Transport-free and clock-free: the caller (an accept loop, a pty loop, a test) feeds received bytes, calls
// step() whenever it can, passes the host time in seconds on every call, and sends what take_output() gives.
// Standard library only (sim/ never sees Asio).
//
// Clock: with speed 0 the frame's clock is virtual and runs only on the host's credit, one slice (advance of
// `slice` s of frame time) per credit, so commands land at the same frame times as in the in-process SimPress
// whatever the link's latency. With speed > 0 the frame runs paced by the host clock from ACTIVATE on.
//
// Lifecycle: one per served frame, for all its connections: HELLO starts afresh, HELLO resume=T picks up the
// stream after a broken link (detach() tells the session the link broke); before a HELLO, and after a
// detach() until the next one, any other command gets ERR 30 "HELLO first". Threading: one thread calls
// everything. Nothing throws after construction; the constructor throws std::invalid_argument for an
// unknown specimen model or bad parameter.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/frame_types.hpp"
#include "drivers/wire/line_framing.hpp"
#include "drivers/wire/wire_messages.hpp"
#include "sim/frame/frame_parameters.hpp"
#include "sim/wire_server/fault_plan.hpp"

namespace pressrig::sim {

class SimulatedFrame;

struct SessionOptions {
  std::string specimen_model = "granular";
  std::map<std::string, double> specimen_parameters;
  std::uint64_t seed = 1;
  double speed = 0.0;  // frame s per host s; 0 = virtual clock on host credit
  double slice = 0.1;  // s of frame time per credit (same as SimPressOptions::slice)
  FrameParameters frame;
  FaultPlan faults;
};

class FrameSession {
 public:
  explicit FrameSession(SessionOptions options);
  ~FrameSession();

  void receive(std::string_view bytes, double host_now);
  // Advances the frame by at most one slice if the clock allows; checks the host watchdog.
  void step(double host_now);

  // The lines due by host_now, concatenated, ready to write.
  std::string take_output(double host_now);
  bool has_output() const { return !output_.empty(); }
  bool wants_close() const { return close_requested_; }
  bool streaming() const;  // active and not stalled: step() may produce output
  double watchdog_timeout() const { return watchdog_timeout_; }  // host s the host asked for, 0 = off

  // The host's link broke: what was on its way is lost, the frame keeps its state so a host can come back
  // with `HELLO resume=T` and get the stream again from the slice after clock mark T. A virtual clock drops
  // the credit the host had granted (it stands still until a host grants more); nothing of the stream goes
  // out again before a HELLO, and every command but HELLO is refused until then (as before the first HELLO).
  void detach();

 private:
  struct OutputLine {
    double due;
    std::string bytes;
  };

  void handle_line(const std::string& line, double host_now);
  wire::Reply execute(const wire::Command& command, double host_now);
  wire::Reply frame_command(wire::Verb verb, const wire::Command& command);
  wire::Reply reset_to_hello(const wire::Command& command);
  void advance_to(double until);
  void inject_time_faults(std::vector<frame::FrameEvent>& events);
  void send_stream(std::string body, bool is_sample, double time);  // time: the line's frame time
  void send_reply(const wire::Reply& reply, double host_now);
  void build_frame(const frame::SpecimenGeometry& geometry);
  wire::Reply resume_after(const wire::Command& command);

  SessionOptions options_;
  std::unique_ptr<SimulatedFrame> frame_;
  wire::LineSplitter splitter_;
  std::deque<OutputLine> output_;
  std::vector<frame::LimitDetector> staged_limits_;

  bool active_ = false;
  double activated_at_ = 0.0;      // host s
  std::uint64_t credit_ = 0;       // slices the host allows (virtual clock)
  double watchdog_timeout_ = 0.0;  // host s, 0 = off
  double last_heard_ = 0.0;        // host s
  bool watchdog_tripped_ = false;
  double now_ = 0.0;  // host s of the current call

  // The stream of the last slices, sealed and undamaged, for a host that resumes: each slice ends with its
  // clock mark; `open_slice_` holds what was sent since the last one.
  struct SentSlice {
    double clock;
    std::string lines;
  };
  std::deque<SentSlice> sent_slices_;  // the last minute of frame time (see kept_frame_time)
  std::size_t sent_bytes_ = 0;         // of their lines
  std::string open_slice_;
  bool slices_trimmed_ = false;

  // Set from the start and when a host's link broke, until the next host's HELLO: every command but HELLO is
  // refused (ERR 30, "HELLO first"), and the stream goes on into the slices kept for a resume, but not to
  // whoever calls next before saying who it is (its replies do reach it).
  bool awaiting_hello_ = true;
  bool reply_already_sent_ = false;
  bool stalled_ = false;
  bool close_requested_ = false;
  bool dropped_ = false;
  bool corrupted_ = false, truncated_ = false, gapped_ = false, tripped_ = false, broken_ = false;
};

}  // namespace pressrig::sim
