// bench_record: sustained HDF5 recording throughput (8 channels per sample) and the producer-side cost of
// RunRecorder::append(). Prints figures; not a test.
//
// usage: bench_record [SAMPLES] [DIRECTORY]   (defaults: 2e7 samples, the system temp directory)
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "record/run_file.hpp"
#include "record/run_recorder.hpp"

namespace {

using pressrig::record::RecordedSample;

pressrig::protocol::StagePlan bench_plan() {
  pressrig::protocol::StagePlan plan;
  plan.name = "bench";
  plan.sample.cup_diameter = 0.0508;
  plan.sample.height = 0.0762;
  plan.sample.material = "glass beads";
  pressrig::protocol::PlannedStage stage;
  stage.name = "hold";
  plan.stages.push_back(stage);
  return plan;
}

RecordedSample bench_sample(std::uint64_t i) {
  RecordedSample sample;
  const double t = 1e-4 * static_cast<double>(i);
  sample.time = t;
  sample.position = 1e-6 * t;
  sample.load = 1000.0 + 1000.0 * std::sin(6.283185307179586 * t);
  sample.stress = sample.load / 2.0268e-3;
  sample.strain = sample.position / 0.0762;
  sample.setpoint = sample.load;
  sample.sequence = i;
  return sample;
}

// append() alone: the recorder's block pool is warmed up and drained first, so the timed appends neither wait
// for the writer nor fault in fresh memory. Samples are prepared beforehand so only append() is timed.
double warm_append_ns(const std::string& path) {
  constexpr std::uint64_t warm = 16 * 16384, timed = 8 * 16384;
  std::vector<RecordedSample> samples;
  for (std::uint64_t i = 0; i < warm + timed; ++i) samples.push_back(bench_sample(i));
  pressrig::record::RunMetadata meta;
  auto recorder = pressrig::record::RunRecorder::create(path, bench_plan(), meta);
  for (std::uint64_t i = 0; i < warm; ++i) recorder->append(samples[i]);
  while (recorder->samples_written() < warm) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const auto start = std::chrono::steady_clock::now();
  for (std::uint64_t i = warm; i < warm + timed; ++i) recorder->append(samples[i]);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::string error;
  recorder->finish(pressrig::record::EndStatus::completed, "bench", error);
  return 1e9 * seconds / static_cast<double>(timed);
}

struct Recording {
  double total_seconds = 0.0;     // create() excluded, finish() included
  double producer_seconds = 0.0;  // time spent inside append()
  std::uintmax_t bytes = 0;
};

Recording record_run(const std::string& path, std::uint64_t samples) {
  pressrig::record::RunMetadata meta;
  meta.press = "bench";
  auto recorder = pressrig::record::RunRecorder::create(path, bench_plan(), meta);

  using clock = std::chrono::steady_clock;
  Recording result;
  const auto start = clock::now();
  constexpr std::uint64_t slice = 1 << 16;
  for (std::uint64_t done = 0; done < samples;) {
    const std::uint64_t end = std::min(samples, done + slice);
    const auto slice_start = clock::now();
    for (; done < end; ++done) recorder->append(bench_sample(done));
    result.producer_seconds += std::chrono::duration<double>(clock::now() - slice_start).count();
  }
  std::string error;
  if (!recorder->finish(pressrig::record::EndStatus::completed, "bench", error)) {
    std::fprintf(stderr, "bench_record: finish failed: %s\n", error.c_str());
    std::exit(1);
  }
  result.total_seconds = std::chrono::duration<double>(clock::now() - start).count();
  result.bytes = std::filesystem::file_size(path);
  return result;
}

}  // namespace

int main(int argc, char** argv) {
  const std::uint64_t samples = argc > 1 ? static_cast<std::uint64_t>(std::atof(argv[1])) : 20'000'000ULL;
  const std::filesystem::path directory = argc > 2 ? argv[2] : std::filesystem::temp_directory_path();
  const std::string path = (directory / "pressrig-bench-record.h5").string();

  std::printf("bench_record: append() alone (warm block pool, queue not full): %.1f ns/sample\n",
              warm_append_ns(path));

  const Recording sustained = record_run(path, samples);
  std::printf("bench_record: %llu samples x 8 channels (56 B/sample) to %s\n",
              static_cast<unsigned long long>(samples), path.c_str());
  std::printf("  sustained throughput : %.3g samples/s (%.1f MB/s of sample data; %.2f s including finish)\n",
              static_cast<double>(samples) / sustained.total_seconds,
              static_cast<double>(samples) * 56.0 / sustained.total_seconds / 1e6, sustained.total_seconds);
  std::printf("  append() cost        : %.1f ns/sample including waits on a full queue\n",
              1e9 * sustained.producer_seconds / static_cast<double>(samples));
  std::printf("  file size            : %.1f MB\n", static_cast<double>(sustained.bytes) / 1e6);

  using clock = std::chrono::steady_clock;
  const auto read_start = clock::now();
  const auto run = pressrig::record::RunFile::open(path);
  const double read_seconds = std::chrono::duration<double>(clock::now() - read_start).count();
  std::printf("  RunFile::open        : %zu samples in %.2f s (%.3g samples/s)\n", run.samples().size(),
              read_seconds, static_cast<double>(run.samples().size()) / read_seconds);
  std::filesystem::remove(path);
  return run.samples().size() == samples ? 0 : 1;
}
