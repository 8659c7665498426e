// TerminalProgress: shows a run's progress to the operator at the press.
//
// On a terminal it redraws one status line (stage i of n, cycle k of N, protocol time elapsed and remaining,
// load and stress) at most a few times per second of host time; otherwise (a log file, CI) it prints one line per
// stage start and every `plain_interval` seconds of host time. Events (stage ends, limit trips, aborts) are
// printed as lines of their own. Called on the engine's thread only.
#pragma once

#include <chrono>
#include <iosfwd>
#include <string>

#include "engine/run_observer.hpp"

namespace pressrig::engine {

class TerminalProgress : public RunObserver {
 public:
  TerminalProgress(std::ostream& out, bool interactive, double plain_interval = 10.0);
  ~TerminalProgress() override;

  void on_sample(const record::RecordedSample&) override {}
  void on_event(const record::RunEvent& event) override;
  void on_progress(const RunProgress& progress) override;

  // Clears the status line so what follows starts on a clean line.
  void finish();

 private:
  std::string status_line(const RunProgress& progress) const;

  std::ostream& out_;
  bool interactive_;
  std::chrono::duration<double> plain_interval_;
  std::chrono::steady_clock::time_point last_draw_{};
  bool line_open_ = false;
};

}  // namespace pressrig::engine
