// RunObserver: what the run engine tells the outside world (recorder, terminal, service clients) while it runs.
//
// Lifecycle: attached to a RunEngine before run(); called from run() only, on the engine's thread, in frame-time
// order; never after run() returns. Observers must not block for long (the recorder queues) and must not throw:
// the engine treats an escaping exception as an internal error and ends the run safely.
#pragma once

#include <cstdint>
#include <string>

#include "record/run_recorder.hpp"

namespace pressrig::engine {

// A snapshot of where the run is, in protocol (frame) time.
struct RunProgress {
  std::uint32_t stage = 0;       // index of the running stage
  std::uint32_t stage_count = 0;
  std::string stage_name;
  std::uint64_t cycle = 0;       // cycle stages: cycles completed so far
  std::uint64_t cycle_count = 0; // cycle stages: cycles to run (0 otherwise)
  double elapsed = 0.0;          // s of frame time since the run started
  double remaining = 0.0;        // s of frame time still planned (lower bound when a stage has no estimate)
  bool remaining_is_lower_bound = false;
  double load = 0.0;             // N, last sample
  double stress = 0.0;           // Pa
  double strain = 0.0;           // 1
  double position = 0.0;         // m
  bool paused = false;           // the press holds the stage for the operator
};

class RunObserver {
 public:
  virtual ~RunObserver() = default;
  // Every sample the acquisition settings keep, SI, stress already derived.
  virtual void on_sample(const record::RecordedSample& sample) = 0;
  virtual void on_event(const record::RunEvent& event) = 0;
  // Called at most once per poll of the press.
  virtual void on_progress(const RunProgress&) {}
  // Asked once per poll: non-empty when this observer can no longer do its job (the recorder cannot write any
  // more), and what failed. The engine then ends the run safely rather than run on with nothing recorded.
  virtual std::string failure() const { return {}; }
};

}  // namespace pressrig::engine
