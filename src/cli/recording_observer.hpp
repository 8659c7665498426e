// RecordingObserver: hands every kept sample and event of a run to the HDF5 recorder.
// Called on the engine's thread; the recorder's own writer thread does the disk work.
#pragma once

#include "engine/run_observer.hpp"
#include "record/run_recorder.hpp"

namespace pressrig::cli {

class RecordingObserver : public engine::RunObserver {
 public:
  explicit RecordingObserver(record::RunRecorder& recorder) : recorder_(recorder) {}
  void on_sample(const record::RecordedSample& sample) override { recorder_.append(sample); }
  void on_event(const record::RunEvent& event) override { recorder_.add_event(event); }
  std::string failure() const override {
    const std::string failed = recorder_.write_failure();
    return failed.empty() ? failed : "recording failed: " + failed;
  }

 private:
  record::RunRecorder& recorder_;
};

}  // namespace pressrig::cli
