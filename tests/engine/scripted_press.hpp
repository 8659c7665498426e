// ScriptedPress: a Press for engine tests that runs each queued segment as a straight line in time.
//
// Each segment lasts its `duration` (or 1 s when it has none), streams samples at its stream rate with the
// load given by `load_at(time)`, and ends with segment_done. Faults are injected at chosen frame times: a lost
// link, a frame fault event, a frame limit trip. It records every command it received, so tests can check the
// engine's safe ending. Single-threaded, as the Press contract says.
#pragma once

#include <atomic>
#include <chrono>
#include <cmath>
#include <deque>
#include <functional>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "drivers/press.hpp"

namespace pressrig::test {

class ScriptedPress : public Press {
 public:
  std::function<double(double)> load_at = [](double) { return 100.0; };
  double link_lost_at = INFINITY;
  double fault_at = INFINITY;
  double fault_lead = 0.0;  // s: the fault is stamped this far past the sample due, as a frame whose clock
                            // runs ahead of its stream stamps a watchdog hold
  double frame_limit_trip_at = INFINITY;
  // The frame stops the running segment on its own then (segment_done "stopped", its queue emptied, holding),
  // with a limit trip after it at the same instant when frame_stop_cause is set.
  double frame_stop_at = INFINITY;
  bool frame_stop_cause = false;
  double watchdog_at = INFINITY;              // the frame holds: it heard nothing from the host
  double stray_tag_at = INFINITY;             // from then on, samples carry a tag that was never queued
  std::uint32_t stray_tag = 4294967295u;      // ... this one (a queued stage's, out of turn, if set so)
  bool first_sample_keeps_last_tag = false;   // a segment's first sample tagged with the one before it
  double clock_back_at = INFINITY;            // the sample due then is stamped clock_back_by early
  double clock_back_by = 1.0;
  double stray_done_at = INFINITY;  // then a segment_done for stray_done_tag, out of turn
  std::uint32_t stray_done_tag = 0;
  std::uint32_t endless_tag = 4294967295u;    // a segment with this tag never ends (a frame deaf to it)
  bool late_stop = false;  // the frame ends its segment and starts the next queued one before it reads a stop
  double silent_at = INFINITY;  // from then on nothing is handed over, as a stalled link's
  // Host seconds of that silence after which the press fails the run itself ("stream stalled"), which it
  // also reports as self_supervised_silence().
  double stall_after = 0.0;
  std::uint32_t refused_tag = 4294967295u;    // QUEUE of a segment with this tag is refused
  PressStatusCode refusal = PressStatusCode::rejected;  // ... so (or link_lost: it got no answer)
  bool stop_fails = false;                    // STOP gets no answer (a link gone silent)
  bool hold_refused = false;                  // HOLD is refused (a frame that cannot hold where it is)
  std::vector<std::string> commands;          // "activate", "queue ramp 3", "start", "stop", ...
  std::vector<frame::Segment> queued;
  std::vector<frame::LimitDetector> detectors;

  void configure(const frame::SpecimenGeometry& geometry) override {
    geometry_ = geometry;
    commands.push_back("configure");
  }
  const frame::FrameIdentity& identity() const override { return identity_; }
  std::string description() const override { return "scripted test press"; }

  PressStatus activate(const std::vector<frame::LimitDetector>& limits) override {
    detectors = limits;
    commands.push_back("activate");
    active_ = true;
    return {};
  }
  PressStatus deactivate() override {
    commands.push_back("deactivate");
    active_ = false;
    return {};
  }
  PressStatus queue(const frame::Segment& segment) override {
    commands.push_back("queue " + frame::to_string(segment.kind) + " " + std::to_string(segment.tag));
    if (segment.tag == refused_tag) return {refusal, "scripted refusal"};
    queued.push_back(segment);
    pending_.push_back(segment);
    return {};
  }
  PressStatus start() override {
    commands.push_back("start");
    running_ = true;
    return {};
  }
  // Recorded only: the scripted segments run on their own clock (the pause tests run on the simulated press).
  PressStatus hold() override {
    commands.push_back("hold");
    if (hold_refused) return {PressStatusCode::rejected, "cannot hold (scripted)"};
    return {};
  }
  PressStatus resume() override {
    commands.push_back("resume");
    return {};
  }
  PressStatus stop() override {
    commands.push_back("stop");
    if (stop_fails) return {PressStatusCode::link_lost, "no reply to STOP (scripted)"};
    if (late_stop && !pending_.empty()) {
      stale_ = pending_.size();  // dropped at the next poll, after the events already under way
      return {};
    }
    pending_.clear();
    in_segment_ = false;
    return {};
  }
  PressStatus estop() override {
    commands.push_back("estop");
    return {};
  }

  double self_supervised_silence() const override { return stall_after; }
  void watch_abort(const std::atomic<bool>* requested) override { watched = requested; }
  const std::atomic<bool>* watched = nullptr;
  bool abort_watched_while_polled = false;

  void poll(PollResult& out, std::chrono::milliseconds wait) override {
    if (watched != nullptr) abort_watched_while_polled = true;
    if (time_ >= silent_at) {
      if (silence_began_ == std::chrono::steady_clock::time_point{})
        silence_began_ = std::chrono::steady_clock::now();
      if (stall_after > 0.0 &&
          std::chrono::steady_clock::now() - silence_began_ > std::chrono::duration<double>(stall_after)) {
        out.status = {PressStatusCode::link_lost, "stream stalled (scripted)"};
        return;
      }
      std::this_thread::sleep_for(std::min(wait, std::chrono::milliseconds(20)));
      return;
    }
    if (link_lost_) {
      out.status = {PressStatusCode::link_lost, "link lost at frame time (scripted)"};
      return;
    }
    if (stale_ > 0) {  // what the frame sent before the stop reached it: the next stage begun
      out.events.push_back(make_event(frame::FrameEventKind::segment_done));
      current_ = pending_.front();
      out.events.push_back(make_event(frame::FrameEventKind::segment_started));
      pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(stale_));
      stale_ = 0;
      in_segment_ = false;
    }
    const double until = time_ + 0.5;
    while (time_ < until) {
      if (!in_segment_) {
        if (pending_.empty() || !running_) {
          advance_idle(out, until);
          return;
        }
        current_ = pending_.front();
        pending_.pop_front();
        in_segment_ = true;
        segment_end_ = current_.tag == endless_tag
                           ? INFINITY
                           : time_ + (std::isfinite(current_.duration) ? current_.duration : 1.0);
        out.events.push_back(make_event(frame::FrameEventKind::segment_started));
        fresh_segment_ = true;
      }
      const double dt = 1.0 / current_.stream_rate;
      while (time_ < until && time_ < segment_end_ - 1e-12) {
        if (inject(out)) return;
        const bool old_tag = first_sample_keeps_last_tag && fresh_segment_ && previous_tag_.has_value();
        emit_sample(out, old_tag ? *previous_tag_ : current_.tag);
        fresh_segment_ = false;
        time_ += dt;
      }
      previous_tag_ = current_.tag;
      if (std::exchange(stopped_by_frame_, false)) {
        in_segment_ = false;
      } else if (time_ >= segment_end_ - 1e-12) {
        frame::FrameEvent done = make_event(frame::FrameEventKind::segment_done);
        done.segment_end = frame::SegmentEnd::duration;
        out.events.push_back(done);
        in_segment_ = false;
      }
    }
  }

 private:
  frame::FrameEvent make_event(frame::FrameEventKind kind) const {
    frame::FrameEvent event;
    event.kind = kind;
    event.time = time_;
    event.tag = current_.tag;
    return event;
  }

  void advance_idle(PollResult& out, double until) {
    while (time_ < until) {
      if (inject(out)) return;
      emit_sample(out, current_.tag);
      time_ += 0.01;
    }
  }

  bool inject(PollResult& out) {
    if (time_ >= link_lost_at) {
      link_lost_ = true;
      out.status = {PressStatusCode::link_lost, "link lost at frame time (scripted)"};
      return true;
    }
    if (time_ >= fault_at) {
      fault_at = INFINITY;
      frame::FrameEvent fault = make_event(frame::FrameEventKind::fault);
      fault.time += fault_lead;
      fault.message = "scripted amplifier fault";
      out.events.push_back(fault);
    }
    if (time_ >= watchdog_at) {
      watchdog_at = INFINITY;
      frame::FrameEvent held = make_event(frame::FrameEventKind::watchdog);
      held.message = "no line from the host for 2 s (timeout 2 s): holding";
      out.events.push_back(held);
    }
    if (time_ >= stray_done_at) {
      stray_done_at = INFINITY;
      frame::FrameEvent done = make_event(frame::FrameEventKind::segment_done);
      done.tag = stray_done_tag;
      done.segment_end = frame::SegmentEnd::duration;
      out.events.push_back(done);
    }
    if (time_ >= frame_stop_at && in_segment_) {
      frame_stop_at = INFINITY;
      frame::FrameEvent done = make_event(frame::FrameEventKind::segment_done);
      done.segment_end = frame::SegmentEnd::stopped;
      out.events.push_back(done);
      if (frame_stop_cause) {
        frame::FrameEvent trip = make_event(frame::FrameEventKind::limit_tripped);
        trip.limit_id = 2;
        trip.message = "position outside, action stop";
        out.events.push_back(trip);
      }
      pending_.clear();
      segment_end_ = time_;
      stopped_by_frame_ = true;
    }
    if (time_ >= frame_limit_trip_at) {
      frame_limit_trip_at = INFINITY;
      frame::FrameEvent trip = make_event(frame::FrameEventKind::limit_tripped);
      trip.limit_id = 1;
      trip.value = load_at(time_);
      trip.message = "load";
      out.events.push_back(trip);
    }
    return false;
  }

  void emit_sample(PollResult& out, std::uint32_t tag) {
    frame::Sample sample;
    sample.sequence = sequence_++;
    sample.time = time_;
    if (time_ >= clock_back_at) {
      sample.time -= clock_back_by;
      clock_back_at = INFINITY;
    }
    sample.load = load_at(time_);
    sample.position = 1e-4 * time_;
    sample.strain = sample.position / (geometry_.height > 0 ? geometry_.height : 1.0);
    sample.tag = time_ >= stray_tag_at ? stray_tag : tag;
    out.samples.push_back(sample);
  }

  frame::FrameIdentity identity_{"test", "scripted", "0", "0", 1e5, 0.1, 0.01, 1000, 1000};
  frame::SpecimenGeometry geometry_;
  std::deque<frame::Segment> pending_;
  frame::Segment current_;
  bool in_segment_ = false;
  std::size_t stale_ = 0;  // queued segments a late stop still has to drop
  bool running_ = false;
  bool active_ = false;
  bool link_lost_ = false;
  std::chrono::steady_clock::time_point silence_began_{};
  double time_ = 0.0;
  double segment_end_ = 0.0;
  std::uint64_t sequence_ = 0;
  bool fresh_segment_ = false;                 // the segment's first sample is still to come
  bool stopped_by_frame_ = false;              // frame_stop_at ended the running segment
  std::optional<std::uint32_t> previous_tag_;  // the tag of the segment before the one running
};

}  // namespace pressrig::test
