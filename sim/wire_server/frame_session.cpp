#include "sim/wire_server/frame_session.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "drivers/wire/wire_text.hpp"
#include "sim/frame/simulated_frame.hpp"
#include "sim/specimen/specimen_factory.hpp"

namespace pressrig::sim {

using wire::Command;
using wire::ErrorCode;
using wire::Reply;
using wire::Verb;

namespace {

// The paper's cup, for a frame that is asked to identify itself before it was told the specimen.
constexpr frame::SpecimenGeometry default_geometry{0.0762, 2.027e-3, 355e-6};
constexpr std::size_t max_staged_limits = 64;
constexpr std::uint64_t max_credit = 1'000'000;
// What a resuming host can get back: the stream of the last minute of frame time, whatever the slices' length
// (0.1 s on a virtual clock, down to 10 ms when paced: a count of slices would keep 0.64 s of those), and at
// most 16 MiB of lines (a minute at 1 kHz is about 5 MiB), so memory stays bounded.
constexpr double kept_frame_time = 60.0;  // s
constexpr std::size_t kept_bytes = 16u << 20;

Reply error(const Command& command, ErrorCode code, std::string message) {
  Reply reply;
  reply.id = command.id;
  reply.error = code;
  reply.message = std::move(message);
  return reply;
}

Reply ok(const Command& command) {
  Reply reply;
  reply.id = command.id;
  return reply;
}

// The sizes a load frame holds, from a micro-pillar under a nanoindenter (1 um) to a structural column in
// the largest frames (10 m): SPECIMEN values outside them describe no specimen but a line gone wrong (a unit
// mixed up, a field filled in with junk), and the model would run on them.
struct SizeRange {
  const char* field;
  double low, high;
  const char* text;   // the range, as the refusal states it
  bool zero_is_none;  // 0 allowed: the grain of a specimen that is not granular
};
constexpr SizeRange height_range{"height", 1e-6, 10.0, "1e-6 to 10 m", false};
constexpr SizeRange area_range{"area", 1e-12, 100.0, "1e-12 to 100 m^2 (a side of 1e-6 to 10 m)", false};
constexpr SizeRange grain_range{"grain", 1e-6, 10.0, "0 (not granular) or 1e-6 to 10 m", true};

// Why a SPECIMEN field is no size of a specimen, or "" when it is one.
std::string size_problem(const SizeRange& range, double value) {
  const std::string given = "SPECIMEN " + std::string(range.field) + "=" + wire::format_number(value);
  if (!std::isfinite(value)) return given + " is not a finite number (" + range.text + ")";
  if (range.zero_is_none && value == 0.0) return {};
  if (!(value > 0.0))
    return given + (range.zero_is_none ? " is negative (" : " must be > 0 (") + range.text + ")";
  if (value < range.low || value > range.high)
    return given + " is outside " + range.text + ", the sizes a load frame holds";
  return {};
}

std::string specimen_problem(const frame::SpecimenGeometry& specimen) {
  for (const std::string& problem :
       {size_problem(height_range, specimen.height), size_problem(area_range, specimen.area),
        size_problem(grain_range, specimen.grain_diameter)})
    if (!problem.empty()) return problem;
  return {};
}

}  // namespace

FrameSession::FrameSession(SessionOptions options) : options_(std::move(options)) {
  if (!(options_.speed >= 0.0) || !(options_.slice > 0.0))
    throw std::invalid_argument("FrameSession: speed must be >= 0 and slice > 0");
  build_frame(default_geometry);
}

FrameSession::~FrameSession() = default;

void FrameSession::build_frame(const frame::SpecimenGeometry& geometry) {
  auto specimen = make_specimen(options_.specimen_model, geometry, options_.specimen_parameters);
  frame_ = std::make_unique<SimulatedFrame>(options_.frame, std::move(specimen), options_.seed);
}

bool FrameSession::streaming() const {
  return active_ && !stalled_ && !close_requested_;
}

void FrameSession::receive(std::string_view bytes, double host_now) {
  now_ = host_now;
  splitter_.feed(bytes);
  std::string line;
  bool overflowed = false;
  while (splitter_.next(line, overflowed)) {
    if (overflowed) {
      Reply reply;
      reply.id_known = false;
      reply.error = ErrorCode::line_too_long;
      reply.message = "line longer than " + std::to_string(wire::max_line_length) + " bytes discarded";
      send_reply(reply, host_now);
      continue;
    }
    handle_line(line, host_now);
  }
}

void FrameSession::handle_line(const std::string& line, double host_now) {
  std::string_view body;
  if (const wire::LineStatus status = wire::unseal(line, body); status != wire::LineStatus::ok) {
    // A line that fails its check is never acted on: a corrupted command must not move the crosshead.
    Reply reply;
    reply.id_known = false;
    reply.error = ErrorCode::malformed_line;
    reply.message = wire::to_string(status) + ": line discarded";
    send_reply(reply, host_now);
    return;
  }
  Command command;
  std::string detail;
  const wire::DecodeStatus decoded = wire::decode_command(body, command, detail);
  if (decoded != wire::DecodeStatus::ok) {
    Reply reply =
        error(command,
              decoded == wire::DecodeStatus::unknown_verb ? ErrorCode::unknown_verb : ErrorCode::bad_argument,
              detail);
    std::uint32_t id = 0;
    reply.id_known = wire::parse_u32(body.substr(0, body.find(' ')), id);
    reply.id = id;
    send_reply(reply, host_now);
    return;
  }
  const Reply reply = execute(command, host_now);
  if (reply_already_sent_)
    reply_already_sent_ = false;
  else if (wire::verb_expects_reply(command.verb) || !reply.ok())
    send_reply(reply, host_now);
}

void FrameSession::detach() {
  splitter_ = wire::LineSplitter{};
  output_.clear();
  close_requested_ = false;
  // A virtual-clock frame is held by construction only while nobody grants credit: credit banked by a host
  // that is gone would run it on, unsupervised, for as long as it lasts (10^6 slices: a day of frame time).
  if (options_.speed == 0.0) credit_ = 0;
  awaiting_hello_ = true;
}

Reply FrameSession::resume_after(const Command& command) {
  const double mark = command.resume_after;
  if (!active_) return error(command, ErrorCode::wrong_state, "nothing to resume: the frame is not active");
  std::size_t first = 0;  // first slice to send again
  if (mark == 0.0 && !slices_trimmed_) {
    first = 0;
  } else {
    const auto found = std::find_if(sent_slices_.begin(), sent_slices_.end(),
                                    [&](const SentSlice& slice) { return slice.clock == mark; });
    if (found == sent_slices_.end())
      return error(
          command, ErrorCode::wrong_state,
          "cannot resume after clock mark " + wire::format_number(mark) + ": not among the last slices");
    first = static_cast<std::size_t>(found - sent_slices_.begin()) + 1;
  }
  Reply reply = ok(command);
  reply.fields = {{"version", std::to_string(wire::protocol_version)},
                  {"clock", options_.speed == 0.0 ? "virtual" : "real"},
                  {"slice", wire::format_number(options_.slice)},
                  {"resumed", "1"}};
  send_reply(reply, now_);
  awaiting_hello_ = false;
  for (std::size_t i = first; i < sent_slices_.size(); ++i) output_.push_back({now_, sent_slices_[i].lines});
  if (!open_slice_.empty()) output_.push_back({now_, open_slice_});
  reply_already_sent_ = true;  // it had to go ahead of the stream it announces
  return reply;
}

Reply FrameSession::reset_to_hello(const Command& command) {
  if (command.version != static_cast<std::uint32_t>(wire::protocol_version))
    return error(command, ErrorCode::unsupported_version,
                 "this frame speaks version " + std::to_string(wire::protocol_version));
  if (!std::isnan(command.resume_after)) return resume_after(command);
  if (active_) frame_->deactivate();
  active_ = false;
  awaiting_hello_ = false;
  credit_ = 0;
  watchdog_timeout_ = 0.0;
  staged_limits_.clear();
  Reply reply = ok(command);
  reply.fields = {{"version", std::to_string(wire::protocol_version)},
                  {"clock", options_.speed == 0.0 ? "virtual" : "real"},
                  {"slice", wire::format_number(options_.slice)}};
  return reply;
}

Reply FrameSession::execute(const Command& command, double host_now) {
  // Until a host has said who it is, nothing moves the frame: a host that skipped the handshake, or a caller
  // while the served host's link is broken, would otherwise command a frame another host set up. An e-stop is
  // obeyed from anyone: it moves nothing, and no protocol rule may stand between it and the drive power.
  if (awaiting_hello_ && command.verb != Verb::hello && command.verb != Verb::estop)
    return error(command, ErrorCode::wrong_state,
                 "HELLO first: " + to_string(command.verb) + " before HELLO");
  // The watchdog watches the host: a command it sent, read whole. A caller before its HELLO (sending HB to a
  // frame whose host is gone) kept a real-clock frame from ever holding, and so did lines failing their
  // checksum.
  if (!awaiting_hello_ || command.verb == Verb::hello) {
    last_heard_ = host_now;
    watchdog_tripped_ = false;
  }
  switch (command.verb) {
    case Verb::hello: return reset_to_hello(command);
    case Verb::ident: {
      Reply reply = ok(command);
      reply.fields = wire::identity_fields(frame_->identity());
      return reply;
    }
    case Verb::specimen:
      if (active_) return error(command, ErrorCode::wrong_state, "SPECIMEN while active: DEACTIVATE first");
      if (const std::string problem = specimen_problem(command.specimen); !problem.empty())
        return error(command, ErrorCode::rejected, problem);
      try {
        build_frame(command.specimen);
      } catch (const std::invalid_argument& why) {
        return error(command, ErrorCode::rejected, why.what());
      }
      return ok(command);
    case Verb::watchdog:
      if (!std::isfinite(command.watchdog_timeout) || command.watchdog_timeout < 0.0)
        return error(command, ErrorCode::bad_argument, "watchdog timeout must be finite and >= 0");
      watchdog_timeout_ = command.watchdog_timeout;
      return ok(command);
    case Verb::limit:
      if (active_)
        return error(command, ErrorCode::wrong_state, "LIMIT while active: limits are armed by ACTIVATE");
      // Bounds that are no interval would pass here and fail every ACTIVATE after (ERR 31), far from the
      // line that was wrong.
      if (!(command.limit.lower <= command.limit.upper))
        return error(command, ErrorCode::bad_argument,
                     "limit " + std::to_string(command.limit.id) +
                         ": lower=" + wire::format_number(command.limit.lower) + " upper=" +
                         wire::format_number(command.limit.upper) + " are not an interval (lower <= upper)");
      if (staged_limits_.size() >= max_staged_limits)
        return error(command, ErrorCode::rejected, "at most 64 limit detectors");
      staged_limits_.push_back(command.limit);
      return ok(command);
    case Verb::activate: {
      if (active_) return error(command, ErrorCode::wrong_state, "already active");
      if (const FrameStatus status = frame_->activate(staged_limits_); !status)
        return error(command, ErrorCode::rejected, status.reason);
      active_ = true;
      activated_at_ = host_now;
      credit_ = 0;
      sent_slices_.clear();
      sent_bytes_ = 0;
      open_slice_.clear();
      slices_trimmed_ = false;
      return ok(command);
    }
    case Verb::deactivate:
      if (active_) frame_->deactivate();
      active_ = false;
      staged_limits_.clear();
      watchdog_timeout_ = 0.0;
      return ok(command);
    case Verb::ping: {
      Reply reply = ok(command);
      reply.fields = {{"t", wire::format_number(frame_->time())}};
      return reply;
    }
    case Verb::credit:
      if (active_) credit_ = std::min(max_credit, credit_ + command.credit);
      return ok(command);
    case Verb::heartbeat: return ok(command);
    default: return frame_command(command.verb, command);
  }
}

Reply FrameSession::frame_command(Verb verb, const Command& command) {
  // An inactive frame's drive is off already, so an e-stop has nothing to cut: it is answered OK, as one is
  // at any other time (until 2026-12-25 it was refused, ERR 30 "ESTOP before ACTIVATE").
  if (!active_ && verb == Verb::estop) return ok(command);
  if (!active_) return error(command, ErrorCode::wrong_state, to_string(verb) + " before ACTIVATE");
  if (frame_->state() == FrameState::estopped && verb != Verb::reset && verb != Verb::estop)
    return error(command, ErrorCode::estopped, "the frame is e-stopped: RESET first");
  FrameStatus status;
  switch (verb) {
    case Verb::queue: status = frame_->queue(command.segment); break;
    case Verb::start: status = frame_->start(); break;
    case Verb::hold: status = frame_->hold(); break;
    case Verb::resume: status = frame_->resume(); break;
    case Verb::stop: status = frame_->stop(); break;
    case Verb::estop: status = frame_->estop(); break;
    case Verb::reset: status = frame_->reset_estop(); break;
    default: return error(command, ErrorCode::internal, "unhandled command " + to_string(verb));
  }
  return status ? ok(command) : error(command, ErrorCode::rejected, status.reason);
}

void FrameSession::step(double host_now) {
  now_ = host_now;
  if (!streaming()) return;
  if (watchdog_timeout_ > 0.0 && !watchdog_tripped_ && host_now - last_heard_ > watchdog_timeout_) {
    // The host went quiet: hold where we are (resumable) and say so.
    watchdog_tripped_ = true;
    frame_->hold();
    frame::FrameEvent event;
    event.kind = frame::FrameEventKind::watchdog;
    event.time = frame_->time();
    event.tag = frame_->current().tag;
    event.message = "no line from the host for " + wire::measured_seconds_text(host_now - last_heard_) +
                    " (timeout " + wire::format_number(watchdog_timeout_) + " s): holding";
    send_stream(wire::encode(event), false, event.time);
  }
  double until = frame_->time() + options_.slice;
  if (options_.speed == 0.0) {
    if (credit_ == 0) return;
    --credit_;
  } else {
    const double allowed = (host_now - activated_at_) * options_.speed;
    // Paced: advance in pieces of at least 10 ms of frame time, so the stream is not one clock mark per
    // sample.
    if (allowed < until && allowed - frame_->time() < std::min(0.01, options_.slice)) return;
    until = std::min(until, allowed);
  }
  advance_to(until);
}

void FrameSession::advance_to(double until) {
  std::vector<frame::Sample> samples;
  std::vector<frame::FrameEvent> events;
  frame_->advance(until, samples, events);
  inject_time_faults(events);
  // Merged in frame-time order, an event before the samples of its time (as the engine dispatches them).
  std::size_t s = 0, e = 0;
  while (s < samples.size() || e < events.size()) {
    const bool event_next = e < events.size() && (s >= samples.size() || events[e].time <= samples[s].time);
    if (event_next) {
      send_stream(wire::encode(events[e]), false, events[e].time);
      ++e;
    } else {
      send_stream(wire::encode(samples[s]), true, samples[s].time);
      ++s;
    }
  }
  const double time = frame_->time();
  if (time >= options_.faults.stall_at) stalled_ = true;
  if (!stalled_) {
    send_stream(wire::encode_clock(time), false, time);
    sent_bytes_ += open_slice_.size();
    sent_slices_.push_back({time, std::move(open_slice_)});
    open_slice_.clear();
    // The slice of a mark still in the span is kept: a resume after that mark needs it to be found.
    while (sent_slices_.size() > 1 &&
           (sent_slices_.front().clock < time - kept_frame_time || sent_bytes_ > kept_bytes)) {
      sent_bytes_ -= sent_slices_.front().lines.size();
      sent_slices_.pop_front();
      slices_trimmed_ = true;
    }
  }
  if (time >= options_.faults.drop_at && !dropped_) {
    dropped_ = true;  // the slice was sent (and kept for a resume), but never reaches the host
    close_requested_ = true;
  }
}

void FrameSession::inject_time_faults(std::vector<frame::FrameEvent>& events) {
  const FaultPlan& faults = options_.faults;
  const double time = frame_->time();
  auto injected = [&](frame::FrameEventKind kind, std::string message, std::uint32_t limit_id = 0) {
    frame_->stop();
    frame::FrameEvent event;
    event.kind = kind;
    event.limit_id = limit_id;
    event.time = time;
    event.tag = frame_->current().tag;
    event.value = frame_->current().load;
    event.message = std::move(message);
    events.push_back(event);
  };
  if (!tripped_ && time >= faults.trip_limit_at) {
    tripped_ = true;
    // The first detector the host staged, or 0 (as a frame's own overload detector would) when there is
    // none.
    const std::uint32_t id = staged_limits_.empty() ? 0 : staged_limits_.front().id;
    injected(frame::FrameEventKind::limit_tripped, "injected fault: limit " + std::to_string(id) + " tripped",
             id);
  }
  if (!broken_ && time >= faults.break_at) {
    broken_ = true;
    injected(frame::FrameEventKind::specimen_break, "injected fault: specimen broke");
  }
}

// The faults fall on the first line stamped at or after their time (a stall: after), not on the slice that
// holds it.
void FrameSession::send_stream(std::string body, bool is_sample, double time) {
  if (stalled_ || close_requested_) return;
  const FaultPlan& faults = options_.faults;
  if (time > faults.stall_at) {
    stalled_ = true;
    return;
  }
  std::string line = wire::seal(body);
  open_slice_ += line;
  if (is_sample) {
    if (!gapped_ && time >= faults.gap_at) {
      gapped_ = true;
      return;
    }
    if (!corrupted_ && time >= faults.corrupt_at) {
      corrupted_ = true;
      line[2] = line[2] == '9' ? '8' : '9';  // inside the sequence number; the CRC no longer matches
    } else if (!truncated_ && time >= faults.truncate_at) {
      truncated_ = true;
      line = line.substr(0, line.size() / 2) + "\n";
    }
  }
  if (!awaiting_hello_) output_.push_back({now_, std::move(line)});
}

void FrameSession::send_reply(const Reply& reply, double host_now) {
  output_.push_back({host_now + options_.faults.reply_delay, wire::seal(wire::encode(reply))});
}

std::string FrameSession::take_output(double host_now) {
  std::string bytes;
  while (!output_.empty() && output_.front().due <= host_now) {
    bytes += output_.front().bytes;
    output_.pop_front();
  }
  return bytes;
}

}  // namespace pressrig::sim
