// Operator interrupts: SIGINT (Ctrl-C), SIGTERM and SIGHUP (the terminal closed) set an abort flag that the
// run polls (the run engine, the DEM scene loop); the run then ends safely. A second interrupt while that is
// under way only repeats a notice: the ending finishes. Constructed on the main thread before the run; the
// handler only stores to the flag and writes the notices, which must outlive the object (string literals).
// The handlers are process-wide: one AbortSignals at a time (a second would take the flag from the first).
#pragma once

#include <atomic>

namespace pressrig::cli {

class AbortSignals {
 public:
  // The default notice names no unload: an interrupt while the press is being armed comes before anything
  // moved, and the run engine reports the safe ending's unload when it starts one.
  explicit AbortSignals(std::atomic<bool>& flag, const char* notice = "ending the run safely",
                        const char* again_notice = "still ending safely; the file is kept");
  ~AbortSignals();  // restores the previous handlers
  AbortSignals(const AbortSignals&) = delete;
  AbortSignals& operator=(const AbortSignals&) = delete;
};

}  // namespace pressrig::cli
