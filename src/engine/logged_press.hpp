// A Press that logs what passes between the run engine and the press it wraps, at spdlog's debug level: every
// command with its arguments (the limit detectors, each segment queued) and its result, and every event and
// note that a poll hands over (`pressrig run --verbose`). Samples are not logged: the file keeps them.
//
// Lifecycle and threading are the wrapped press's (drivers/press.hpp): it owns that press, and the engine's
// thread calls every method, each passed straight on. The logger must be safe to call from that thread.
#pragma once

#include <memory>
#include <string>

#include "drivers/press.hpp"

namespace spdlog {
class logger;
}

namespace pressrig::engine {

class LoggedPress final : public Press {
 public:
  LoggedPress(std::unique_ptr<Press> press, std::shared_ptr<spdlog::logger> logger);

  void configure(const frame::SpecimenGeometry& specimen) override;
  const frame::FrameIdentity& identity() const override { return press_->identity(); }
  std::string description() const override { return press_->description(); }
  PressStatus activate(const std::vector<frame::LimitDetector>& limits) override;
  PressStatus deactivate() override;
  PressStatus queue(const frame::Segment& segment) override;
  PressStatus start() override;
  PressStatus hold() override;
  PressStatus resume() override;
  PressStatus stop() override;
  PressStatus estop() override;
  void poll(PollResult& out, std::chrono::milliseconds max_wait) override;
  double self_supervised_silence() const override { return press_->self_supervised_silence(); }
  bool runs_as_fast_as_polled() const override { return press_->runs_as_fast_as_polled(); }
  void watch_abort(const std::atomic<bool>* requested) override { press_->watch_abort(requested); }

 private:
  PressStatus logged(const std::string& command, PressStatus status) const;

  std::unique_ptr<Press> press_;
  std::shared_ptr<spdlog::logger> logger_;
};

// For the log: "ramp position to 0.002 m at 1.66667e-06 m/s until load >= 1000 N, streamed at 100 Hz (tag
// 0)".
std::string describe(const frame::Segment& segment);
// "detector 1: load outside [-inf, 300000] N: stop".
std::string describe(const frame::LimitDetector& detector);

}  // namespace pressrig::engine
