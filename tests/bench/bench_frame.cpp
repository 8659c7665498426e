// bench_frame: servo ticks per second of the simulated frame, per specimen model, in the two scenes that
// dominate a run: the load-controlled 1 Hz sine of a compaction stage and the strain hold of a relaxation.
// Prints figures; not a test. Usage: bench_frame [simulated seconds per case, default 200]
#include <chrono>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "sim/frame/simulated_frame.hpp"
#include "sim/specimen/specimen_factory.hpp"

namespace {

using namespace pressrig;

frame::Segment segment(frame::SegmentKind kind, frame::ControlMode mode, double stream_rate) {
  frame::Segment s;
  s.kind = kind;
  s.mode = mode;
  s.stream_rate = stream_rate;
  return s;
}

// Wall time is what a user waits for; CPU time of this process is the fairer figure on a machine shared with
// other jobs (the 2-core build machine usually is). Both are printed.
struct Figures {
  double ticks_per_second = 0.0;      // wall clock
  double ticks_per_cpu_second = 0.0;  // process CPU time
  double max_error = 0.0;  // setpoint - measured over the timed part, unit of the mode
};

Figures measure(const std::string& model, bool sine, double seconds) {
  const frame::SpecimenGeometry cup{0.0762, 2.0268e-3, 355e-6};
  sim::SimulatedFrame frame({}, sim::make_specimen(model, cup), 1);
  frame.activate({});
  auto preload = segment(frame::SegmentKind::ramp, frame::ControlMode::load, 20.0);
  preload.target = 1013.0;  // 0.5 MPa
  preload.rate = 500.0;
  frame.queue(preload);
  if (sine) {
    auto cycle = segment(frame::SegmentKind::sine, frame::ControlMode::load, 20.0);
    cycle.mean = 1013.0;
    cycle.amplitude = 1013.0;
    cycle.frequency = 1.0;
    frame.queue(cycle);
  } else {
    frame.queue(segment(frame::SegmentKind::hold, frame::ControlMode::strain, 20.0));
  }
  frame.start();
  std::vector<frame::Sample> samples;
  std::vector<frame::FrameEvent> events;
  samples.reserve(static_cast<std::size_t>(seconds * 20.0) + 100);
  frame.advance(5.0, samples, events);  // settle past the preload
  samples.clear();
  const auto begin = std::chrono::steady_clock::now();
  const std::clock_t cpu_begin = std::clock();
  frame.advance(5.0 + seconds, samples, events);
  const std::clock_t cpu_end = std::clock();
  const auto end = std::chrono::steady_clock::now();
  Figures figures;
  const double ticks = seconds * frame.parameters().servo_rate;
  figures.ticks_per_second = ticks / std::chrono::duration<double>(end - begin).count();
  figures.ticks_per_cpu_second = ticks * CLOCKS_PER_SEC / static_cast<double>(cpu_end - cpu_begin);
  for (const auto& s : samples) {
    const double measured = s.mode == frame::ControlMode::load ? s.load : s.strain;
    figures.max_error = std::max(figures.max_error, std::abs(s.setpoint - measured));
  }
  return figures;
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 200.0;
  std::printf("bench_frame: %.0f s of frame time per case at 1 kHz servo (stage and ladder projected from wall "
              "time)\n", seconds);
  std::printf("%-9s %-22s %12s %10s %12s %16s %14s %12s\n", "specimen", "scene", "ticks/s", "ns/tick",
              "CPU ns/tick", "3600-cycle stage", "ladder 17 h", "max error");
  for (const std::string model : {"elastic", "granular"}) {
    for (bool sine : {true, false}) {
      const auto figures = measure(model, sine, seconds);
      const double stage = 3600.0 * 1000.0 / figures.ticks_per_second;
      const double ladder = 17.0 * 3600.0 * 1000.0 / figures.ticks_per_second;
      std::printf("%-9s %-22s %12.3g %10.1f %12.1f %14.2f s %12.1f s %10.3g %s\n", model.c_str(),
                  sine ? "load sine 0-1 MPa 1 Hz" : "strain hold", figures.ticks_per_second,
                  1e9 / figures.ticks_per_second, 1e9 / figures.ticks_per_cpu_second, stage, ladder,
                  figures.max_error, sine ? "N" : "");
    }
  }
  return 0;
}
