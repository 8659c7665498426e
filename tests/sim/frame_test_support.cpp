#include "frame_test_support.hpp"

#include <gtest/gtest.h>

namespace pressrig::sim::testing {

frame::SpecimenGeometry paper_cup() { return {0.0762, 3.14159265358979 * 0.0254 * 0.0254, 355e-6}; }

std::unique_ptr<SimulatedFrame> make_frame(const std::string& model, std::uint64_t seed,
                                           const FrameParameters& parameters,
                                           const std::map<std::string, double>& overrides) {
  return std::make_unique<SimulatedFrame>(parameters, make_specimen(model, paper_cup(), overrides), seed);
}

std::vector<frame::FrameEvent> Recording::of_kind(frame::FrameEventKind kind) const {
  std::vector<frame::FrameEvent> found;
  for (const auto& event : events)
    if (event.kind == kind) found.push_back(event);
  return found;
}

std::vector<frame::Sample> Recording::between(double from, double until) const {
  std::vector<frame::Sample> found;
  for (const auto& sample : samples)
    if (sample.time > from && sample.time <= until) found.push_back(sample);
  return found;
}

void run_for(SimulatedFrame& frame, double seconds, Recording& recording) {
  frame.advance(frame.time() + seconds, recording.samples, recording.events);
}

frame::Segment ramp(frame::ControlMode mode, double target, double rate, double stream_rate, std::uint32_t tag) {
  frame::Segment segment;
  segment.kind = frame::SegmentKind::ramp;
  segment.mode = mode;
  segment.target = target;
  segment.rate = rate;
  segment.stream_rate = stream_rate;
  segment.tag = tag;
  return segment;
}

frame::Segment hold(frame::ControlMode mode, double duration, double stream_rate, std::uint32_t tag) {
  frame::Segment segment;
  segment.kind = frame::SegmentKind::hold;
  segment.mode = mode;
  segment.duration = duration;
  segment.stream_rate = stream_rate;
  segment.tag = tag;
  return segment;
}

frame::Segment sine(frame::ControlMode mode, double mean, double amplitude, double frequency, std::uint64_t cycles,
                    double stream_rate, std::uint32_t tag) {
  frame::Segment segment;
  segment.kind = frame::SegmentKind::sine;
  segment.mode = mode;
  segment.mean = mean;
  segment.amplitude = amplitude;
  segment.frequency = frequency;
  segment.cycles = cycles;
  segment.stream_rate = stream_rate;
  segment.tag = tag;
  return segment;
}

void run_segments(SimulatedFrame& frame, const std::vector<frame::Segment>& segments) {
  for (const auto& segment : segments) {
    const auto status = frame.queue(segment);
    ASSERT_TRUE(status.accepted) << status.reason;
  }
  const auto status = frame.start();
  ASSERT_TRUE(status.accepted) << status.reason;
}

}  // namespace pressrig::sim::testing
