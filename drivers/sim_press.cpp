#include "drivers/sim_press.hpp"

#include <algorithm>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "sim/frame/simulated_frame.hpp"
#include "sim/specimen/specimen_factory.hpp"

namespace pressrig {

namespace {

PressStatus from_frame(const sim::FrameStatus& status) {
  if (status) return PressStatus::success();
  return {PressStatusCode::rejected, status.reason};
}

}  // namespace

SimPress::SimPress(SimPressOptions options) : options_(std::move(options)) {
  if (options_.speed < 0.0 || options_.slice <= 0.0)
    throw PressError("SimPress: speed must be >= 0 (0 = as fast as it computes) and slice > 0");
}

SimPress::~SimPress() = default;

void SimPress::configure(const frame::SpecimenGeometry& specimen) {
  if (state_ == State::active) throw PressError("SimPress: configure() while active");
  try {
    auto model = sim::make_specimen(options_.specimen_model, specimen, options_.specimen_parameters);
    frame_ = std::make_unique<sim::SimulatedFrame>(sim::FrameParameters{}, std::move(model), options_.seed);
  } catch (const std::invalid_argument& error) {
    throw PressError(std::string("SimPress: ") + error.what());
  }
  identity_ = frame_->identity();
  state_ = State::configured;
}

std::string SimPress::description() const {
  std::ostringstream text;
  text << "simulated press (" << options_.specimen_model << " specimen, seed " << options_.seed << ", ";
  if (options_.speed == 0.0)
    text << "max speed)";
  else
    text << options_.speed << "x real time)";
  return text.str();
}

PressStatus SimPress::require_active() const {
  if (state_ != State::active) return {PressStatusCode::not_active, "the simulated press is not active"};
  return PressStatus::success();
}

PressStatus SimPress::activate(const std::vector<frame::LimitDetector>& limits) {
  if (state_ == State::unconfigured) return {PressStatusCode::not_active, "activate() before configure()"};
  PressStatus status = from_frame(frame_->activate(limits));
  if (status.ok()) {
    state_ = State::active;
    activated_at_ = std::chrono::steady_clock::now();
  }
  return status;
}

PressStatus SimPress::deactivate() {
  if (state_ != State::active) return PressStatus::success();
  state_ = State::configured;
  return from_frame(frame_->deactivate());
}

PressStatus SimPress::queue(const frame::Segment& segment) {
  if (auto status = require_active(); !status.ok()) return status;
  return from_frame(frame_->queue(segment));
}

PressStatus SimPress::start() {
  if (auto status = require_active(); !status.ok()) return status;
  return from_frame(frame_->start());
}

PressStatus SimPress::hold() {
  if (auto status = require_active(); !status.ok()) return status;
  return from_frame(frame_->hold());
}

PressStatus SimPress::resume() {
  if (auto status = require_active(); !status.ok()) return status;
  return from_frame(frame_->resume());
}

PressStatus SimPress::stop() {
  if (auto status = require_active(); !status.ok()) return status;
  return from_frame(frame_->stop());
}

PressStatus SimPress::estop() {
  if (auto status = require_active(); !status.ok()) return status;
  return from_frame(frame_->estop());
}

void SimPress::poll(PollResult& out, std::chrono::milliseconds max_wait) {
  if (auto status = require_active(); !status.ok()) {
    out.status = status;
    return;
  }
  double until = frame_->time() + options_.slice;
  if (options_.speed > 0.0) {
    // Paced: the frame may run only as far as the host clock allows; wait (at most max_wait) for a slice.
    const auto due_at = activated_at_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                            std::chrono::duration<double>(until / options_.speed));
    const auto give_up = std::chrono::steady_clock::now() + max_wait;
    std::this_thread::sleep_until(std::min(due_at, give_up));
    const double host_elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - activated_at_).count();
    until = std::min(until, host_elapsed * options_.speed);
    if (until <= frame_->time()) return;
  }
  frame_->advance(until, out.samples, out.events);
}

}  // namespace pressrig
