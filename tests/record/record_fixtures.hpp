// Shared test data for the recorder tests: a small compaction-like plan, run metadata, deterministic samples,
// and a scratch directory removed at the end of each test.
#pragma once

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <string>

#include "protocol/stage_plan.hpp"
#include "record/run_recorder.hpp"

namespace pressrig::record::testing {

inline protocol::StagePlan compaction_plan() {
  protocol::StagePlan plan;
  plan.name = "compaction-test";
  plan.source_path = "/protocols/compaction-test.json";
  plan.source_text = "{\n  \"name\": \"compaction-test\"\n}\n";
  plan.source_sha256 = "0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef";
  plan.sample.cup_diameter = 0.0508;
  plan.sample.height = 0.0762;
  plan.sample.grain_diameter = 355e-6;
  plan.sample.mass = 0.2;
  plan.sample.density = 2500.0;
  plan.sample.material = "glass beads";

  protocol::PlannedStage ramp;
  ramp.index = 0;
  ramp.name = "approach";
  ramp.kind = protocol::StageKind::ramp;
  ramp.control = protocol::StageControl::stress;
  ramp.segment.kind = frame::SegmentKind::ramp;
  ramp.segment.mode = frame::ControlMode::load;
  ramp.segment.target = 1013.5;
  ramp.segment.rate = 10.0;

  protocol::PlannedStage cycle;
  cycle.index = 1;
  cycle.name = "ladder[0]/oscillate";
  cycle.kind = protocol::StageKind::cycle;
  cycle.control = protocol::StageControl::stress;
  cycle.segment.kind = frame::SegmentKind::sine;
  cycle.segment.mode = frame::ControlMode::load;
  cycle.segment.mean = 1013.5;
  cycle.segment.amplitude = 1013.5;
  cycle.segment.frequency = 1.0;
  cycle.segment.cycles = 3600;
  cycle.acquisition.rate = 0.5;  // kept at 0.5 Hz, streamed at 10

  protocol::PlannedStage step;
  step.index = 3;
  step.name = "jump";
  step.kind = protocol::StageKind::step;
  step.control = protocol::StageControl::strain;
  step.segment.kind = frame::SegmentKind::step;
  step.segment.mode = frame::ControlMode::strain;
  step.segment.target = 1.76e-3;  // `by`: an increment
  step.segment.target_is_relative = true;
  step.segment.rate = 9.8e-3;

  protocol::PlannedStage hold;
  hold.index = 2;
  hold.name = "relax";
  hold.kind = protocol::StageKind::hold;
  hold.control = protocol::StageControl::strain;
  hold.segment.mode = frame::ControlMode::strain;
  hold.segment.duration = 60.0;
  hold.acquisition.log_spaced = true;

  plan.stages = {ramp, cycle, hold, step};
  return plan;
}

inline RunMetadata run_metadata() {
  RunMetadata meta;
  meta.software_version = "0.1.0-test";
  meta.start_time_utc = "2026-12-14T23:17:57Z";
  meta.press = "sim: elastic specimen, seed 42";
  meta.press_uri = "sim";
  meta.specimen_model = "elastic";
  meta.seed = 18446744073709551557ULL;  // needs all 64 bits
  meta.speed = "max";
  return meta;
}

// Sample i of a synthetic run: every field derived from i so a reader can check any row on its own.
inline RecordedSample synthetic_sample(std::uint64_t i) {
  RecordedSample sample;
  sample.time = 1e-3 * static_cast<double>(i);
  sample.position = 1e-7 * static_cast<double>(i);
  sample.load = 1000.0 + 500.0 * std::sin(0.01 * static_cast<double>(i));
  sample.stress = sample.load / 2.0268e-3;
  sample.strain = sample.position / 0.0762;
  sample.setpoint = sample.load + 1.0;
  sample.stage = static_cast<std::uint32_t>(i / 1000 % 3);
  sample.sequence = i + 7;
  return sample;
}

class ScratchDirectory {
 public:
  ScratchDirectory() {
    static std::atomic<int> counter{0};
    path_ = std::filesystem::temp_directory_path() /
            ("pressrig-record-test-" + std::to_string(getpid()) + "-" + std::to_string(counter++));
    std::filesystem::create_directories(path_);
  }
  ~ScratchDirectory() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  ScratchDirectory(const ScratchDirectory&) = delete;
  ScratchDirectory& operator=(const ScratchDirectory&) = delete;

  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

}  // namespace pressrig::record::testing
