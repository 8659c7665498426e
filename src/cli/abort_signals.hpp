// Operator interrupts: SIGINT (Ctrl-C) and SIGTERM set an abort flag that the run engine polls; the engine then
// ends the run safely. A second interrupt while that is under way only repeats the notice: the unload finishes.
// install() is called once from the main thread before the run; the handler only stores to the flag.
#pragma once

#include <atomic>

namespace pressrig::cli {

class AbortSignals {
 public:
  explicit AbortSignals(std::atomic<bool>& flag);
  ~AbortSignals();  // restores the previous handlers
  AbortSignals(const AbortSignals&) = delete;
  AbortSignals& operator=(const AbortSignals&) = delete;
};

}  // namespace pressrig::cli
