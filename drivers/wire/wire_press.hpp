// WirePress: the Press interface (drivers/press.hpp) over the pressrig wire protocol, on any ByteTransport.
//
// configure() says HELLO, identifies the frame (IDENT) and sends the specimen; activate() sets the frame's
// host watchdog, stages the limit detectors and activates. Commands wait for their reply (at most
// io_timeout). poll() hands over the samples and events up to the frame's latest clock mark, so the engine
// sees whole frame-time slices whatever the link's timing; on a virtual-clock frame it first grants credit
// for the next slice, which keeps host and frame in lock-step (same samples as the in-process SimPress).
//
// Faults: a closed link, a stream with no clock mark for stream_timeout (silent, or samples whose slice is
// never closed), a sequence gap or an unparsable line put the press in the failed state for good (a link that
// breaks during poll() is first reconnected and the stream resumed, when WireOptions::resume_within allows);
// the samples that arrived before it are still handed over, then every call returns the failure (message says
// what and at which frame time). After a protocol error the link still carries bytes: stop(), estop() and
// deactivate() still send their command, and return its own result.
//
// Threading: as Press: one thread calls everything. configure() throws PressError naming the endpoint.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "drivers/press.hpp"
#include "drivers/wire/byte_transport.hpp"
#include "drivers/wire/line_framing.hpp"
#include "drivers/wire/wire_messages.hpp"

namespace pressrig::wire {

struct WireOptions {
  std::chrono::milliseconds io_timeout{2000};      // wait for a reply or a write
  std::chrono::milliseconds stream_timeout{5000};  // active stream silent this long = link lost (host time)
  double frame_watchdog = 2.0;               // s: the frame holds when the host is silent this long (0 = off)
  std::chrono::milliseconds heartbeat{500};  // real-clock frames: send HB when idle this long
  std::uint32_t credit_window = 1;           // virtual clock: slices granted ahead (1 = lock-step)
  // Reconnect-and-resume: when the link breaks while the engine polls, open a new link with `reconnect` for
  // at most `resume_within` and ask the frame (HELLO resume=T) for the stream after the last clock mark; any
  // answer but "resumed" or "busy" (no reply too) ends the tries at once, the failure quoting it. 0 = a
  // broken link fails the press at once.
  std::chrono::milliseconds resume_within{0};
  std::function<std::unique_ptr<ByteTransport>()> reconnect;
};

class WirePress : public Press {
 public:
  WirePress(std::unique_ptr<ByteTransport> transport, WireOptions options = {});
  ~WirePress() override;

  void configure(const frame::SpecimenGeometry& specimen) override;
  const frame::FrameIdentity& identity() const override { return identity_; }
  std::string description() const override;

  PressStatus activate(const std::vector<frame::LimitDetector>& limits) override;
  PressStatus deactivate() override;
  PressStatus queue(const frame::Segment& segment) override;
  PressStatus start() override;
  PressStatus hold() override;
  PressStatus resume() override;
  PressStatus stop() override;
  PressStatus estop() override;
  void poll(PollResult& out, std::chrono::milliseconds max_wait) override;
  // stream_timeout, and a resumption's window and handshake when resume_within allows one.
  double self_supervised_silence() const override;
  // A resumption under way gives up when the flag is set during it ("interrupted by the operator"); one set
  // before the link broke (the safe ending under way) does not stop it.
  void watch_abort(const std::atomic<bool>* requested) override { abort_requested_ = requested; }

  // PING round trip (for benches and health checks); returns the frame's clock in `frame_time`.
  PressStatus ping(double& frame_time);
  bool virtual_clock() const { return virtual_clock_; }
  bool runs_as_fast_as_polled() const override { return virtual_clock_; }  // one credit per poll
  // How often a broken link was reconnected and the stream resumed.
  std::uint32_t resumes() const { return resumes_; }

 private:
  using Clock = std::chrono::steady_clock;

  PressStatus simple(Verb verb);
  PressStatus transact(Command command, Reply* reply = nullptr);
  PressStatus send(const Command& command);
  // Reads and dispatches lines until `done()` or the deadline; returns not ok only on a link failure.
  template <typename Done>
  PressStatus pump(Clock::time_point deadline, Done done);
  void dispatch(const std::string& line);
  void on_frame_line(const FrameLine& line,
                     const std::string& raw);  // raw: the line as it came, for messages
  // Why an event of the active stream cannot be acted on (its time, its detector), or "".
  std::string event_problem(const frame::FrameEvent& event) const;
  PressStatus fail(PressStatusCode code, std::string what);
  // `what` prefixed with the endpoint, once (transport messages name it too).
  std::string named(std::string what) const;
  // Sends `verb` after the press failed, and waits for its reply only (see the definition).
  PressStatus command_after_failure(Verb verb);
  // After a failure: whether a command could still reach the frame (see lost_to_silence_).
  bool link_may_carry_commands() const;
  // Reads what the link brings before `deadline` into the line splitter; the transport's status (timeout when
  // nothing came).
  TransportStatus read_until(Clock::time_point deadline);
  bool try_resume();
  std::string when() const;

  std::unique_ptr<ByteTransport> transport_;
  WireOptions options_;
  frame::FrameIdentity identity_;
  bool configured_ = false;
  bool active_ = false;
  bool virtual_clock_ = false;
  std::optional<PressStatus> failure_;  // sticky
  // The link_lost failure is silence (no reply, no stream) on a transport that is still open, not an EOF or a
  // transport error: the frame may still hear this host, so DEACTIVATE, STOP and ESTOP are worth sending.
  bool lost_to_silence_ = false;

  std::uint32_t next_id_ = 1;
  std::uint32_t awaited_id_ = 0;
  std::uint32_t abandoned_id_ = 0;  // the last command whose reply this host stopped waiting for
  bool turned_away_ = false;  // the frame answered `R ? ERR 32`: it serves another host
  std::optional<Reply> reply_;

  std::string received_;
  LineSplitter splitter_;
  std::vector<frame::Sample> pending_samples_, ready_samples_;
  std::vector<frame::FrameEvent> pending_events_, ready_events_;
  // The order the pending samples and events came in ('s' or 'e' each), so that a failure hands over only
  // what came before the line that caused it.
  std::string pending_order_;
  std::size_t samples_past_the_mark_ = 0;  // pending samples stamped far past the last clock mark
  bool deactivating_ = false;              // deactivate() was called: for the messages' "when"
  std::uint32_t outstanding_credit_ = 0;
  std::uint64_t next_sequence_ = 0;
  double last_frame_time_ = 0.0;
  double last_clock_mark_ = 0.0;                // the last clock mark handed towards the engine
  bool stall_resumed_without_mark_ = false;     // a stall was resumed, and no clock mark has come since
  std::uint64_t sequence_after_last_mark_ = 0;  // the sample sequence expected after it
  std::uint32_t resumes_ = 0;
  // The first pending sample or event (in arrival order) stamped after `mark`, named with its time, or "";
  // it and whatever came after it are dropped from the pending lines.
  std::string cut_at_stamped_after(double mark);
  void clear_pending();
  void sort_pending_events();  // by frame time, stably: a slice's events may come in any order
  const std::atomic<bool>* abort_requested_ = nullptr;
  std::vector<PressNote> notes_;  // for the next poll's result: the resumptions
  Clock::time_point last_stream_line_{};
  Clock::time_point last_mark_heard_{};  // host time of the last clock mark (or of activation, or a resume)
  Clock::time_point last_sent_{};
};

}  // namespace pressrig::wire
