#include "drivers/wire/wire_press.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <thread>

#include "drivers/wire/wire_text.hpp"

namespace pressrig::wire {

namespace {

// How long a poll that finds the stream silent past its timeout still reads for what is already in the link.
constexpr auto stall_drain_wait = std::chrono::milliseconds(50);

// A frame closes a slice with a clock mark at least every 0.1 s of frame time (docs/wire-protocol.md).
// Samples held for a mark that does not come were kept until the stall timeout in host time, however many
// came: a fast sender piled up 877 116 of them (197 MB) in 30 s. Samples stamped ten times the promise past
// the last mark, or this many held (200 s at a 1 kHz servo rate), are a frame that closes no slice. A few
// such samples are let through: one stamped far ahead (a clock jump) is named by the mark that should close
// it.
constexpr double max_frame_time_without_mark = 1.0;
constexpr std::size_t samples_past_the_mark_allowed = 10;
constexpr std::size_t max_samples_without_mark = 200000;

std::string seconds(double value) {
  std::ostringstream text;
  text.precision(6);
  text << value << " s";
  return text.str();
}

std::string quoted_clip(const std::string& line) {
  // Appended, not "\"" + ... + "\"": GCC 12 gives a false -Wrestrict warning on that form at -O2.
  std::string text = "\"";
  text += printable(line.size() > 60 ? line.substr(0, 60) + "..." : line);
  text += '"';
  return text;
}

}  // namespace

WirePress::WirePress(std::unique_ptr<ByteTransport> transport, WireOptions options)
    : transport_(std::move(transport)), options_(options) {
  if (!transport_) throw PressError("WirePress: no transport");
  if (options_.credit_window == 0) throw PressError("WirePress: credit window must be at least 1");
}

WirePress::~WirePress() {
  if (active_ && !failure_) deactivate();
  transport_->close();
}

std::string WirePress::description() const {
  return "wire press " + transport_->endpoint() + " (" + identity_.vendor + " " + identity_.model +
         ", serial " + identity_.serial + ")";
}

std::string WirePress::when() const {
  if (active_) return "at frame time " + seconds(last_frame_time_);
  // The DEACTIVATE is sent once the host no longer takes the stream; a failure it meets is not "before
  // activation", as it had been said.
  if (deactivating_) return "while deactivating, after frame time " + seconds(last_frame_time_);
  return "before activation";
}

std::string WirePress::named(std::string what) const {
  // Transport messages name the endpoint too; say it once.
  const std::string endpoint = transport_->endpoint();
  for (std::size_t at = what.find(endpoint + ": "); at != std::string::npos; at = what.find(endpoint + ": "))
    what.erase(at, endpoint.size() + 2);
  return endpoint + ": " + what;
}

PressStatus WirePress::fail(PressStatusCode code, std::string what) {
  if (!failure_) failure_ = PressStatus{code, named(std::move(what))};
  return *failure_;
}

void WirePress::configure(const frame::SpecimenGeometry& specimen) {
  if (active_) throw PressError("press " + transport_->endpoint() + ": configure() while active");
  auto require = [&](PressStatus status, const char* step) {
    // named(): the status names the endpoint already, and it was said twice
    if (!status.ok()) throw PressError("press " + named(step + (": " + status.message)));
  };
  Command hello;
  hello.verb = Verb::hello;
  Reply reply;
  require(transact(hello, &reply), "HELLO");
  // A frame that speaks another version of the protocol (or does not say which) may mean other things by the
  // same lines: nothing it streams could be trusted.
  if (const std::string version = reply.fields["version"]; version != "1")
    throw PressError("press " + transport_->endpoint() + ": HELLO reply gives version=" +
                     (version.empty() ? std::string("(none)") : printable(version)) +
                     "; this host speaks version 1 of the wire protocol");
  // the clock decides how the host paces the frame (credit or heartbeats): one it does not know is refused
  const std::string clock = reply.fields["clock"];
  if (clock != "virtual" && clock != "real")
    throw PressError("press " + transport_->endpoint() + ": HELLO reply gives clock=" +
                     (clock.empty() ? std::string("(none)") : clock) + ", neither virtual nor real");
  virtual_clock_ = clock == "virtual";
  // Marks are expected at least every 0.1 s of frame time: a frame that says its slices are longer would be
  // failed a second into the run for closing none, as a stream without marks.
  if (const std::string slice = reply.fields["slice"]; !slice.empty()) {
    double seconds = 0.0;
    if (!parse_number(slice, seconds) || !(seconds > 0.0) || seconds > 0.1 * (1.0 + 1e-9))
      throw PressError("press " + transport_->endpoint() + ": HELLO reply gives slice=" + printable(slice) +
                       "; this host needs a clock mark at least every 0.1 s of frame time");
  }
  Command ident;
  ident.verb = Verb::ident;
  require(transact(ident, &reply), "IDENT");
  std::string detail;
  if (!identity_from_fields(reply.fields, identity_, detail))
    throw PressError("press " + transport_->endpoint() + ": " + detail);
  Command geometry;
  geometry.verb = Verb::specimen;
  geometry.specimen = specimen;
  require(transact(geometry), "SPECIMEN");
  configured_ = true;
}

PressStatus WirePress::activate(const std::vector<frame::LimitDetector>& limits) {
  if (failure_) return *failure_;
  if (!configured_) return {PressStatusCode::not_active, "activate() before configure()"};
  Command watchdog;
  watchdog.verb = Verb::watchdog;
  watchdog.watchdog_timeout = options_.frame_watchdog;
  if (auto status = transact(watchdog); !status.ok()) return status;
  for (const frame::LimitDetector& limit : limits) {
    Command staged;
    staged.verb = Verb::limit;
    staged.limit = limit;
    if (auto status = transact(staged); !status.ok()) return status;
  }
  clear_pending();
  ready_samples_.clear();
  ready_events_.clear();
  next_sequence_ = 0;
  last_clock_mark_ = 0.0;
  sequence_after_last_mark_ = 0;
  outstanding_credit_ = 0;
  last_frame_time_ = 0.0;
  deactivating_ = false;
  if (auto status = simple(Verb::activate); !status.ok()) {
    // Unanswered, the ACTIVATE may have been obeyed (its reply lost or late): the frame may be streaming with
    // its limits armed, so the DEACTIVATE that follows a failed activation must be sent, as after a failed
    // QUEUE or START (it was not: the frame was left active).
    if (status.code == PressStatusCode::link_lost && lost_to_silence_) active_ = true;
    return status;
  }
  active_ = true;
  last_stream_line_ = last_mark_heard_ = Clock::now();
  return PressStatus::success();
}

PressStatus WirePress::deactivate() {
  if (!active_) return failure_ ? *failure_ : PressStatus::success();
  active_ = false;
  deactivating_ = true;
  // The frame should know the host is done even after a failure; what is returned is this command's result
  // (the failure itself was reported by the call it failed).
  if (failure_) return command_after_failure(Verb::deactivate);
  Command command;
  command.verb = Verb::deactivate;
  return transact(command);
}

PressStatus WirePress::queue(const frame::Segment& segment) {
  if (failure_) return *failure_;
  if (!active_) return {PressStatusCode::not_active, "queue() while not active"};
  Command command;
  command.verb = Verb::queue;
  command.segment = segment;
  return transact(command);
}

PressStatus WirePress::simple(Verb verb) {
  if (failure_) {
    // A protocol error leaves a link that still carries bytes, and a frame that is not told goes on moving.
    const bool halts = verb == Verb::stop || verb == Verb::estop;
    if (halts && active_ && link_may_carry_commands()) return command_after_failure(verb);
    return *failure_;
  }
  if (!active_ && verb != Verb::activate)
    return {PressStatusCode::not_active, to_string(verb) + " while not active"};
  Command command;
  command.verb = verb;
  return transact(command);
}

PressStatus WirePress::start() {
  return simple(Verb::start);
}
PressStatus WirePress::hold() {
  return simple(Verb::hold);
}
PressStatus WirePress::resume() {
  return simple(Verb::resume);
}
PressStatus WirePress::stop() {
  return simple(Verb::stop);
}
PressStatus WirePress::estop() {
  return simple(Verb::estop);
}

PressStatus WirePress::ping(double& frame_time) {
  if (failure_) return *failure_;
  Command command;
  command.verb = Verb::ping;
  Reply reply;
  if (auto status = transact(command, &reply); !status.ok()) return status;
  if (!parse_number(reply.fields["t"], frame_time))
    return fail(PressStatusCode::protocol_error, "PING reply without t");
  return PressStatus::success();
}

PressStatus WirePress::send(const Command& command) {
  const std::string line = seal(encode(command));
  if (line.size() - 1 > max_line_length)
    return {PressStatusCode::rejected, to_string(command.verb) + " does not fit in one line"};
  const TransportStatus written = transport_->write(line, options_.io_timeout);
  if (!written.ok()) return fail(PressStatusCode::link_lost, "link lost " + when() + ": " + written.message);
  last_sent_ = Clock::now();
  return PressStatus::success();
}

PressStatus WirePress::transact(Command command, Reply* reply) {
  if (failure_) return *failure_;
  command.id = next_id_++;
  if (auto status = send(command); !status.ok()) return status;
  awaited_id_ = command.id;
  reply_.reset();
  const auto deadline = Clock::now() + options_.io_timeout;
  const PressStatus pumped = pump(deadline, [&] { return reply_.has_value(); });
  // Answered: a reply with this id from now on is a second one. Or cut short (a timeout, a fault in the
  // stream): its reply may still come, late, and is dropped.
  if (!reply_) abandoned_id_ = command.id;
  awaited_id_ = 0;
  if (!pumped.ok()) return pumped;
  if (!reply_) {
    lost_to_silence_ = true;
    return fail(PressStatusCode::link_lost, "no reply to " + to_string(command.verb) + " within " +
                                                seconds_text(options_.io_timeout.count()) + " " + when());
  }
  if (!reply_->ok())
    return {PressStatusCode::rejected, to_string(command.verb) + " refused (code " +
                                           std::to_string(static_cast<unsigned>(reply_->error)) +
                                           "): " + reply_->message};
  if (reply) *reply = *reply_;
  return PressStatus::success();
}

// After a protocol error the link still carries bytes, and a frame that is not told to stop (or to
// deactivate) goes on moving. The stream is no longer taken as data: only the reply to this command is looked
// for, so that more lines like the ones that failed the press (garbage, a gap) cannot fail this command too.
// A closed link carries nothing: the command is not sent, and the result says so. A silent one may still
// carry it (a frame whose replies or stream stopped coming can still hear this host, and a frame that is not
// told goes on moving): it is sent, and its reply waited for once.
bool WirePress::link_may_carry_commands() const {
  return failure_->code != PressStatusCode::link_lost || lost_to_silence_;
}

PressStatus WirePress::command_after_failure(Verb verb) {
  const std::string name = to_string(verb);
  if (!link_may_carry_commands())
    return {PressStatusCode::link_lost, named(name + " not sent: the link to the frame is lost")};
  Command command;
  command.verb = verb;
  command.id = next_id_++;
  const TransportStatus written = transport_->write(seal(encode(command)), options_.io_timeout);
  if (!written.ok())
    return {PressStatusCode::link_lost, named(name + " after the failure: link lost: " + written.message)};
  last_sent_ = Clock::now();
  const auto deadline = Clock::now() + options_.io_timeout;
  std::optional<std::string> closed;  // why the link ended, once the lines it brought have been read
  for (;;) {
    std::string line;
    bool overflowed = false;
    while (splitter_.next(line, overflowed)) {
      std::string_view body;
      FrameLine decoded;
      std::string detail;
      if (overflowed || unseal(line, body) != LineStatus::ok ||
          decode_frame_line(body, decoded, detail) != DecodeStatus::ok ||
          decoded.type != FrameLine::Type::reply || !decoded.reply.id_known || decoded.reply.id != command.id)
        continue;
      if (decoded.reply.ok()) return PressStatus::success();
      return {PressStatusCode::rejected, named(name + " after the failure refused (code " +
                                               std::to_string(static_cast<unsigned>(decoded.reply.error)) +
                                               "): " + decoded.reply.message)};
    }
    if (closed) return {PressStatusCode::link_lost, named("no reply to " + name + ": link lost: " + *closed)};
    if (Clock::now() >= deadline)
      return {PressStatusCode::link_lost, named("no reply to " + name + " after the failure within " +
                                                seconds_text(options_.io_timeout.count()))};
    const TransportStatus read = read_until(deadline);
    if (read.code != TransportStatus::Code::timeout && !read.ok()) closed = read.message;
  }
}

TransportStatus WirePress::read_until(Clock::time_point deadline) {
  received_.clear();
  const auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()) +
                    std::chrono::milliseconds(1);
  const TransportStatus read = transport_->read_some(received_, wait);
  if (read.code != TransportStatus::Code::timeout) splitter_.feed(received_);
  return read;
}

template <typename Done>
PressStatus WirePress::pump(Clock::time_point deadline, Done done) {
  for (;;) {
    std::string line;
    bool overflowed = false;
    while (!failure_ && splitter_.next(line, overflowed)) {
      if (overflowed) {
        fail(PressStatusCode::protocol_error,
             "a line from the frame was longer than " + std::to_string(max_line_length) + " bytes " + when());
        break;
      }
      dispatch(line);
    }
    if (failure_) return *failure_;
    if (done()) return PressStatus::success();
    if (Clock::now() >= deadline) return PressStatus::success();
    const TransportStatus read = read_until(deadline);
    if (read.code == TransportStatus::Code::timeout) continue;
    if (!read.ok()) {
      // Keep whatever complete lines came before the end.
      while (!failure_ && splitter_.next(line, overflowed))
        if (!overflowed) dispatch(line);
      return fail(PressStatusCode::link_lost, "link lost " + when() + ": " + read.message);
    }
  }
}

void WirePress::dispatch(const std::string& line) {
  std::string_view body;
  if (const LineStatus status = unseal(line, body); status != LineStatus::ok) {
    fail(PressStatusCode::protocol_error,
         "unreadable line from the frame " + when() + " (" + to_string(status) + "): " + quoted_clip(line));
    return;
  }
  FrameLine decoded;
  std::string detail;
  if (decode_frame_line(body, decoded, detail) != DecodeStatus::ok) {
    fail(PressStatusCode::protocol_error,
         "unparsable line from the frame " + when() + " (" + detail + "): " + quoted_clip(line));
    return;
  }
  on_frame_line(decoded, line);
}

// The frame's free text in `line` (messages, reply fields) is printable already: decoding made it so.
void WirePress::on_frame_line(const FrameLine& line, const std::string& raw) {
  switch (line.type) {
    case FrameLine::Type::reply:
      if (!line.reply.id_known && line.reply.error == ErrorCode::busy) {
        turned_away_ = true;
        fail(PressStatusCode::link_lost, "the frame turned this connection away: " + line.reply.message);
      } else if (!line.reply.id_known) {
        fail(PressStatusCode::protocol_error,
             "the frame could not read a line we sent " + when() + ": " + line.reply.message);
      } else if (line.reply.id >= next_id_) {
        // A reply to nothing we sent would otherwise be dropped in silence: the link is not ours to trust.
        fail(PressStatusCode::protocol_error, "a reply to command " + std::to_string(line.reply.id) + " " +
                                                  when() + ", which this host never sent (the last was " +
                                                  std::to_string(next_id_ - 1) + ")");
      } else if (line.reply.id == awaited_id_ && awaited_id_ != 0 && !reply_) {
        reply_ = line.reply;
      } else if (line.reply.id == abandoned_id_ && abandoned_id_ != 0) {
        abandoned_id_ = 0;  // the late reply to a command this host stopped waiting for
      } else if (line.reply.id == 0 && line.reply.ok()) {
        // No command is sent with id 0 but CREDIT and HB, which are never answered OK: a frame that does so
        // speaks another protocol than this host, and its refusals could not be told from it either.
        fail(PressStatusCode::protocol_error,
             "an unexpected reply R 0 OK " + when() +
                 ": CREDIT and HB (id 0) are answered only when refused, and no other command has id 0");
      } else if (line.reply.id == 0) {
        // CREDIT and HB carry no id and are answered only when refused: the frame will not run on, or no
        // longer hears this host's heartbeat.
        fail(PressStatusCode::protocol_error, "the frame refused a CREDIT or HB " + when() + " (ERR " +
                                                  std::to_string(static_cast<unsigned>(line.reply.error)) +
                                                  " " + line.reply.message + ")");
      } else {
        // Every command gets exactly one reply, and the host waits for it before the next: this is a second
        // one (a late ERR after an OK, say), which the frame would not send if it meant the first.
        fail(PressStatusCode::protocol_error,
             "a second reply to command " + std::to_string(line.reply.id) + " " + when() + " (" +
                 (line.reply.ok() ? std::string("OK")
                                  : "ERR " + std::to_string(static_cast<unsigned>(line.reply.error)) + " " +
                                        line.reply.message) +
                 "): every command gets one");
      }
      return;
    case FrameLine::Type::sample:
      last_stream_line_ = Clock::now();
      if (!active_) return;
      if (line.sample.sequence != next_sequence_) {
        const std::string before =
            next_sequence_ == 0 ? std::string("none") : std::to_string(next_sequence_ - 1);
        fail(PressStatusCode::protocol_error,
             line.sample.sequence > next_sequence_
                 ? "sequence gap " + when() + ": sample " + std::to_string(line.sample.sequence) + " after " +
                       before + " (" + std::to_string(line.sample.sequence - next_sequence_) + " lost)"
                 : "sequence out of order " + when() + ": sample " + std::to_string(line.sample.sequence) +
                       " again or late, after " + before);
        return;
      }
      if (line.sample.time > last_clock_mark_ + max_frame_time_without_mark) ++samples_past_the_mark_;
      if (samples_past_the_mark_ > samples_past_the_mark_allowed ||
          pending_samples_.size() >= max_samples_without_mark) {
        fail(PressStatusCode::protocol_error,
             "no clock mark since the one at frame time " + seconds(last_clock_mark_) + ", though " +
                 std::to_string(pending_samples_.size() + 1) + " samples came after it, up to sample " +
                 std::to_string(line.sample.sequence) + " at frame time " + seconds(line.sample.time) +
                 ": the frame must close each slice with a mark at least every 0.1 s");
        return;
      }
      ++next_sequence_;
      last_frame_time_ = line.sample.time;
      pending_samples_.push_back(line.sample);
      pending_order_ += 's';
      return;
    case FrameLine::Type::event:
      last_stream_line_ = Clock::now();
      if (!active_) return;
      // The engine acts on an event (a segment_done ends a stage, the last one the run) at its time: one
      // that is no time, or earlier than the slices already closed, would be acted on where it does not
      // belong.
      if (const std::string problem = event_problem(line.event); !problem.empty()) {
        fail(PressStatusCode::protocol_error, "event " + frame::to_string(line.event.kind) + " " + when() +
                                                  " " + problem + ": " + quoted_clip(raw));
        return;
      }
      pending_events_.push_back(line.event);
      pending_order_ += 'e';
      return;
    case FrameLine::Type::clock:
      last_stream_line_ = Clock::now();
      if (!active_) return;
      // A resume names the last mark; a mark that is not a time, or runs backwards, would name the wrong
      // slice.
      if (!std::isfinite(line.clock) || line.clock < last_clock_mark_) {
        fail(PressStatusCode::protocol_error,
             "clock mark " + seconds(line.clock) + " " + when() + " after the mark at " +
                 seconds(last_clock_mark_) +
                 ": the frame's clock must be a time that does not run backwards");
        return;
      }
      // The mark says every line up to it has been sent: a sample or event stamped after it breaks that (a
      // clock jump forward), and it is named here rather than the good sample that follows it.
      // Neither it nor what followed it is data: only what came before it is handed over with the failure.
      if (const std::string late = cut_at_stamped_after(line.clock); !late.empty()) {
        fail(PressStatusCode::protocol_error,
             late + " is stamped after the clock mark at " + seconds(line.clock) + " that closes its slice");
        return;
      }
      last_frame_time_ = std::max(last_frame_time_, line.clock);
      last_mark_heard_ = Clock::now();
      if (outstanding_credit_ > 0) --outstanding_credit_;
      last_clock_mark_ = line.clock;
      stall_resumed_without_mark_ = false;
      sequence_after_last_mark_ = next_sequence_;
      ready_samples_.insert(ready_samples_.end(), pending_samples_.begin(), pending_samples_.end());
      // A slice's events may come in any order; the engine takes them in time order (a limit trip at 0.28 s
      // sent before the last stage's end at 0.22 s would otherwise come first).
      sort_pending_events();
      ready_events_.insert(ready_events_.end(), pending_events_.begin(), pending_events_.end());
      clear_pending();
      return;
  }
}

std::string WirePress::cut_at_stamped_after(double mark) {
  // A frame's own round-off is allowed; a time that is not a number is the engine's to refuse, by name.
  const double tolerance = 1e-9 * std::max(1.0, std::abs(mark));
  const auto late = [&](double time) { return std::isfinite(time) && time > mark + tolerance; };
  std::size_t samples = 0, events = 0;
  for (const char kind : pending_order_) {
    std::string named;
    if (kind == 's' && late(pending_samples_[samples].time))
      named = "sample " + std::to_string(pending_samples_[samples].sequence) + " at frame time " +
              seconds(pending_samples_[samples].time);
    else if (kind == 'e' && late(pending_events_[events].time))
      named = "event " + frame::to_string(pending_events_[events].kind) + " at frame time " +
              seconds(pending_events_[events].time);
    if (!named.empty()) {
      pending_samples_.resize(samples);
      pending_events_.resize(events);
      pending_order_.resize(samples + events);
      return named;
    }
    ++(kind == 's' ? samples : events);
  }
  return {};
}

std::string WirePress::event_problem(const frame::FrameEvent& event) const {
  if (!std::isfinite(event.time)) return "is stamped " + seconds(event.time) + ", not a finite frame time";
  // Within its slice a line may come in any order (a segment's first samples before its segment_started,
  // stamped at the tick it began; the slice's events are handed over sorted by time); before the mark that
  // closed the slice before it, it cannot. The same round-off as for a clock mark is allowed. (A
  // limit_tripped naming a detector this host did not stage is the frame's own, an overload or stroke
  // detector: it is handed over, and the engine unloads as for any trip.)
  if (event.time < last_clock_mark_ - 1e-9 * std::max(1.0, std::abs(last_clock_mark_)))
    return "is stamped " + seconds(event.time) + ", before the clock mark at " + seconds(last_clock_mark_) +
           " that closed the slices before it";
  return {};
}

void WirePress::sort_pending_events() {
  std::stable_sort(pending_events_.begin(), pending_events_.end(),
                   [](const frame::FrameEvent& a, const frame::FrameEvent& b) { return a.time < b.time; });
}

void WirePress::clear_pending() {
  samples_past_the_mark_ = 0;
  pending_samples_.clear();
  pending_events_.clear();
  pending_order_.clear();
}

double WirePress::self_supervised_silence() const {
  using Seconds = std::chrono::duration<double>;
  double silence = Seconds(options_.stream_timeout).count();
  if (options_.resume_within.count() > 0 && options_.reconnect)
    silence += Seconds(options_.resume_within).count() + Seconds(options_.io_timeout).count();
  return silence;
}

bool WirePress::try_resume() {
  if (options_.resume_within.count() <= 0 || !options_.reconnect) return false;
  const PressStatus broken = *failure_;
  const auto broken_at = Clock::now();
  const double resume_mark = last_clock_mark_;  // the stream goes on from there
  const auto give_up = broken_at + options_.resume_within;
  const std::string endpoint = transport_->endpoint() + ": ";
  // What the last try met, without the endpoint (the message names it already).
  auto unnamed = [&](std::string what) {
    if (what.starts_with(endpoint)) what.erase(0, endpoint.size());
    return what;
  };
  std::string last_try;
  bool gave_up_early = false;  // the frame said no, or nothing: calling again would not change that
  transport_->close();
  lost_to_silence_ = false;  // whatever comes of the tries, the old link is closed
  // Only an interrupt during the window ends it: one that came before the link broke began the safe ending,
  // whose unload needs the link back.
  const auto requested = [this] { return abort_requested_ != nullptr && abort_requested_->load(); };
  const bool requested_before = requested();
  const auto interrupted = [&] { return !requested_before && requested(); };
  while (Clock::now() < give_up) {
    if (interrupted()) {  // Ctrl-C: the operator will not wait out the window
      last_try = "interrupted by the operator";
      gave_up_early = true;
      break;
    }
    std::unique_ptr<ByteTransport> fresh;
    try {
      fresh = options_.reconnect();
    } catch (const std::exception& error) {
      // A TransportError is the usual "not yet"; anything else (the system out of descriptors or memory) is
      // one more failed try, never an exception out of poll(), which the run engine calls in its loop.
      last_try = unnamed(error.what());
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      continue;
    }
    transport_ = std::move(fresh);
    failure_.reset();
    splitter_ = LineSplitter{};
    // What came after the last clock mark is dropped here and sent again by the frame.
    clear_pending();
    next_sequence_ = sequence_after_last_mark_;
    last_frame_time_ = last_clock_mark_;
    outstanding_credit_ = 0;
    Command hello;
    hello.verb = Verb::hello;
    hello.resume_after = last_clock_mark_;
    Reply reply;
    turned_away_ = false;
    const PressStatus status = transact(hello, &reply);
    if (status.ok() && reply.fields["resumed"] == "1") {
      ++resumes_;
      last_stream_line_ = last_mark_heard_ = Clock::now();
      const double took = std::chrono::duration<double>(Clock::now() - broken_at).count();
      notes_.push_back({resume_mark, "link resumed after " + measured_seconds_text(took) +
                                         " from the clock mark at " + seconds(resume_mark) + ": " +
                                         unnamed(broken.message)});
      return true;
    }
    last_try = unnamed(status.message);
    // The frame may still be serving our broken connection, until it takes it for gone: call again.
    if (turned_away_) {
      transport_->close();
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      continue;
    }
    gave_up_early = true;
    if (status.code == PressStatusCode::rejected && reply_)
      last_try = "the frame answered ERR " + std::to_string(static_cast<unsigned>(reply_->error)) + " " +
                 reply_->message;
    else if (status.ok())
      last_try = "the frame started afresh (its HELLO reply has no resumed=1)";
    break;
  }
  const std::string why = gave_up_early ? ": " + last_try
                                        : " within " + seconds_text(options_.resume_within.count()) +
                                              (last_try.empty() ? "" : " (" + last_try + ")");
  failure_ = PressStatus{broken.code, broken.message + "; could not resume" + why};
  return false;
}

void WirePress::poll(PollResult& out, std::chrono::milliseconds max_wait) {
  auto hand_over = [&](bool everything) {
    if (everything) {
      // On a failure the samples after the last clock mark arrived too: the file keeps them. (Never the line
      // that caused the failure, nor what came after it: the pending lines stop before it.)
      ready_samples_.insert(ready_samples_.end(), pending_samples_.begin(), pending_samples_.end());
      sort_pending_events();
      ready_events_.insert(ready_events_.end(), pending_events_.begin(), pending_events_.end());
      clear_pending();
    }
    out.samples.insert(out.samples.end(), ready_samples_.begin(), ready_samples_.end());
    out.events.insert(out.events.end(), ready_events_.begin(), ready_events_.end());
    out.notes.insert(out.notes.end(), notes_.begin(), notes_.end());
    ready_samples_.clear();
    ready_events_.clear();
    notes_.clear();
  };
  if (failure_) {
    hand_over(true);
    out.status = *failure_;
    return;
  }
  if (!active_) {
    out.status = {PressStatusCode::not_active, "poll() while not active"};
    return;
  }
  if (ready_samples_.empty() && ready_events_.empty()) {
    if (virtual_clock_ && outstanding_credit_ < options_.credit_window) {
      Command credit;
      credit.verb = Verb::credit;
      credit.credit = options_.credit_window - outstanding_credit_;
      if (send(credit).ok()) outstanding_credit_ = options_.credit_window;
    } else if (!virtual_clock_ && Clock::now() - last_sent_ > options_.heartbeat) {
      Command heartbeat;
      heartbeat.verb = Verb::heartbeat;
      send(heartbeat);
    }
    const auto deadline = Clock::now() + max_wait;
    const auto slice_ready = [&] { return !ready_samples_.empty() || !ready_events_.empty(); };
    pump(deadline, slice_ready);
    if (failure_ && failure_->code == PressStatusCode::link_lost && try_resume()) pump(deadline, slice_ready);
  }
  // The stream is judged by its clock marks: samples whose slice no mark closes never reach the engine.
  if (!failure_ && Clock::now() - last_mark_heard_ > options_.stream_timeout) {
    // This host may itself have been paused (a laptop suspended, the process stopped, a VM descheduled) while
    // it waited: the read timed out on waking, and what the frame sent meanwhile (its watchdog event among
    // it) lies unread in the link. Read that before calling the stream stalled, so that the run ends through
    // what the frame said, and its safe ending, rather than as a lost link.
    const auto heard_before = last_mark_heard_;
    pump(Clock::now() + stall_drain_wait, [&] { return last_mark_heard_ != heard_before; });
  }
  if (!failure_ && Clock::now() - last_mark_heard_ > options_.stream_timeout) {
    const auto now = Clock::now();
    const auto since = [&](Clock::time_point then) {
      return seconds(std::chrono::duration<double>(now - then).count());
    };
    // A frame still streaming samples but closing no slice breaks the protocol on a working link, which then
    // still carries the DEACTIVATE (a lost link carries nothing); the samples are handed over with the
    // failure.
    const bool silent = now - last_stream_line_ > options_.stream_timeout;
    lost_to_silence_ = silent;
    fail(silent ? PressStatusCode::link_lost : PressStatusCode::protocol_error,
         silent ? "stream stalled: nothing from the frame for " + since(last_stream_line_) +
                      " after frame time " + seconds(last_frame_time_)
                : "stream stalled: no clock mark for " + since(last_mark_heard_) +
                      " after the mark at frame time " + seconds(last_clock_mark_) +
                      ", though samples still arrive (up to frame time " + seconds(last_frame_time_) +
                      "): the frame must close each slice with a mark");
    // A TCP link whose cable was pulled, or whose peer's host vanished, shows as nothing but this silence: no
    // EOF ever comes. With ?resume it is a lost link like any other, and the driver calls the frame again.
    // (Resumed, the stream goes on at the next poll.) Once only until a clock mark comes: a frame that
    // answers the resume but streams nothing (a hung stream on a working link) was resumed again and again.
    if (silent && !stall_resumed_without_mark_) {
      // set first: a mark the resume itself brings (the frame's replay, read with its reply) clears it
      stall_resumed_without_mark_ = true;
      if (!try_resume()) stall_resumed_without_mark_ = false;
    } else if (silent && failure_) {
      failure_->message += "; the link was resumed once already for a stall and no clock mark came since";
    }
  }
  hand_over(failure_.has_value());
  if (failure_) out.status = *failure_;
}

}  // namespace pressrig::wire
