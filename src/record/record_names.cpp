#include "record/run_recorder.hpp"

namespace pressrig::record {

std::string to_string(EventKind kind) {
  switch (kind) {
    case EventKind::run_start: return "run_start";
    case EventKind::stage_start: return "stage_start";
    case EventKind::stage_end: return "stage_end";
    case EventKind::limit_trip: return "limit_trip";
    case EventKind::abort: return "abort";
    case EventKind::pause: return "pause";
    case EventKind::resume: return "resume";
    case EventKind::press_event: return "press_event";
    case EventKind::error: return "error";
    case EventKind::run_end: return "run_end";
  }
  return "?";
}

std::string to_string(EndStatus status) {
  switch (status) {
    case EndStatus::completed: return "completed";
    case EndStatus::aborted: return "aborted";
    case EndStatus::limit_tripped: return "limit_tripped";
    case EndStatus::failed: return "failed";
  }
  return "?";
}

}  // namespace pressrig::record
