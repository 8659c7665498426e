// Wire names of the frame vocabulary's enums. Fixed by the protocol version, independent of the display names
// in frame_types.hpp. Standard library only; the parsers return false for a name they do not know.
#pragma once

#include <string_view>

#include "drivers/frame_types.hpp"

namespace pressrig::wire {

std::string_view wire_name(frame::ControlMode value);
std::string_view wire_name(frame::Channel value);
std::string_view wire_name(frame::SegmentKind value);
std::string_view wire_name(frame::SegmentEnd value);
std::string_view wire_name(frame::LimitAction value);
std::string_view wire_name(frame::FrameEventKind value);

bool parse_wire_name(std::string_view text, frame::ControlMode& value);
bool parse_wire_name(std::string_view text, frame::Channel& value);
bool parse_wire_name(std::string_view text, frame::SegmentKind& value);
bool parse_wire_name(std::string_view text, frame::SegmentEnd& value);
bool parse_wire_name(std::string_view text, frame::LimitAction& value);
bool parse_wire_name(std::string_view text, frame::FrameEventKind& value);

}  // namespace pressrig::wire
