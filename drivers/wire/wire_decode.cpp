// Decoders: line bodies -> values. Strict: every field is checked in full (number syntax and range, known
// names, no unknown or repeated keys), so a corrupted line that slipped past the checksum is still refused.
#include <array>
#include <cmath>
#include <string>
#include <utility>

#include "drivers/wire/field_map.hpp"
#include "drivers/wire/wire_messages.hpp"
#include "drivers/wire/wire_names.hpp"
#include "drivers/wire/wire_text.hpp"

namespace pressrig::wire {

namespace {

constexpr std::array<std::pair<Verb, std::string_view>, 17> verb_names{{{Verb::hello, "HELLO"},
                                                                        {Verb::ident, "IDENT"},
                                                                        {Verb::specimen, "SPECIMEN"},
                                                                        {Verb::watchdog, "WATCHDOG"},
                                                                        {Verb::limit, "LIMIT"},
                                                                        {Verb::activate, "ACTIVATE"},
                                                                        {Verb::deactivate, "DEACTIVATE"},
                                                                        {Verb::queue, "QUEUE"},
                                                                        {Verb::start, "START"},
                                                                        {Verb::hold, "HOLD"},
                                                                        {Verb::resume, "RESUME"},
                                                                        {Verb::stop, "STOP"},
                                                                        {Verb::estop, "ESTOP"},
                                                                        {Verb::reset, "RESET"},
                                                                        {Verb::ping, "PING"},
                                                                        {Verb::credit, "CREDIT"},
                                                                        {Verb::heartbeat, "HB"}}};

DecodeStatus failed(DecodeStatus status, std::string& detail, std::string why) {
  detail = std::move(why);
  return status;
}

bool parse_conditions(std::string_view text, std::vector<frame::ChannelCondition>& until, std::string& why) {
  until.clear();
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = text.find(',', start);
    const std::string_view item =
        text.substr(start, comma == std::string_view::npos ? text.npos : comma - start);
    std::size_t op = item.find(">=");
    frame::ChannelCondition condition;
    condition.comparison = frame::Comparison::greater_equal;
    if (op == std::string_view::npos) {
      op = item.find("<=");
      condition.comparison = frame::Comparison::less_equal;
    }
    if (op == std::string_view::npos || !parse_wire_name(item.substr(0, op), condition.channel) ||
        !parse_number(item.substr(op + 2), condition.threshold)) {
      why = "until: \"" + FieldMap::clip(item) + "\" is not CHANNEL>=VALUE or CHANNEL<=VALUE";
      return false;
    }
    if (until.size() >= frame::max_until_conditions) {
      why = "until: more than " + std::to_string(frame::max_until_conditions) + " conditions";
      return false;
    }
    until.push_back(condition);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return true;
}

bool read_segment(FieldMap& fields, frame::Segment& s, std::string& why) {
  std::string_view relative = "0", until;
  bool ok = fields.take_name("kind", s.kind, true) && fields.take_name("mode", s.mode, true) &&
            fields.take_number("target", s.target) && fields.take_text("rel", relative) &&
            fields.take_number("rate", s.rate) && fields.take_number("mean", s.mean) &&
            fields.take_number("amp", s.amplitude) && fields.take_number("freq", s.frequency) &&
            fields.take_unsigned("cycles", s.cycles) && fields.take_number("dur", s.duration) &&
            fields.take_text("until", until) && fields.take_number("sr", s.stream_rate) &&
            fields.take_unsigned("tag", s.tag, true);
  if (!ok) return false;
  if (relative != "0" && relative != "1") return fields.fail("rel must be 0 or 1");
  s.target_is_relative = relative == "1";
  if (fields.has("until") && !parse_conditions(until, s.until, why)) return fields.fail(why);
  return true;
}

bool read_command_fields(FieldMap& fields, Command& c, std::string& why) {
  switch (c.verb) {
    case Verb::hello:
      if (!fields.take_unsigned("version", c.version, true) || !fields.take_number("resume", c.resume_after))
        return false;
      // Without `resume` the session starts afresh: a mark of nan must not quietly mean that.
      if (fields.has("resume") && !(std::isfinite(c.resume_after) && c.resume_after >= 0.0))
        return fields.fail("resume=" + format_number(c.resume_after) +
                           " is not a clock mark (a time >= 0 s)");
      return true;
    case Verb::specimen:
      return fields.take_number("height", c.specimen.height, true) &&
             fields.take_number("area", c.specimen.area, true) &&
             fields.take_number("grain", c.specimen.grain_diameter);
    case Verb::watchdog: return fields.take_number("timeout", c.watchdog_timeout, true);
    case Verb::limit:
      return fields.take_unsigned("id", c.limit.id, true) &&
             fields.take_name("channel", c.limit.channel, true) &&
             fields.take_number("lower", c.limit.lower) && fields.take_number("upper", c.limit.upper) &&
             fields.take_name("action", c.limit.action, true);
    case Verb::queue: return read_segment(fields, c.segment, why);
    case Verb::credit: return fields.take_unsigned("n", c.credit, true);
    default: return true;
  }
}

bool read_numbers(const std::vector<std::string_view>& tokens, std::size_t first,
                  std::initializer_list<double*> out) {
  std::size_t i = first;
  for (double* value : out)
    if (!parse_number(tokens[i++], *value)) return false;
  return true;
}

DecodeStatus decode_reply(const std::vector<std::string_view>& tokens, Reply& r, std::string& detail) {
  if (tokens.size() < 3) return failed(DecodeStatus::missing_field, detail, "reply without id and OK/ERR");
  r = Reply{};
  if (tokens[1] == "?") {
    r.id_known = false;
  } else if (!parse_u32(tokens[1], r.id)) {
    return failed(DecodeStatus::bad_field, detail, "reply id \"" + FieldMap::clip(tokens[1]) + "\"");
  }
  if (tokens[2] == "OK") {
    for (std::size_t i = 3; i < tokens.size(); ++i) {
      std::string_view key, value;
      std::string text;
      if (!split_field(tokens[i], key, value) || !unescape(value, text))
        return failed(DecodeStatus::bad_field, detail, "reply field \"" + FieldMap::clip(tokens[i]) + "\"");
      if (!r.fields.emplace(std::string(key), printable(text)).second)
        return failed(DecodeStatus::bad_field, detail, "reply field " + FieldMap::clip(key) + " given twice");
    }
    return DecodeStatus::ok;
  }
  std::uint32_t code = 0;
  if (tokens[2] != "ERR" || tokens.size() != 5 || !parse_u32(tokens[3], code) || code == 0 || code > 999 ||
      !unescape(tokens[4], r.message))
    return failed(DecodeStatus::bad_field, detail, "reply is neither OK nor ERR CODE TEXT");
  r.message = printable(r.message);
  r.error = static_cast<ErrorCode>(code);
  return DecodeStatus::ok;
}

DecodeStatus decode_sample(const std::vector<std::string_view>& tokens, frame::Sample& s,
                           std::string& detail) {
  if (tokens.size() != 9) return failed(DecodeStatus::missing_field, detail, "sample needs 8 fields");
  if (!parse_unsigned(tokens[1], s.sequence) ||
      !read_numbers(tokens, 2, {&s.time, &s.position, &s.load, &s.strain, &s.setpoint}) ||
      !parse_wire_name(tokens[7], s.mode) || !parse_u32(tokens[8], s.tag))
    return failed(DecodeStatus::bad_field, detail, "sample with an unreadable field");
  return DecodeStatus::ok;
}

DecodeStatus decode_event(const std::vector<std::string_view>& tokens, frame::FrameEvent& e,
                          std::string& detail) {
  if (tokens.size() != 8) return failed(DecodeStatus::missing_field, detail, "event needs 7 fields");
  e = frame::FrameEvent{};
  // The field is named: "an unreadable field" left the reader to find an unknown kind in the quoted line.
  const char* unreadable = !parse_wire_name(tokens[1], e.kind)          ? "kind (not one this host knows)"
                           : !parse_number(tokens[2], e.time)           ? "time"
                           : !parse_u32(tokens[3], e.tag)               ? "tag"
                           : !parse_wire_name(tokens[4], e.segment_end) ? "segment end"
                           : !parse_u32(tokens[5], e.limit_id)          ? "limit id"
                           : !parse_number(tokens[6], e.value)          ? "value"
                           : !unescape(tokens[7], e.message)            ? "text"
                                                                        : nullptr;
  if (unreadable != nullptr)
    return failed(DecodeStatus::bad_field, detail, std::string("event with an unreadable ") + unreadable);
  e.message = printable(e.message);
  return DecodeStatus::ok;
}

}  // namespace

std::string to_string(Verb verb) {
  for (const auto& [entry, name] : verb_names)
    if (entry == verb) return std::string(name);
  return "?";
}

bool verb_expects_reply(Verb verb) {
  return verb != Verb::credit && verb != Verb::heartbeat;
}

std::string to_string(DecodeStatus status) {
  switch (status) {
    case DecodeStatus::ok: return "ok";
    case DecodeStatus::empty: return "empty line";
    case DecodeStatus::unknown_type: return "unknown line type";
    case DecodeStatus::unknown_verb: return "unknown command";
    case DecodeStatus::bad_field: return "bad field";
    case DecodeStatus::missing_field: return "missing field";
  }
  return "unknown decode status";
}

DecodeStatus decode_command(std::string_view body, Command& command, std::string& detail) {
  if (body.empty()) return failed(DecodeStatus::empty, detail, "empty line");
  const std::vector<std::string_view> tokens = split_tokens(body);
  if (tokens.size() < 2) return failed(DecodeStatus::missing_field, detail, "a command is ID VERB [fields]");
  command = Command{};
  if (!parse_u32(tokens[0], command.id))
    return failed(DecodeStatus::bad_field, detail, "command id \"" + FieldMap::clip(tokens[0]) + "\"");
  bool known = false;
  for (const auto& [verb, name] : verb_names) {
    if (name == tokens[1]) {
      command.verb = verb;
      known = true;
    }
  }
  if (!known)
    return failed(DecodeStatus::unknown_verb, detail, "unknown command " + FieldMap::clip(tokens[1]));
  FieldMap fields;
  std::string why;
  if (!fields.read(tokens, 2) || !read_command_fields(fields, command, why) || !fields.finish())
    return failed(DecodeStatus::bad_field, detail, to_string(command.verb) + ": " + fields.error());
  return DecodeStatus::ok;
}

DecodeStatus decode_frame_line(std::string_view body, FrameLine& line, std::string& detail) {
  if (body.empty()) return failed(DecodeStatus::empty, detail, "empty line");
  const std::vector<std::string_view> tokens = split_tokens(body);
  const std::string_view type = tokens[0];
  if (type == "R") {
    line.type = FrameLine::Type::reply;
    return decode_reply(tokens, line.reply, detail);
  }
  if (type == "S") {
    line.type = FrameLine::Type::sample;
    return decode_sample(tokens, line.sample, detail);
  }
  if (type == "E") {
    line.type = FrameLine::Type::event;
    return decode_event(tokens, line.event, detail);
  }
  if (type == "C") {
    line.type = FrameLine::Type::clock;
    if (tokens.size() != 2 || !parse_number(tokens[1], line.clock))
      return failed(DecodeStatus::bad_field, detail, "clock mark is C TIME");
    return DecodeStatus::ok;
  }
  return failed(DecodeStatus::unknown_type, detail, "unknown line type \"" + FieldMap::clip(type) + "\"");
}

bool identity_from_fields(const std::map<std::string, std::string>& fields, frame::FrameIdentity& identity,
                          std::string& detail) {
  auto text = [&](const char* key, std::string& out) {
    const auto found = fields.find(key);
    if (found == fields.end()) return false;
    out = found->second;
    return true;
  };
  auto number = [&](const char* key, double& out) {
    const auto found = fields.find(key);
    return found != fields.end() && parse_number(found->second, out);
  };
  const bool ok = text("vendor", identity.vendor) && text("model", identity.model) &&
                  text("serial", identity.serial) && text("firmware", identity.firmware) &&
                  number("capacity", identity.load_capacity) && number("stroke", identity.stroke) &&
                  number("max_speed", identity.max_speed) && number("servo_rate", identity.servo_rate) &&
                  number("max_stream_rate", identity.max_stream_rate);
  if (!ok) {
    detail = "IDENT reply lacks a field or has an unreadable one";
    return false;
  }
  // The host plans and checks against these (speeds, rates, the load range): each must be a positive
  // finite number.
  const std::pair<const char*, double> ratings[] = {{"capacity", identity.load_capacity},
                                                    {"stroke", identity.stroke},
                                                    {"max_speed", identity.max_speed},
                                                    {"servo_rate", identity.servo_rate},
                                                    {"max_stream_rate", identity.max_stream_rate}};
  for (const auto& [key, value] : ratings)
    if (!(value > 0.0) || !std::isfinite(value)) {
      detail = std::string("IDENT reply gives ") + key + "=" + format_number(value) +
               ": the frame's ratings must be positive finite numbers";
      return false;
    }
  return true;
}

}  // namespace pressrig::wire
