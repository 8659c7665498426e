#include "engine/logged_press.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
#include <sstream>
#include <utility>

namespace pressrig::engine {

namespace {

std::string number(double value) {
  std::ostringstream text;
  text.precision(6);
  text << value;
  return text.str();
}

}  // namespace

std::string describe(const frame::Segment& segment) {
  const std::string unit = frame::si_unit(segment.mode);
  std::string text = to_string(segment.kind) + " " + to_string(segment.mode);
  if (segment.kind == frame::SegmentKind::sine) {
    text += " " + number(segment.mean) + " +- " + number(segment.amplitude) + " " + unit + " at " +
            number(segment.frequency) + " Hz";
    if (segment.cycles > 0) text += " for " + std::to_string(segment.cycles) + " cycles";
  } else if (segment.kind != frame::SegmentKind::hold) {
    if (std::isfinite(segment.target))
      text += (segment.target_is_relative ? " by " : " to ") + number(segment.target) + " " + unit;
    if (std::isfinite(segment.rate)) text += " at " + number(segment.rate) + " " + unit + "/s";
  }
  if (std::isfinite(segment.duration)) text += " for " + number(segment.duration) + " s";
  for (std::size_t i = 0; i < segment.until.size(); ++i) {
    const frame::ChannelCondition& condition = segment.until[i];
    text += (i == 0 ? " until " : " or ") + to_string(condition.channel) +
            (condition.comparison == frame::Comparison::greater_equal ? " >= " : " <= ") +
            number(condition.threshold) + " " + frame::si_unit(condition.channel);
  }
  return text + ", streamed at " + number(segment.stream_rate) + " Hz (tag " + std::to_string(segment.tag) +
         ")";
}

std::string describe(const frame::LimitDetector& detector) {
  return "detector " + std::to_string(detector.id) + ": " + to_string(detector.channel) + " outside [" +
         number(detector.lower) + ", " + number(detector.upper) + "] " + frame::si_unit(detector.channel) +
         ": " + to_string(detector.action);
}

LoggedPress::LoggedPress(std::unique_ptr<Press> press, std::shared_ptr<spdlog::logger> logger)
    : press_(std::move(press)), logger_(std::move(logger)) {
  if (!press_) throw PressError("LoggedPress: no press");
  if (!logger_) logger_ = spdlog::default_logger();
}

PressStatus LoggedPress::logged(const std::string& command, PressStatus status) const {
  if (status.ok())
    logger_->debug("press: {}: ok", command);
  else
    logger_->debug("press: {}: {} ({})", command, status.message, to_string(status.code));
  return status;
}

void LoggedPress::configure(const frame::SpecimenGeometry& specimen) {
  logger_->debug("press: configure: specimen height {} m, area {} m^2, grain diameter {} m",
                 number(specimen.height), number(specimen.area), number(specimen.grain_diameter));
  try {
    press_->configure(specimen);
  } catch (const PressError& error) {
    logger_->debug("press: configure: {}", error.what());
    throw;
  }
  logger_->debug("press: configure: ok, {}", press_->description());
}

PressStatus LoggedPress::activate(const std::vector<frame::LimitDetector>& limits) {
  for (const frame::LimitDetector& detector : limits)
    logger_->debug("press: activate with {}", describe(detector));
  return logged("activate (" + std::to_string(limits.size()) + " limit detectors)", press_->activate(limits));
}

PressStatus LoggedPress::deactivate() {
  return logged("deactivate", press_->deactivate());
}

PressStatus LoggedPress::queue(const frame::Segment& segment) {
  return logged("queue " + describe(segment), press_->queue(segment));
}

PressStatus LoggedPress::start() {
  return logged("start", press_->start());
}
PressStatus LoggedPress::hold() {
  return logged("hold", press_->hold());
}
PressStatus LoggedPress::resume() {
  return logged("resume", press_->resume());
}
PressStatus LoggedPress::stop() {
  return logged("stop", press_->stop());
}
PressStatus LoggedPress::estop() {
  return logged("estop", press_->estop());
}

void LoggedPress::poll(PollResult& out, std::chrono::milliseconds max_wait) {
  const std::size_t events_before = out.events.size(), notes_before = out.notes.size();
  const bool ok_before = out.status.ok();
  press_->poll(out, max_wait);
  for (std::size_t i = events_before; i < out.events.size(); ++i) {
    const frame::FrameEvent& event = out.events[i];
    std::string text = to_string(event.kind) + " at frame time " + number(event.time) + " s, tag " +
                       std::to_string(event.tag);
    if (event.kind == frame::FrameEventKind::segment_done) text += ", " + to_string(event.segment_end);
    if (event.kind == frame::FrameEventKind::limit_tripped)
      text += ", detector " + std::to_string(event.limit_id) + " at " + number(event.value);
    if (!event.message.empty()) text += ": " + event.message;
    logger_->debug("press: event {}", text);
  }
  for (std::size_t i = notes_before; i < out.notes.size(); ++i)
    logger_->debug("press: note at frame time {} s: {}", number(out.notes[i].time), out.notes[i].message);
  if (ok_before && !out.status.ok())
    logger_->debug("press: poll: {} ({})", out.status.message, to_string(out.status.code));
}

}  // namespace pressrig::engine
