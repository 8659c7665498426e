// Benchmark: in-silico time of the paper's compaction ladder on the in-process simulated press.
//
// Runs protocols/compaction-ladder.json (about 17 h of protocol time at the 1 kHz servo rate) through the real
// run engine and SimPress at full speed, with the HDF5 recorder attached (as `pressrig run` does) unless
// --no-record. Prints the host time of the first 3600-cycle oscillation stage and of the whole ladder, and the
// ratio of protocol time to host time. Target: the ladder in under 60 s on a 2-core machine.
//
// usage: bench_ladder [PROTOCOL] [--specimen MODEL] [--no-record]
#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>

#include "drivers/sim_press.hpp"
#include "engine/run_engine.hpp"
#include "protocol/load_protocol.hpp"
#include "record/run_recorder.hpp"

namespace {

using Clock = std::chrono::steady_clock;

struct StageClock : pressrig::engine::RunObserver {
  explicit StageClock(const pressrig::protocol::StagePlan& plan) : plan(plan) {}
  const pressrig::protocol::StagePlan& plan;
  pressrig::record::RunRecorder* recorder = nullptr;
  Clock::time_point first_cycle_start{}, first_cycle_end{};
  double first_cycle_protocol_time = 0.0;
  double first_cycle_started_at = 0.0;
  bool first_cycle_done = false;

  void on_sample(const pressrig::record::RecordedSample& sample) override {
    if (recorder) recorder->append(sample);
  }
  void on_event(const pressrig::record::RunEvent& event) override {
    if (recorder) recorder->add_event(event);
    if (event.stage < 0 || event.stage >= static_cast<int>(plan.stages.size())) return;
    if (plan.stages[event.stage].kind != pressrig::protocol::StageKind::cycle || first_cycle_done) return;
    if (event.kind == pressrig::record::EventKind::stage_start) {
      first_cycle_start = Clock::now();
      first_cycle_started_at = event.time;
    } else if (event.kind == pressrig::record::EventKind::stage_end) {
      first_cycle_end = Clock::now();
      first_cycle_protocol_time = event.time - first_cycle_started_at;
      first_cycle_done = true;
    }
  }
};

}  // namespace

int main(int argc, char** argv) {
  std::string protocol_path = std::string(PRESSRIG_SOURCE_DIR) + "/protocols/compaction-ladder.json";
  std::string specimen = "granular";
  bool record = true;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--no-record") record = false;
    else if (arg == "--specimen" && i + 1 < argc) specimen = argv[++i];
    else protocol_path = arg;
  }

  const auto plan = pressrig::protocol::load_protocol(protocol_path);
  pressrig::SimPressOptions options;
  options.specimen_model = specimen;
  options.seed = 1;
  pressrig::SimPress press(options);
  auto logger = std::make_shared<spdlog::logger>("bench", std::make_shared<spdlog::sinks::null_sink_mt>());

  const std::string out_path = (std::filesystem::temp_directory_path() / "bench_ladder.h5").string();
  std::unique_ptr<pressrig::record::RunRecorder> recorder;
  if (record) {
    std::filesystem::remove(out_path);
    pressrig::record::RunMetadata meta;
    meta.software_version = "bench";
    meta.press = press.description();
    meta.press_uri = "sim";
    meta.specimen_model = specimen;
    recorder = pressrig::record::RunRecorder::create(out_path, plan, meta);
  }

  StageClock clock(plan);
  clock.recorder = recorder.get();
  pressrig::engine::RunEngine engine(plan, press, logger);
  engine.add_observer(clock);
  std::atomic<bool> never{false};

  const auto start = Clock::now();
  const auto outcome = engine.run(never);
  std::string error;
  if (recorder) recorder->finish(outcome.status, outcome.message, error);
  const double host = std::chrono::duration<double>(Clock::now() - start).count();
  const double stage_host = std::chrono::duration<double>(clock.first_cycle_end - clock.first_cycle_start).count();

  std::printf("protocol            %s (%zu stages), specimen %s, recording %s\n", plan.name.c_str(),
              plan.stages.size(), specimen.c_str(), record ? out_path.c_str() : "off");
  std::printf("outcome             %s: %s\n", pressrig::record::to_string(outcome.status).c_str(),
              outcome.message.c_str());
  std::printf("first cycle stage   %.0f s of protocol time in %.2f s host (%.0fx real time)\n",
              clock.first_cycle_protocol_time, stage_host, clock.first_cycle_protocol_time / stage_host);
  std::printf("whole protocol      %.0f s (%.2f h) of protocol time in %.2f s host (%.0fx real time)\n",
              outcome.frame_time, outcome.frame_time / 3600, host, outcome.frame_time / host);
  std::printf("servo ticks         %.3g at 1 kHz: %.3g us per tick; %llu samples streamed, %llu recorded\n",
              outcome.frame_time * 1000, host / (outcome.frame_time * 1000) * 1e6,
              static_cast<unsigned long long>(outcome.samples_streamed),
              static_cast<unsigned long long>(outcome.samples_kept));
  std::printf("target              ladder < 60 s host: %s (ratio to target %.2f)\n", host < 60 ? "met" : "NOT met",
              host / 60.0);
  return outcome.status == pressrig::record::EndStatus::completed ? 0 : 1;
}
