// SimPress: the simulated press in-process, behind the same Press interface as a real frame.
//
// It owns a sim::SimulatedFrame (servo, frame and specimen model) and advances the frame's virtual clock inside
// poll(): at `max` speed by a fixed slice of frame time per poll, as fast as it computes; paced, by as much frame
// time as `speed` times the host time elapsed since activation. The frame is the same one the wire server
// exposes, so the same seed and the same commands give the same samples either way.
//
// Lifecycle and threading: as Press (drivers/press.hpp). configure() builds the specimen model from the geometry
// the host sends and throws PressError for an unknown model or parameter.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "drivers/press.hpp"

namespace pressrig::sim {
class SimulatedFrame;
}

namespace pressrig {

struct SimPressOptions {
  std::string specimen_model = "granular";
  std::map<std::string, double> specimen_parameters;  // overrides of the model's defaults, SI
  std::uint64_t seed = 1;
  double speed = 0.0;        // frame seconds per host second; 0 = as fast as it computes
  double slice = 0.1;        // s of frame time advanced per poll at full speed
};

class SimPress : public Press {
 public:
  explicit SimPress(SimPressOptions options);
  ~SimPress() override;

  void configure(const frame::SpecimenGeometry& specimen) override;
  const frame::FrameIdentity& identity() const override { return identity_; }
  std::string description() const override;

  PressStatus activate(const std::vector<frame::LimitDetector>& limits) override;
  PressStatus deactivate() override;
  PressStatus queue(const frame::Segment& segment) override;
  PressStatus start() override;
  PressStatus hold() override;
  PressStatus resume() override;
  bool runs_as_fast_as_polled() const override { return options_.speed == 0.0; }
  PressStatus stop() override;
  PressStatus estop() override;
  void poll(PollResult& out, std::chrono::milliseconds max_wait) override;

 private:
  enum class State { unconfigured, configured, active };
  PressStatus require_active() const;

  SimPressOptions options_;
  std::unique_ptr<sim::SimulatedFrame> frame_;
  frame::FrameIdentity identity_;
  State state_ = State::unconfigured;
  std::chrono::steady_clock::time_point activated_at_;
};

}  // namespace pressrig
