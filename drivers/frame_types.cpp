#include "drivers/frame_types.hpp"

#include "drivers/press.hpp"

namespace pressrig::frame {

std::string to_string(ControlMode mode) {
  switch (mode) {
    case ControlMode::position: return "position";
    case ControlMode::load: return "load";
    case ControlMode::strain: return "strain";
  }
  return "?";
}

std::string to_string(Channel channel) {
  switch (channel) {
    case Channel::time: return "time";
    case Channel::position: return "position";
    case Channel::load: return "load";
    case Channel::strain: return "strain";
  }
  return "?";
}

std::string to_string(SegmentKind kind) {
  switch (kind) {
    case SegmentKind::ramp: return "ramp";
    case SegmentKind::hold: return "hold";
    case SegmentKind::sine: return "sine";
    case SegmentKind::step: return "step";
  }
  return "?";
}

std::string to_string(SegmentEnd end) {
  switch (end) {
    case SegmentEnd::target_reached: return "target reached";
    case SegmentEnd::duration: return "duration";
    case SegmentEnd::cycles: return "cycles";
    case SegmentEnd::condition: return "condition";
    case SegmentEnd::stopped: return "stopped";
  }
  return "?";
}

const char* si_unit(ControlMode mode) {
  switch (mode) {
    case ControlMode::position: return "m";
    case ControlMode::load: return "N";
    case ControlMode::strain: return "1";
  }
  return "?";
}

const char* si_unit(Channel channel) {
  switch (channel) {
    case Channel::time: return "s";
    case Channel::position: return "m";
    case Channel::load: return "N";
    case Channel::strain: return "1";
  }
  return "?";
}

std::string to_string(LimitAction action) {
  switch (action) {
    case LimitAction::indicate: return "indicate";
    case LimitAction::hold: return "hold";
    case LimitAction::unload: return "unload";
    case LimitAction::stop: return "stop";
    case LimitAction::estop: return "estop";
  }
  return "?";
}

std::string to_string(FrameEventKind kind) {
  switch (kind) {
    case FrameEventKind::segment_started: return "segment_started";
    case FrameEventKind::segment_done: return "segment_done";
    case FrameEventKind::queue_empty: return "queue_empty";
    case FrameEventKind::limit_tripped: return "limit_tripped";
    case FrameEventKind::specimen_break: return "specimen_break";
    case FrameEventKind::watchdog: return "watchdog";
    case FrameEventKind::estop: return "estop";
    case FrameEventKind::fault: return "fault";
  }
  return "?";
}

}  // namespace pressrig::frame

namespace pressrig {

std::string to_string(PressStatusCode code) {
  switch (code) {
    case PressStatusCode::ok: return "ok";
    case PressStatusCode::not_active: return "not active";
    case PressStatusCode::rejected: return "rejected";
    case PressStatusCode::link_lost: return "link lost";
    case PressStatusCode::protocol_error: return "protocol error";
    case PressStatusCode::frame_fault: return "frame fault";
  }
  return "?";
}

}  // namespace pressrig
