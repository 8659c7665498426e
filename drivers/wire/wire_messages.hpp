// The messages of the pressrig wire protocol (docs/wire-protocol.md) as values, and their line bodies.
//
// Host -> frame: a Command, `<id> VERB [key=value ...]`. Frame -> host: a FrameLine, one of
//   R <id|?> OK [key=value ...]        reply to command <id>
//   R <id|?> ERR <code> <text>         refusal or error (`?` when the command's id could not be read)
//   S <seq> <t> <pos> <load> <strain> <setpoint> <mode> <tag>    one sample
//   E <kind> <t> <tag> <end> <limit> <value> <text>              one asynchronous event
//   C <t>                              clock mark: everything up to frame time t has been sent
//
// Encoders return bodies without framing (pass them to seal()); decoders take bodies from unseal(). Standard
// library only; decoders never throw and name what they could not read in `detail`.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <string_view>

#include "drivers/frame_types.hpp"
#include "drivers/wire/line_framing.hpp"

namespace pressrig::wire {

enum class Verb : std::uint8_t {
  hello,       // HELLO version=1 [resume=T]    -> OK version=1 clock=virtual|real [resumed=1]
  ident,       // IDENT                         -> OK vendor=.. model=.. ... (FrameIdentity)
  specimen,    // SPECIMEN height= area= grain=  (configure; frame inactive)
  watchdog,    // WATCHDOG timeout=S            (0 = off)
  limit,       // LIMIT id= channel= lower= upper= action=   (staged for the next ACTIVATE)
  activate,    // ACTIVATE                      zero the clock, arm staged limits, start the stream
  deactivate,  // DEACTIVATE
  queue,       // QUEUE kind= mode= ...         one segment
  start,
  hold,
  resume,
  stop,
  estop,
  reset,      // RESET                         clear an e-stop
  ping,       // PING                          -> OK t=<frame time>
  credit,     // CREDIT n=N                    virtual clock: run N more slices (no reply)
  heartbeat,  // HB                            feeds the host watchdog (no reply)
};

std::string to_string(Verb verb);
bool verb_expects_reply(Verb verb);

struct Command {
  std::uint32_t id = 0;
  Verb verb = Verb::ping;
  std::uint32_t version = protocol_version;
  frame::SpecimenGeometry specimen;
  double watchdog_timeout = 0.0;  // s
  frame::LimitDetector limit;
  frame::Segment segment;
  std::uint32_t credit = 0;
  double resume_after =
      frame::no_value;  // HELLO: the last clock mark the host received before its link broke
};

// Error codes of `R <id> ERR <code> <text>`.
enum class ErrorCode : std::uint16_t {
  none = 0,
  malformed_line = 10,  // framing: bad byte, bad or missing checksum
  line_too_long = 11,
  unknown_verb = 20,
  bad_argument = 21,  // missing, unknown or unreadable field
  unsupported_version = 22,
  wrong_state = 30,  // e.g. QUEUE before ACTIVATE
  rejected = 31,     // the frame refused the command (out of range, unsupported)
  busy = 32,         // sent as `R ?` on a connection the frame will not serve: it serves another host
  estopped = 40,     // e-stopped: RESET first
  internal = 50,
};

struct Reply {
  bool id_known = true;
  std::uint32_t id = 0;
  ErrorCode error = ErrorCode::none;
  std::string message;                        // ERR only
  std::map<std::string, std::string> fields;  // OK only, values unescaped

  bool ok() const { return error == ErrorCode::none; }
};

struct FrameLine {
  enum class Type : std::uint8_t { reply, sample, event, clock };
  Type type = Type::reply;
  Reply reply;
  frame::Sample sample;
  frame::FrameEvent event;
  double clock = 0.0;
};

enum class DecodeStatus : std::uint8_t { ok, empty, unknown_type, unknown_verb, bad_field, missing_field };
std::string to_string(DecodeStatus status);

std::string encode(const Command& command);
std::string encode(const Reply& reply);
std::string encode(const frame::Sample& sample);
std::string encode(const frame::FrameEvent& event);
std::string encode_clock(double time);

DecodeStatus decode_command(std::string_view body, Command& command, std::string& detail);
DecodeStatus decode_frame_line(std::string_view body, FrameLine& line, std::string& detail);

// FrameIdentity <-> the fields of the IDENT reply.
std::map<std::string, std::string> identity_fields(const frame::FrameIdentity& identity);
bool identity_from_fields(const std::map<std::string, std::string>& fields, frame::FrameIdentity& identity,
                          std::string& detail);

}  // namespace pressrig::wire
