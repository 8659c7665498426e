// Encoders: values -> line bodies. Every number goes through format_number (round-trips bit for bit), every
// free text through escape(), so a body never holds a space inside a field or a byte outside 0x21..0x7E.
#include <cmath>
#include <string>

#include "drivers/wire/wire_messages.hpp"
#include "drivers/wire/wire_names.hpp"
#include "drivers/wire/wire_text.hpp"

namespace pressrig::wire {

namespace {

void field(std::string& body, std::string_view key, std::string_view value) {
  body.push_back(' ');
  body.append(key);
  body.push_back('=');
  body.append(value);
}

void number_field(std::string& body, std::string_view key, double value) {
  field(body, key, format_number(value));
}

std::string conditions(const std::vector<frame::ChannelCondition>& until) {
  std::string text;
  for (const frame::ChannelCondition& condition : until) {
    if (!text.empty()) text.push_back(',');
    text.append(wire_name(condition.channel));
    text.append(condition.comparison == frame::Comparison::greater_equal ? ">=" : "<=");
    text.append(format_number(condition.threshold));
  }
  return text;
}

void segment_fields(std::string& body, const frame::Segment& s) {
  field(body, "kind", wire_name(s.kind));
  field(body, "mode", wire_name(s.mode));
  number_field(body, "target", s.target);
  field(body, "rel", s.target_is_relative ? "1" : "0");
  number_field(body, "rate", s.rate);
  number_field(body, "mean", s.mean);
  number_field(body, "amp", s.amplitude);
  number_field(body, "freq", s.frequency);
  field(body, "cycles", std::to_string(s.cycles));
  number_field(body, "dur", s.duration);
  if (!s.until.empty()) field(body, "until", conditions(s.until));
  number_field(body, "sr", s.stream_rate);
  field(body, "tag", std::to_string(s.tag));
}

}  // namespace

std::string encode(const Command& command) {
  std::string body = std::to_string(command.id) + ' ' + to_string(command.verb);
  switch (command.verb) {
    case Verb::hello:
      field(body, "version", std::to_string(command.version));
      if (!std::isnan(command.resume_after)) number_field(body, "resume", command.resume_after);
      break;
    case Verb::specimen:
      number_field(body, "height", command.specimen.height);
      number_field(body, "area", command.specimen.area);
      number_field(body, "grain", command.specimen.grain_diameter);
      break;
    case Verb::watchdog: number_field(body, "timeout", command.watchdog_timeout); break;
    case Verb::limit:
      field(body, "id", std::to_string(command.limit.id));
      field(body, "channel", wire_name(command.limit.channel));
      number_field(body, "lower", command.limit.lower);
      number_field(body, "upper", command.limit.upper);
      field(body, "action", wire_name(command.limit.action));
      break;
    case Verb::queue: segment_fields(body, command.segment); break;
    case Verb::credit: field(body, "n", std::to_string(command.credit)); break;
    default: break;
  }
  return body;
}

std::string encode(const Reply& reply) {
  std::string body = "R ";
  body += reply.id_known ? std::to_string(reply.id) : "?";
  if (reply.ok()) {
    body += " OK";
    for (const auto& [key, value] : reply.fields) field(body, key, escape(value));
  } else {
    body += " ERR " + std::to_string(static_cast<unsigned>(reply.error)) + ' ' + escape(reply.message);
  }
  return body;
}

std::string encode(const frame::Sample& s) {
  std::string body = "S ";
  body += std::to_string(s.sequence);
  for (const double value : {s.time, s.position, s.load, s.strain, s.setpoint}) {
    body.push_back(' ');
    body += format_number(value);
  }
  body.push_back(' ');
  body += wire_name(s.mode);
  body.push_back(' ');
  body += std::to_string(s.tag);
  return body;
}

std::string encode(const frame::FrameEvent& e) {
  std::string body = "E ";
  body += wire_name(e.kind);
  body += ' ' + format_number(e.time) + ' ' + std::to_string(e.tag) + ' ';
  body += wire_name(e.segment_end);
  body += ' ' + std::to_string(e.limit_id) + ' ' + format_number(e.value) + ' ';
  // A message is clipped so the line stays within max_line_length whatever the frame has to say.
  body += escape(e.message.size() > 200 ? e.message.substr(0, 200) : e.message);
  return body;
}

std::string encode_clock(double time) {
  return "C " + format_number(time);
}

std::map<std::string, std::string> identity_fields(const frame::FrameIdentity& identity) {
  auto clip = [](const std::string& text) { return text.size() > 60 ? text.substr(0, 60) : text; };
  return {{"vendor", clip(identity.vendor)},
          {"model", clip(identity.model)},
          {"serial", clip(identity.serial)},
          {"firmware", clip(identity.firmware)},
          {"capacity", format_number(identity.load_capacity)},
          {"stroke", format_number(identity.stroke)},
          {"max_speed", format_number(identity.max_speed)},
          {"servo_rate", format_number(identity.servo_rate)},
          {"max_stream_rate", format_number(identity.max_stream_rate)},
          {"modes", "position,load,strain"},
          {"channels", "time,position,load,strain"}};
}

}  // namespace pressrig::wire
