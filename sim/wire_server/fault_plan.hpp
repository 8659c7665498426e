// FaultPlan: the faults a FrameSession injects, for testing how hosts cope (docs/wire-protocol.md, "Faults").
// Times are frame times (s) so a fault lands at the same point of a run however fast it is simulated;
// infinity = never. A plain value, set once before the session starts.
#pragma once

#include <limits>

namespace pressrig::sim {

struct FaultPlan {
  static constexpr double never = std::numeric_limits<double>::infinity();

  double drop_at = never;        // close the connection
  double corrupt_at = never;     // flip one byte of the first sample line from then on (the CRC then fails)
  double truncate_at = never;    // cut the first sample line from then on in half (sent with its LF)
  double gap_at = never;         // leave out one sample line (a sequence gap)
  double stall_at = never;       // stop the stream: no more samples, events or clock marks; replies go on
  double trip_limit_at =
      never;  // stop the queue and report limit_tripped (the first staged detector, else 0)
  double break_at = never;       // stop the queue and report specimen_break
  double reply_delay = 0.0;      // s of host time every reply is held back

  bool any() const {
    return drop_at != never || corrupt_at != never || truncate_at != never || gap_at != never ||
           stall_at != never || trip_limit_at != never || break_at != never || reply_delay > 0.0;
  }
};

}  // namespace pressrig::sim
