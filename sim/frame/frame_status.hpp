// FrameStatus: the answer to a frame command (accepted, or rejected with a reason).
// Returned by every SimulatedFrame command; commands never throw once the frame is constructed.
#pragma once

#include <string>
#include <utility>

namespace pressrig::sim {

struct FrameStatus {
  bool accepted = true;
  std::string reason;  // empty when accepted

  explicit operator bool() const { return accepted; }
  static FrameStatus ok() { return {}; }
  static FrameStatus rejected(std::string why) { return {false, std::move(why)}; }
};

}  // namespace pressrig::sim
