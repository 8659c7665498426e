#include "drivers/wire/wire_names.hpp"

#include <array>
#include <utility>

namespace pressrig::wire {

namespace {

using namespace frame;

template <typename Enum, std::size_t N>
using NameTable = std::array<std::pair<Enum, std::string_view>, N>;

constexpr NameTable<ControlMode, 3> mode_names{
    {{ControlMode::position, "position"}, {ControlMode::load, "load"}, {ControlMode::strain, "strain"}}};
constexpr NameTable<Channel, 4> channel_names{{{Channel::time, "time"},
                                               {Channel::position, "position"},
                                               {Channel::load, "load"},
                                               {Channel::strain, "strain"}}};
constexpr NameTable<SegmentKind, 4> kind_names{{{SegmentKind::ramp, "ramp"},
                                                {SegmentKind::hold, "hold"},
                                                {SegmentKind::sine, "sine"},
                                                {SegmentKind::step, "step"}}};
constexpr NameTable<SegmentEnd, 5> end_names{{{SegmentEnd::target_reached, "target"},
                                              {SegmentEnd::duration, "duration"},
                                              {SegmentEnd::cycles, "cycles"},
                                              {SegmentEnd::condition, "condition"},
                                              {SegmentEnd::stopped, "stopped"}}};
constexpr NameTable<LimitAction, 5> action_names{{{LimitAction::indicate, "indicate"},
                                                  {LimitAction::hold, "hold"},
                                                  {LimitAction::unload, "unload"},
                                                  {LimitAction::stop, "stop"},
                                                  {LimitAction::estop, "estop"}}};
constexpr NameTable<FrameEventKind, 8> event_names{{{FrameEventKind::segment_started, "segment_started"},
                                                    {FrameEventKind::segment_done, "segment_done"},
                                                    {FrameEventKind::queue_empty, "queue_empty"},
                                                    {FrameEventKind::limit_tripped, "limit_tripped"},
                                                    {FrameEventKind::specimen_break, "specimen_break"},
                                                    {FrameEventKind::watchdog, "watchdog"},
                                                    {FrameEventKind::estop, "estop"},
                                                    {FrameEventKind::fault, "fault"}}};

template <typename Enum, std::size_t N>
std::string_view name_in(const NameTable<Enum, N>& table, Enum value) {
  for (const auto& [entry, name] : table)
    if (entry == value) return name;
  return "?";
}

template <typename Enum, std::size_t N>
bool value_in(const NameTable<Enum, N>& table, std::string_view text, Enum& value) {
  for (const auto& [entry, name] : table) {
    if (name == text) {
      value = entry;
      return true;
    }
  }
  return false;
}

}  // namespace

std::string_view wire_name(ControlMode value) {
  return name_in(mode_names, value);
}
std::string_view wire_name(Channel value) {
  return name_in(channel_names, value);
}
std::string_view wire_name(SegmentKind value) {
  return name_in(kind_names, value);
}
std::string_view wire_name(SegmentEnd value) {
  return name_in(end_names, value);
}
std::string_view wire_name(LimitAction value) {
  return name_in(action_names, value);
}
std::string_view wire_name(FrameEventKind value) {
  return name_in(event_names, value);
}

bool parse_wire_name(std::string_view text, ControlMode& value) {
  return value_in(mode_names, text, value);
}
bool parse_wire_name(std::string_view text, Channel& value) {
  return value_in(channel_names, text, value);
}
bool parse_wire_name(std::string_view text, SegmentKind& value) {
  return value_in(kind_names, text, value);
}
bool parse_wire_name(std::string_view text, SegmentEnd& value) {
  return value_in(end_names, text, value);
}
bool parse_wire_name(std::string_view text, LimitAction& value) {
  return value_in(action_names, text, value);
}
bool parse_wire_name(std::string_view text, FrameEventKind& value) {
  return value_in(event_names, text, value);
}

}  // namespace pressrig::wire
