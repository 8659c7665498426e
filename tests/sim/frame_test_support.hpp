// Helpers shared by the frame tests: the paper's cup geometry, frame construction and segment builders.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "sim/frame/simulated_frame.hpp"
#include "sim/specimen/specimen_factory.hpp"

namespace pressrig::sim::testing {

// Brujic et al.: 5.08 cm cup, 7.62 cm fill, 355 um beads.
frame::SpecimenGeometry paper_cup();

std::unique_ptr<SimulatedFrame> make_frame(const std::string& model = "elastic", std::uint64_t seed = 1,
                                           const FrameParameters& parameters = {},
                                           const std::map<std::string, double>& overrides = {});

struct Recording {
  std::vector<frame::Sample> samples;
  std::vector<frame::FrameEvent> events;

  std::vector<frame::FrameEvent> of_kind(frame::FrameEventKind kind) const;
  // Samples with until >= time > from.
  std::vector<frame::Sample> between(double from, double until) const;
};

void run_for(SimulatedFrame& frame, double seconds, Recording& recording);

frame::Segment ramp(frame::ControlMode mode, double target, double rate, double stream_rate = 100.0,
                    std::uint32_t tag = 1);
frame::Segment hold(frame::ControlMode mode, double duration, double stream_rate = 100.0, std::uint32_t tag = 2);
frame::Segment sine(frame::ControlMode mode, double mean, double amplitude, double frequency, std::uint64_t cycles,
                    double stream_rate = 1000.0, std::uint32_t tag = 3);

// Queues and starts the segments, failing the test if the frame rejects any.
void run_segments(SimulatedFrame& frame, const std::vector<frame::Segment>& segments);

}  // namespace pressrig::sim::testing
