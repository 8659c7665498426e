// bench_wire: the wire driver against the simulated frame (listener on a thread) over TCP loopback and a pty.
//   1. sustained streaming at 1 kHz, paced in real time, for a few seconds: samples lost (the driver fails on
//      any gap), host CPU of the driver's thread;
//   2. the highest rate the link holds: a virtual-clock frame at 1 kHz stream rate run as fast as the host
//      consumes it (credit window 8), samples per second of host time, zero lost;
//   3. command round-trip latency: PING, p50 and p99.
// Run: bench_wire [seconds of real-time streaming, default 3]. Prints figures; not a test.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "drivers/wire/wire_press.hpp"
#include "tests/wire/wire_test_support.hpp"

namespace {

using namespace pressrig;
using Clock = std::chrono::steady_clock;

double thread_cpu_seconds() {
  rusage usage{};
  getrusage(RUSAGE_THREAD, &usage);
  return static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

struct StreamFigures {
  std::uint64_t samples = 0;
  double host_seconds = 0.0;
  double frame_seconds = 0.0;
  double cpu_seconds = 0.0;
  std::string failure;
};

StreamFigures stream(const std::string& kind, double speed, double frame_seconds, std::uint32_t window) {
  sim::SessionOptions session;
  session.specimen_model = "elastic";
  session.speed = speed;
  test::ListenerThread listener(kind, session);
  wire::WireOptions options;
  options.credit_window = window;
  wire::WirePress press(listener.connect(), options);
  press.configure({0.0762, 2.027e-3, 0.0});
  StreamFigures figures;
  if (auto status = press.activate({}); !status.ok()) {
    figures.failure = status.message;
    return figures;
  }
  frame::Segment hold;
  hold.kind = frame::SegmentKind::hold;
  hold.duration = frame_seconds;
  hold.stream_rate = 1000.0;
  press.queue(hold);
  press.start();
  const auto started = Clock::now();
  const double cpu_before = thread_cpu_seconds();
  PollResult polled;
  bool done = false;
  while (!done) {
    polled.samples.clear();
    polled.events.clear();
    press.poll(polled, std::chrono::milliseconds(200));
    if (!polled.status.ok()) {
      figures.failure = polled.status.message;
      break;
    }
    figures.samples += polled.samples.size();
    if (!polled.samples.empty()) figures.frame_seconds = polled.samples.back().time;
    for (const auto& event : polled.events) done |= event.kind == frame::FrameEventKind::segment_done;
  }
  figures.cpu_seconds = thread_cpu_seconds() - cpu_before;
  figures.host_seconds = std::chrono::duration<double>(Clock::now() - started).count();
  press.deactivate();
  return figures;
}

void round_trips(const std::string& kind) {
  sim::SessionOptions session;
  session.specimen_model = "elastic";
  test::ListenerThread listener(kind, session);
  wire::WirePress press(listener.connect());
  press.configure({0.0762, 2.027e-3, 0.0});
  std::vector<double> micros;
  for (int i = 0; i < 2000; ++i) {
    double frame_time = 0.0;
    const auto sent = Clock::now();
    if (!press.ping(frame_time).ok()) break;
    micros.push_back(std::chrono::duration<double, std::micro>(Clock::now() - sent).count());
  }
  std::sort(micros.begin(), micros.end());
  if (micros.empty()) return;
  std::printf("  %-4s PING round trip over %zu commands: p50 %.0f us, p99 %.0f us, max %.0f us\n",
              kind.c_str(), micros.size(), micros[micros.size() / 2], micros[micros.size() * 99 / 100],
              micros.back());
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::stod(argv[1]) : 3.0;
  std::printf("bench_wire: simulated frame (elastic specimen) served on a thread; host = WirePress\n");
  std::printf("1. sustained 1 kHz stream, frame paced in real time, %.1f s:\n", seconds);
  for (const std::string kind : {"tcp", "pty"}) {
    const StreamFigures f = stream(kind, 1.0, seconds, 1);
    std::printf(
        "  %-4s %llu samples in %.2f s host (%.0f /s), lost 0%s; driver thread CPU %.2f %% of a core\n",
        kind.c_str(), static_cast<unsigned long long>(f.samples), f.host_seconds,
        static_cast<double>(f.samples) / f.host_seconds,
        f.failure.empty() ? "" : (" FAILED: " + f.failure).c_str(), 100.0 * f.cpu_seconds / f.host_seconds);
  }
  std::printf("2. highest rate the link holds: virtual clock, 1 kHz frame stream, as fast as consumed:\n");
  for (const std::string kind : {"tcp", "pty"}) {
    for (const std::uint32_t window : {1u, 8u}) {
      const StreamFigures f = stream(kind, 0.0, 60.0, window);
      std::printf(
          "  %-4s window %u: %llu samples (%.0f s of frame time) in %.2f s: %.0f samples/s, lost 0%s; "
          "driver CPU %.0f %%\n",
          kind.c_str(), window, static_cast<unsigned long long>(f.samples), f.frame_seconds, f.host_seconds,
          static_cast<double>(f.samples) / f.host_seconds,
          f.failure.empty() ? "" : (" FAILED: " + f.failure).c_str(), 100.0 * f.cpu_seconds / f.host_seconds);
    }
  }
  std::printf("3. command round trip:\n");
  for (const std::string kind : {"tcp", "pty"}) round_trips(kind);
  return 0;
}
