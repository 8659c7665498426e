// RunFile: reads a run file written by RunRecorder, whole or while it is still being written (SWMR read).
//
// Lifecycle: open() reads the attributes, the plan and the events, and the sample datasets as they are now;
// refresh() re-reads the sample datasets' current extent of a file still being written. Not thread-safe: one
// thread uses one RunFile. open() throws RecorderError naming the file and the object it could not read.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "record/run_recorder.hpp"

namespace pressrig::record {

struct PlanRow {
  std::uint32_t index = 0;
  std::string name;
  std::string kind;     // "ramp", "hold", "cycle", "step"
  std::string control;  // "position", "load", "stress", "strain"
  double target = 0.0;  // SI of the frame mode (NaN when none)
  double rate = 0.0;
  double mean = 0.0;
  double amplitude = 0.0;
  double frequency = 0.0;
  std::uint64_t cycles = 0;
  double duration = 0.0;
  bool target_is_relative = false;  // target is an increment from the setpoint at the stage's start
  double sample_rate = 0.0;         // Hz kept (NaN: log-spaced; also NaN in files from before 2026-12-24)
  double stream_rate = 0.0;         // Hz streamed (NaN in files from before 2026-12-24)
};

struct EventRow {
  double time = 0.0;
  std::string kind;  // to_string(EventKind)
  std::int32_t stage = -1;
  std::string message;
};

struct SampleColumns {
  std::vector<double> time, position, load, stress, strain, setpoint;
  std::vector<std::uint32_t> stage;
  std::vector<std::uint64_t> sequence;
  std::size_t size() const { return time.size(); }
};

class RunFile {
 public:
  static RunFile open(const std::string& path);

  void refresh();

  const std::string& path() const { return path_; }
  // String and numeric root attributes (protocol_text, end_status, seed...).
  const std::map<std::string, std::string>& attributes() const { return attributes_; }
  std::string attribute(const std::string& name) const;  // "" when absent
  const protocol::Sample& sample() const { return sample_; }
  const std::vector<PlanRow>& plan() const { return plan_; }
  const std::vector<EventRow>& events() const { return events_; }
  const SampleColumns& samples() const { return samples_; }
  // Rows the sample datasets hold beyond samples(), and events beyond events(), that read as unwritten: the
  // fill values of rows allocated but not yet written (normal while a run writes), or zeros where a damaged
  // file was extended (`truncate -s`) past what reached the disk. In a finished file, a sign of damage.
  std::uint64_t unwritten_rows() const {
    return dataset_rows_ > samples_.size() ? dataset_rows_ - samples_.size() : 0;
  }
  std::uint64_t unwritten_events() const { return unwritten_events_; }

 private:
  std::string path_;
  std::map<std::string, std::string> attributes_;
  protocol::Sample sample_;
  std::vector<PlanRow> plan_;
  std::vector<EventRow> events_;
  SampleColumns samples_;
  std::uint64_t dataset_rows_ = 0;
  std::uint64_t unwritten_events_ = 0;
};

}  // namespace pressrig::record
