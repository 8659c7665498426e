// The operator's pause for `pressrig run`: SIGTSTP (Ctrl-Z) toggles a pause flag that the run engine polls
// (RunEngine::run's pause_requested): the first holds the press where it is, the next lets the stage go on.
// Caught, Ctrl-Z no longer suspends the process, which had left a frame on its own clock running its segment
// with no host to supervise it (software limits unheard, the file missing what it did). Constructed on the
// main thread before the run; the handler only flips the flag and writes a notice (async-signal-safe). One
// PauseSignal at a time: the handler is process-wide.
#pragma once

#include <atomic>

namespace pressrig::cli {

class PauseSignal {
 public:
  explicit PauseSignal(std::atomic<bool>& pause_requested);
  ~PauseSignal();  // restores the previous handler
  PauseSignal(const PauseSignal&) = delete;
  PauseSignal& operator=(const PauseSignal&) = delete;
};

}  // namespace pressrig::cli
