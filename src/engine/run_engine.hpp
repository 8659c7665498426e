// RunEngine: runs a compiled stage plan on a Press and reports what happens to its observers.
//
// Lifecycle: construct with the plan, a press (unconfigured) and a logger; attach observers; call run() once.
// run() configures and activates the press, queues every stage's segment (so the frame runs them back to back
// on its own clock, whatever the host's timing), unless arm() did that first, starts, then polls until the
// last stage ends, a limit trips, the operator aborts or the press fails. A limit trip, an abort, a specimen
// break, a frame's watchdog hold and an observer's failure go through the same safe ending: stop the queue,
// unload by retracting until the load is near zero, deactivate. A run the engine cannot follow any further (a
// lost link, a frame fault or e-stop, a sample it cannot trust) stops the frame where it stands instead.
//
// Threading: run() blocks the calling thread and makes every Press and observer call from it. The abort flag
// may be set from any thread or a signal handler; the engine checks it after every poll. Only sample
// timestamps (the frame's clock) define run time; the host clock only bounds waits: the poll timeout and how
// long the press may stay silent.
//
// Errors: configure-time problems (press misconfiguration) throw PressError out of configure_press(), arm()
// or run() before anything moved; once the frame is active nothing throws: the outcome says how the run
// ended. (A stage refused when run() queues it ends the run failed, in the outcome.)
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "drivers/press.hpp"
#include "engine/run_observer.hpp"
#include "protocol/stage_plan.hpp"

namespace spdlog {
class logger;
}

namespace pressrig::engine {

struct RunOutcome {
  record::EndStatus status = record::EndStatus::failed;
  std::string message;       // why it ended, for the operator and the file
  double frame_time = 0.0;   // s of protocol time run
  std::uint64_t samples_kept = 0;
  std::uint64_t samples_streamed = 0;
  std::uint32_t stages_completed = 0;
};

struct EngineOptions {
  std::chrono::milliseconds poll_wait{200};
  double unload_rate = 0.5e-3;       // m/s crosshead retraction during a safe ending
  double unload_load = 0.0;          // N; 0 = max(5 N, 0.01 % of the load limit)
  double unload_timeout = 600.0;     // s of frame time allowed for the safe ending
  // s of host time without a sample before the run fails, beyond what the press supervises itself
  // (Press::self_supervised_silence)
  double link_silence_timeout = 10.0;
  // host time between polls while the operator's pause holds the press
  std::chrono::milliseconds paused_poll_interval{100};
};

class RunEngine {
 public:
  RunEngine(const protocol::StagePlan& plan, Press& press, std::shared_ptr<spdlog::logger> logger,
            EngineOptions options = {});

  void add_observer(RunObserver& observer) { observers_.push_back(&observer); }

  // Configures the press for the plan's specimen (throws PressError). run() does it when it has not been done;
  // calling it first turns a bad specimen or press into an error before anything else is set up.
  void configure_press();

  // Configures the press if that was not done, activates it with the plan's limit detectors and queues every
  // stage's segment, without starting: what only the frame can refuse (a stream rate it cannot give, a sine
  // beyond its servo loop) is refused before the caller has created anything for the run (its file: with
  // --overwrite, the run it replaces). Throws PressError naming the stage, the press deactivated again.
  // run() then starts the armed press.
  void arm();

  // `abort_requested` ends the run safely once set. `pause_requested`, when given, is the operator's pause:
  // while it is set the press holds the running stage where it is (Press::hold(); the stage's clock stops,
  // supervision and recording go on, and polls are paced to the host clock so that a simulated press holds
  // in about real time), and when it is cleared the stage goes on (Press::resume()). Each is recorded as a
  // `pause` or `resume` event. Either flag may be set from a signal handler.
  RunOutcome run(const std::atomic<bool>& abort_requested,
                 const std::atomic<bool>* pause_requested = nullptr);

  // The stage tag the engine gives its safe-ending unload segment: one past the plan's last stage.
  std::uint32_t safe_ending_tag() const { return static_cast<std::uint32_t>(plan_.stages.size()); }

 private:
  class Session;

  const protocol::StagePlan& plan_;
  Press& press_;
  std::shared_ptr<spdlog::logger> logger_;
  EngineOptions options_;
  std::vector<RunObserver*> observers_;
  bool press_configured_ = false;
  bool armed_ = false;  // arm() activated the press and queued the plan
};

}  // namespace pressrig::engine
