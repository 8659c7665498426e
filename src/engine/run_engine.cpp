#include "engine/run_engine.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <optional>
#include <sstream>
#include <thread>
#include <utility>

#include "engine/acquisition_filter.hpp"
#include "engine/limit_supervisor.hpp"
#include "engine/progress_estimate.hpp"
#include "protocol/display.hpp"

namespace pressrig::engine {

namespace {

// (A QUEUE that got no answer is no refusal: the frame paused, or this host, had said nothing either way.)
std::string refused_stage_text(const protocol::PlannedStage& stage, const PressStatus& refusal) {
  return "stage " + stage.name + " (" + stage.source_place + ": " + stage.source_pointer + ") " +
         (refusal.code == PressStatusCode::rejected ? "was refused by the press: "
                                                    : "could not be queued: ") +
         refusal.message;
}

}  // namespace

using record::EndStatus;
using record::EventKind;

RunEngine::RunEngine(const protocol::StagePlan& plan, Press& press, std::shared_ptr<spdlog::logger> logger,
                     EngineOptions options)
    : plan_(plan), press_(press), logger_(std::move(logger)), options_(options) {
  if (!logger_) logger_ = spdlog::default_logger();
}

// One execution of the plan: the state that lives only while run() runs.
class RunEngine::Session {
 public:
  Session(const RunEngine& engine, const std::atomic<bool>& abort_requested,
          const std::atomic<bool>* pause_requested)
      : engine_(engine),
        plan_(engine.plan_),
        press_(engine.press_),
        log_(*engine.logger_),
        abort_requested_(abort_requested),
        pause_requested_(pause_requested),
        supervisor_(plan_.limits) {}

  RunOutcome run() {
    // An operator who interrupted before anything moved (while the file was created) gets nothing moved.
    if (abort_requested_.load()) {
      outcome_.status = EndStatus::aborted;
      outcome_.message = engine_.armed_
                             ? "operator abort before the run started: the press was deactivated"
                             : "operator abort before the run started: the press was not activated";
      if (engine_.armed_) press_.deactivate();
      emit(EventKind::abort, 0.0, -1, outcome_.message);
      return outcome_;
    }
    if (!engine_.armed_) {
      const PressStatus activated = press_.activate(supervisor_.frame_detectors());
      if (!activated.ok()) return fail_before_start("the press did not activate: " + activated.message);
    }
    emit(EventKind::run_start, 0.0, -1, "run started: " + plan_.name + " on " + press_.description());

    if (!engine_.armed_)
      for (const protocol::PlannedStage& stage : plan_.stages)
        if (const PressStatus queued = press_.queue(stage.segment); !queued.ok())
          return fail_before_start(refused_stage_text(stage, queued));
    if (const PressStatus started = press_.start(); !started.ok())
      return fail_before_start("the press did not start: " + started.message);

    last_sample_host_time_ = std::chrono::steady_clock::now();
    PollResult polled;
    while (phase_ != Phase::finished) {
      polled.samples.clear();
      polled.events.clear();
      polled.notes.clear();
      polled.status = PressStatus::success();
      press_.poll(polled, engine_.options_.poll_wait);
      for (const PressNote& note : polled.notes) {  // before the samples that follow it
        log_.warn("{}: {}", press_.description(), note.message);
        emit(EventKind::press_event, note.time, static_cast<std::int32_t>(current_stage_),
             "press: " + note.message);
      }
      dispatch(polled);
      judge_unasked_stop();
      if (phase_ == Phase::finished) break;
      if (!polled.status.ok()) {
        // The driver's message says what and when ("link lost at frame time 3.9 s"); the code is only a fallback.
        fail("the press failed: " +
             (polled.status.message.empty() ? to_string(polled.status.code) : polled.status.message));
        break;
      }
      watch_link(polled);
      watch_unload();
      if (phase_ == Phase::running && abort_requested_.load())
        begin_safe_ending(EndStatus::aborted, EventKind::abort, "operator abort: ending safely");
      follow_pause_request();
      act_on_observer_exception();
      if (phase_ == Phase::running)
        if (const std::string failed = observer_failure(); !failed.empty())
          begin_safe_ending(EndStatus::failed, EventKind::error, failed + "; ending safely");
      publish_progress();
      // A held press that runs as fast as it is polled (the simulated one at full speed) would pass hours of
      // holding in seconds, every one of them recorded: paced, it holds in about real time.
      if (paused_ && press_.runs_as_fast_as_polled())
        std::this_thread::sleep_for(engine_.options_.paused_poll_interval);
    }
    // A thinned or log-spaced last stage ends on the sample of its end's own instant, which came after the
    // stage's end event and so was not yet kept.
    flush_unkept_tail();
    act_on_observer_exception();

    if (const PressStatus deactivated = press_.deactivate(); !deactivated.ok())
      record_press_failure("deactivate", deactivated, -1);
    // Not before the events it closes: a stage's end can come after the last sample handed over.
    emit(EventKind::run_end, std::max(outcome_.frame_time, last_event_time_), -1,
         record::to_string(outcome_.status) + ": " + outcome_.message);
    return outcome_;
  }

 private:
  enum class Phase { running, unloading, finished };

  RunOutcome fail_before_start(std::string reason) {
    outcome_.status = EndStatus::failed;
    outcome_.message = std::move(reason);
    emit(EventKind::error, 0.0, -1, outcome_.message);
    press_.deactivate();
    return outcome_;
  }

  // Samples and events of one poll, merged in frame-time order; an event goes before samples of the same time,
  // so a stage has begun before its first sample is filtered.
  void dispatch(const PollResult& polled) {
    std::size_t s = 0, e = 0;
    while (s < polled.samples.size() || e < polled.events.size()) {
      const bool event_next =
          e < polled.events.size() && (s >= polled.samples.size() || polled.events[e].time <= polled.samples[s].time);
      // What the frame streamed after the protocol's last stage was done belongs to no stage: it would
      // lengthen that stage in the file past its end. (The sample of the end's own instant is kept.)
      if (!event_next && last_stage_end_ && polled.samples[s].time > *last_stage_end_) {
        ++s;  // the poll's later events (a fault, an e-stop) are still the run's
        continue;
      }
      if (event_next)
        handle_event(polled.events[e++]);
      else
        handle_sample(polled.samples[s++]);
    }
  }

  void handle_sample(const frame::Sample& sample) {
    // After a sample the run cannot trust, the rest of the press's poll is no measurement either.
    if (distrusted_) return;
    const record::RecordedSample converted = converted_sample(sample);
    // A NaN passes every limit comparison, and an unload needs the load the frame can no longer report: a
    // measurement that is not a number ends the run where the frame stands, kept in the file as evidence.
    if (const char* broken = non_finite_channel(sample)) {
      distrust(std::string("the press reported a non-finite ") + broken + " in sample " +
                   std::to_string(sample.sequence) + ": its measurements can no longer be trusted",
               &converted);
      return;
    }
    // The frame's timestamps are the only clock a run follows (stage spans, log-spaced sampling, the file):
    // one that runs backwards cannot be followed.
    if (sample.time < outcome_.frame_time) {
      std::ostringstream what;
      what.precision(10);
      what << "the press's clock went backwards: sample " << sample.sequence << " at " << sample.time
           << " s, after one at " << outcome_.frame_time << " s";
      distrust(what.str(), nullptr);
      return;
    }
    // A tag the engine never queued (the stages are 0 .. n-1, and the safe ending n once it has begun) is a
    // frame that has lost track of its queue: what it measures can no longer be tied to a stage.
    const std::uint32_t safe_ending = engine_.safe_ending_tag();
    if (sample.tag > safe_ending || (sample.tag == safe_ending && phase_ == Phase::running)) {
      distrust("the press sent sample " + std::to_string(sample.sequence) + " with segment tag " +
                   std::to_string(sample.tag) + ", which was never queued (the stages are tags 0 to " +
                   std::to_string(safe_ending - 1) + ", a safe ending " + std::to_string(safe_ending) + ")",
               nullptr);
      return;
    }
    // Nor may a sample move the run on by more than the next stage (current_stage_ + 1 wraps to 0 before the
    // first): a press that tagged a sample with the last stage's tag mid-run, then said that stage was done,
    // ended a 7-stage run "completed" after 1.45 s.
    const bool this_or_next = sample.tag == current_stage_ || sample.tag == current_stage_ + 1;
    // (A frame may tag the sample of a stage's first instant with the stage that ended there, the one before
    // it or, for the safe ending, the one the stop cut short: the segment's start, an event, is handled
    // before the samples of its time. That sample is the ended stage's.)
    const bool end_of_last = previous_stage_ != std::numeric_limits<std::uint32_t>::max() &&
                             sample.tag == previous_stage_ && sample.time <= stage_start_time_;
    if (!this_or_next && !end_of_last && !(sample.tag == safe_ending && phase_ != Phase::running)) {
      distrust("the press sent sample " + std::to_string(sample.sequence) + " with segment tag " +
                   std::to_string(sample.tag) + " while segment " + stage_tag_text(current_stage_) +
                   " ran (stages run in order, one after another)",
               nullptr);
      return;
    }
    ++outcome_.samples_streamed;
    outcome_.frame_time = sample.time;
    last_sample_ = sample;
    if (sample.tag != current_stage_ && !end_of_last) begin_stage(sample.tag, sample.time);

    if (phase_ == Phase::running) {
      if (auto trip = supervisor_.check(sample))
        begin_safe_ending(EndStatus::limit_tripped, EventKind::limit_trip, "software limit: " + trip->what);
    }
    if (end_of_last) {  // kept as the ended stage's last; the new stage's sampling starts with its own
      keep(converted);
      return;
    }
    if (!filter_.keep(sample.time)) {
      // A thinned stage still ends on its last sample, so its span in the file is the stage's span.
      unkept_tail_ = converted;
      return;
    }
    unkept_tail_.reset();
    keep(converted);
  }

  record::RecordedSample converted_sample(const frame::Sample& sample) const {
    record::RecordedSample converted;
    converted.time = sample.time;
    converted.position = sample.position;
    converted.load = sample.load;
    converted.stress = area_ > 0.0 ? sample.load / area_ : 0.0;
    converted.strain = sample.strain;
    converted.setpoint = sample.setpoint;
    converted.stage = sample.tag;
    converted.sequence = sample.sequence;
    return converted;
  }

  // Ends the run on a sample it cannot trust: the last good sample of a thinned stage is kept, then
  // `evidence` (the broken sample itself, when its tag and clock still place it), and nothing after it.
  void distrust(std::string reason, const record::RecordedSample* evidence) {
    distrusted_ = true;
    flush_unkept_tail();
    if (evidence && evidence->stage == current_stage_) keep(*evidence);
    fail(std::move(reason));
  }

  static const char* non_finite_channel(const frame::Sample& sample) {
    if (!std::isfinite(sample.time)) return "time";
    if (!std::isfinite(sample.load)) return "load";
    if (!std::isfinite(sample.position)) return "position";
    if (!std::isfinite(sample.strain)) return "strain";
    return nullptr;
  }

  void keep(const record::RecordedSample& sample) {
    ++outcome_.samples_kept;
    notify([&](RunObserver& o) { o.on_sample(sample); });
  }

  void flush_unkept_tail() {
    if (!unkept_tail_) return;
    const record::RecordedSample tail = *unkept_tail_;
    unkept_tail_.reset();
    keep(tail);
  }

  static std::string stage_tag_text(std::uint32_t tag) {
    return tag == std::numeric_limits<std::uint32_t>::max() ? "none" : std::to_string(tag);
  }

  // A segment's start or end that is not the next one queued, or not the one running, is a frame that has
  // lost track of its queue (or a press that would end the run by saying its last stage is done).
  std::string out_of_order(const frame::FrameEvent& event) const {
    const std::uint32_t safe_ending = engine_.safe_ending_tag();
    const std::uint32_t tag = event.tag;
    const bool unloading = phase_ == Phase::unloading;
    std::string what;
    if (event.kind == frame::FrameEventKind::segment_started) {
      // (while unloading, the next stage too: the frame may have started it before it read the stop)
      const bool next_stage = tag < safe_ending && (tag == current_stage_ || tag == current_stage_ + 1);
      if (unloading ? tag != safe_ending && !next_stage : !next_stage)
        what = "started segment " + std::to_string(tag);
    } else if (tag != current_stage_) {
      what = "ended segment " + std::to_string(tag);
    }
    if (what.empty()) return what;
    return "the press reported it " + what + " while segment " + stage_tag_text(current_stage_) +
           " ran (the stages are tags 0 to " + std::to_string(safe_ending - 1) +
           ", run in order, a safe ending " + std::to_string(safe_ending) + ")";
  }

  void handle_event(const frame::FrameEvent& event) {
    using frame::FrameEventKind;
    if ((event.kind == FrameEventKind::segment_started || event.kind == FrameEventKind::segment_done) &&
        phase_ != Phase::finished)
      if (const std::string wrong = out_of_order(event); !wrong.empty()) {
        distrust(wrong, nullptr);
        return;
      }
    switch (event.kind) {
      case FrameEventKind::segment_started:
        begin_stage(event.tag, event.time);
        emit(EventKind::stage_start, event.time, static_cast<std::int32_t>(event.tag), stage_label(event.tag));
        break;
      case FrameEventKind::segment_done: {
        if (event.tag == current_stage_) flush_unkept_tail();
        emit(EventKind::stage_end, event.time, static_cast<std::int32_t>(event.tag),
             stage_label(event.tag) + " ended: " + to_string(event.segment_end));
        if (event.tag == engine_.safe_ending_tag() && phase_ == Phase::unloading) {
          phase_ = Phase::finished;  // what follows shows the unloaded specimen: kept
        } else if (phase_ == Phase::running && event.segment_end == frame::SegmentEnd::stopped) {
          // Stopped by the frame, not by this host (which stops only once the run ends): not a stage done.
          // Its cause may come with it, in any order (see judge_unasked_stop).
          if (!unasked_stop_) unasked_stop_ = event;
        } else if (phase_ == Phase::running && event.tag < plan_.stages.size()) {
          outcome_.stages_completed = event.tag + 1;
          if (event.tag + 1 == plan_.stages.size()) {
            outcome_.status = EndStatus::completed;
            outcome_.message = "all " + std::to_string(plan_.stages.size()) + " stages completed";
            phase_ = Phase::finished;
            last_stage_end_ = event.time;
          }
        }
        break;
      }
      case FrameEventKind::queue_empty:
        break;
      case FrameEventKind::limit_tripped:
        begin_safe_ending(EndStatus::limit_tripped, EventKind::limit_trip,
                          "frame limit detector " + std::to_string(event.limit_id) + " tripped" +
                              (event.message.empty() ? "" : ": " + event.message),
                          event.time);
        break;
      case FrameEventKind::specimen_break:
        begin_safe_ending(EndStatus::failed, EventKind::press_event,
                          "specimen break" + (event.message.empty() ? "" : ": " + event.message), event.time);
        break;
      case FrameEventKind::watchdog: {
        // The frame held because it heard nothing from this host for a while (a stalled host, a paused
        // process). The event itself shows the link carries again, so the specimen is unloaded, not left
        // loaded where the frame held it; if the frame refuses, the safe ending says so and fails. Held
        // during the safe ending, the unload would wait for ever: that ends the run at once.
        const std::string what =
            "the frame reported watchdog" + (event.message.empty() ? "" : ": " + event.message);
        if (phase_ == Phase::running) {
          begin_safe_ending(EndStatus::failed, EventKind::press_event, what, event.time);
        } else {
          emit(EventKind::press_event, event.time, static_cast<std::int32_t>(event.tag), what);
          fail(what + ", during the safe ending: the unload was held");
        }
        break;
      }
      case FrameEventKind::estop:
      case FrameEventKind::fault:
        emit(EventKind::press_event, event.time, static_cast<std::int32_t>(event.tag),
             to_string(event.kind) + (event.message.empty() ? "" : ": " + event.message));
        fail("the frame reported " + to_string(event.kind) + (event.message.empty() ? "" : ": " + event.message));
        break;
    }
  }

  // A frame that stops a stage on its own (its queue emptied, the actuator held) with no limit trip, break,
  // watchdog, e-stop or fault among the events of the same poll, which would have ended the run through
  // their own path: the run cannot go on (the rest of the queue is gone), and the specimen may be loaded.
  // Counted as a stage done, it ended a run "completed" with the frame's own trip after it unheeded.
  void judge_unasked_stop() {
    if (!unasked_stop_) return;
    const frame::FrameEvent stopped = *std::exchange(unasked_stop_, std::nullopt);
    if (phase_ != Phase::running) return;  // its cause came with it
    std::ostringstream what;
    what.precision(10);
    what << "the press stopped " << stage_label(stopped.tag) << " on its own at frame time " << stopped.time
         << " s, reporting no cause (no limit trip, e-stop or fault)";
    begin_safe_ending(EndStatus::failed, EventKind::press_event, what.str(), stopped.time);
  }

  void begin_stage(std::uint32_t tag, double time) {
    if (tag == current_stage_) return;
    flush_unkept_tail();
    previous_stage_ = current_stage_;
    current_stage_ = tag;
    stage_start_time_ = time;
    stage_paused_for_ = 0.0;
    // A HOLD that reached the frame after it had begun this stage holds this one, from its start.
    if (paused_) paused_at_ = std::max(paused_at_, time);
    protocol::Acquisition acquisition;  // the safe ending keeps every sample
    if (tag < plan_.stages.size()) acquisition = plan_.stages[tag].acquisition;
    filter_.begin_stage(acquisition, time);
  }

  // Stop what runs, then retract until the load is near zero; the same path for a limit trip and an abort.
  // `when`: the frame time of the cause (a frame's event carries its own); NaN: the last sample's.
  void begin_safe_ending(EndStatus status, EventKind kind, std::string reason, double when = std::nan("")) {
    if (phase_ != Phase::running) {
      // A second cause (the frame's own detector tripping while the stop was on its way) changes nothing,
      // but the file says it happened: the frame then unloads on its own, in load control.
      emit(kind, std::isfinite(when) ? when : outcome_.frame_time, static_cast<std::int32_t>(current_stage_),
           reason + " (after the run had begun to end: " + outcome_.message + ")");
      return;
    }
    outcome_.status = status;
    outcome_.message = std::move(reason);
    // The stop empties the queue the pause held, and the unload is not held: the run is no longer paused
    // (it had shown PAUSED through the unload, polled at the pause's pace).
    paused_ = false;
    log_.warn("RunEngine: {}", outcome_.message);
    emit(kind, std::isfinite(when) ? when : outcome_.frame_time, static_cast<std::int32_t>(current_stage_),
         outcome_.message);

    if (const PressStatus stopped = press_.stop(); !stopped.ok()) {
      fail("could not stop the frame: " + stopped.message, false);  // a second STOP waits as long again
      return;
    }
    frame::Segment unload;
    unload.kind = frame::SegmentKind::ramp;
    unload.mode = frame::ControlMode::position;
    unload.target = -(std::abs(last_sample_.position) + 1e-3);  // back past the zero the frame started from
    unload.target_is_relative = true;
    unload.rate = engine_.options_.unload_rate;
    unload.duration = engine_.options_.unload_timeout;
    unload.until.push_back({frame::Channel::load, frame::Comparison::less_equal, unload_threshold()});
    unload.stream_rate = 100.0;
    unload.tag = engine_.safe_ending_tag();
    const PressStatus queued = press_.queue(unload);
    const PressStatus started = queued.ok() ? press_.start() : queued;
    if (!started.ok()) {
      fail("could not unload: " + started.message);
      return;
    }
    phase_ = Phase::unloading;  // the frame's segment_started event records the unload's start
    unload_began_ = outcome_.frame_time;
  }

  double unload_threshold() const {
    if (engine_.options_.unload_load > 0.0) return engine_.options_.unload_load;
    const double max_load = plan_.limits.max_load;
    return std::max(5.0, std::isfinite(max_load) && max_load > 0.0 ? 1e-4 * max_load : 0.0);
  }

  void fail(std::string reason, bool stop_the_frame = true) {
    if (phase_ == Phase::finished) return;
    // The last sample of a thinned stage goes to the file before the error that ends it, as at a stage's end.
    flush_unkept_tail();
    // Keep the first reason: a limit trip that then loses the link is still, first, a limit trip.
    if (phase_ == Phase::running || outcome_.message.empty()) outcome_.message = std::move(reason);
    else outcome_.message += "; then " + reason;
    outcome_.status = EndStatus::failed;
    log_.error("RunEngine: {}", outcome_.message);
    // Not before an event it follows: the frame may have reported one (a watchdog hold) past its last sample.
    emit(EventKind::error, std::max(outcome_.frame_time, last_event_time_),
         static_cast<std::int32_t>(current_stage_), outcome_.message);
    // A STOP that got no answer is in the file too: whoever reads it must know the frame may not have stopped
    // (only the DEACTIVATE's failure after it had been recorded).
    if (stop_the_frame)
      if (const PressStatus stopped = press_.stop(); !stopped.ok())
        record_press_failure("stop", stopped, static_cast<std::int32_t>(current_stage_));
    phase_ = Phase::finished;
  }

  // A command that failed once the run was ending, when nothing more can be done about it: logged, and kept
  // in the file as a press event, since the frame may not have done it.
  void record_press_failure(const char* command, const PressStatus& status, std::int32_t stage) {
    log_.warn("RunEngine: {} failed: {}", command, status.message);
    emit(EventKind::press_event, std::max(outcome_.frame_time, last_event_time_), stage,
         std::string("press: ") + command + " failed: " + status.message);
  }

  void watch_link(const PollResult& polled) {
    const auto now = std::chrono::steady_clock::now();
    if (!polled.samples.empty()) {
      last_sample_host_time_ = now;
      return;
    }
    const double silent = std::chrono::duration<double>(now - last_sample_host_time_).count();
    // A press that judges its own link (a stall timeout, a reconnection window) is given that long first: its
    // failure names the cause and hands over the samples it holds.
    if (silent > engine_.options_.link_silence_timeout + press_.self_supervised_silence()) {
      char shown[32];
      std::snprintf(shown, sizeof shown, "%.3g", silent);
      fail(std::string("no sample from the press for ") + shown + " s");
    }
  }

  // The unload segment carries its own time limit, but the frame enforces it: one that neither ends the
  // unload nor says so would keep this host (and its file) going for ever, deaf to the operator, whose
  // interrupts only ask for the safe ending already under way.
  void watch_unload() {
    if (phase_ != Phase::unloading) return;
    const double allowed = 1.1 * engine_.options_.unload_timeout + 5.0;
    if (outcome_.frame_time - unload_began_ > allowed) {
      std::ostringstream what;
      what << "the press did not end the unload within " << allowed
           << " s of frame time (its segment's limit " << engine_.options_.unload_timeout
           << " s): the specimen may still be loaded";
      fail(what.str());
    }
  }

  // The operator's pause: the press holds the stage (its clock stops) until the request is withdrawn. Only
  // while the plan runs: a safe ending is not held, and the press is not resumed into one (an abort or a trip
  // during a pause stops and unloads from where the press holds).
  void follow_pause_request() {
    if (pause_requested_ == nullptr || phase_ != Phase::running) return;
    const bool wanted = pause_requested_->load();
    if (wanted == paused_) return;
    const std::int32_t stage = static_cast<std::int32_t>(current_stage_);
    const std::string where = current_stage_ < plan_.stages.size() ? stage_label(current_stage_) : "the run";
    if (const PressStatus status = wanted ? press_.hold() : press_.resume(); !status.ok()) {
      begin_safe_ending(EndStatus::failed, EventKind::error,
                        std::string("the press did not ") + (wanted ? "hold" : "resume") + " " + where +
                            " for the operator: " + status.message + "; ending safely");
      return;
    }
    paused_ = wanted;
    if (wanted) {
      paused_at_ = outcome_.frame_time;
      emit(EventKind::pause, outcome_.frame_time, stage, "operator pause: the press holds " + where);
    } else {
      stage_paused_for_ += outcome_.frame_time - paused_at_;
      emit(EventKind::resume, outcome_.frame_time, stage,
           "operator resume: " + where + " goes on after " +
               protocol::show_duration(outcome_.frame_time - paused_at_) + " held");
    }
  }

  void publish_progress() {
    // A stage's own clock stood still while it was held: what is left of it is counted from that clock.
    const double held = stage_paused_for_ + (paused_ ? outcome_.frame_time - paused_at_ : 0.0);
    RunProgress progress =
        progress_at(plan_, current_stage_, stage_start_time_ + held, outcome_.frame_time, last_sample_);
    progress.paused = paused_;
    progress.stage_name = stage_label(current_stage_);
    notify([&](RunObserver& o) { o.on_progress(progress); });
  }

  std::string stage_label(std::uint32_t tag) const {
    if (tag < plan_.stages.size())
      return "stage " + std::to_string(tag + 1) + "/" + std::to_string(plan_.stages.size()) + " " +
             plan_.stages[tag].name;
    return "safe ending (unload)";
  }

  void emit(EventKind kind, double time, std::int32_t stage, std::string message) {
    if (std::isfinite(time)) last_event_time_ = std::max(last_event_time_, time);
    record::RunEvent event{time, kind, stage, std::move(message)};
    notify([&](RunObserver& o) { o.on_event(event); });
  }

  template <typename Call>
  void notify(Call&& call) {
    for (RunObserver* observer : engine_.observers_) {
      try {
        call(*observer);
      } catch (const std::exception& error) {
        observer_failed(error.what());
      } catch (...) {
        observer_failed("unknown exception");
      }
    }
  }

  std::string observer_failure() const {
    for (const RunObserver* observer : engine_.observers_)
      if (std::string failed = observer->failure(); !failed.empty()) return failed;
    return {};
  }

  // Only noted here: the poll loop begins the safe ending. Begun from inside the emit() that threw (an event
  // of begin_safe_ending or fail() themselves), it ran the safe ending twice: two stops, two unloads queued,
  // the second one retracting past the first.
  void observer_failed(const std::string& what) {
    log_.error("RunEngine: an observer failed: {}", what);
    if (observer_failed_) return;  // do not recurse through emit()
    observer_failed_ = true;
    observer_exception_ = what;
  }

  // Called by the poll loop, and once after it: while running, the exception begins the safe ending; during
  // it, the file (if its observer still writes) and the terminal say why; in the poll that ended the run
  // "completed" (the file may lack what came after), it fails the run.
  void act_on_observer_exception() {
    if (observer_exception_.empty()) return;
    const std::string what = std::exchange(observer_exception_, std::string());
    if (phase_ == Phase::running) {
      begin_safe_ending(EndStatus::failed, EventKind::error, "internal error in an observer: " + what);
    } else if (outcome_.status == EndStatus::completed) {
      outcome_.status = EndStatus::failed;
      outcome_.message = "internal error in an observer: " + what;
      emit(EventKind::error, std::max(outcome_.frame_time, last_event_time_), -1, outcome_.message);
    } else {
      emit(EventKind::error, std::max(outcome_.frame_time, last_event_time_),
           static_cast<std::int32_t>(current_stage_),
           "internal error in an observer after the run had begun to end: " + what);
    }
  }

  const RunEngine& engine_;
  const protocol::StagePlan& plan_;
  Press& press_;
  spdlog::logger& log_;
  const std::atomic<bool>& abort_requested_;
  const std::atomic<bool>* pause_requested_;  // nullptr: no pause offered
  bool paused_ = false;                       // the press holds for the operator
  double paused_at_ = 0.0;                    // frame s at which it began to
  double stage_paused_for_ = 0.0;             // frame s the current stage was held for, before that
  LimitSupervisor supervisor_;
  AcquisitionFilter filter_;
  std::optional<double> last_stage_end_;  // frame s at which the protocol's last stage was done
  double last_event_time_ = 0.0;    // frame s of the latest event emitted
  double unload_began_ = 0.0;       // frame s at which the safe ending queued its unload
  bool distrusted_ = false;  // a sample the run could not trust ended it: later samples are not kept
  double area_ = plan_.sample.area();

  Phase phase_ = Phase::running;
  RunOutcome outcome_;
  frame::Sample last_sample_;
  std::uint32_t current_stage_ = std::numeric_limits<std::uint32_t>::max();
  std::uint32_t previous_stage_ = std::numeric_limits<std::uint32_t>::max();  // the stage before it
  double stage_start_time_ = 0.0;
  std::chrono::steady_clock::time_point last_sample_host_time_;
  bool observer_failed_ = false;
  std::optional<record::RecordedSample> unkept_tail_;  // last sample the filter dropped in the current stage
  std::optional<frame::FrameEvent> unasked_stop_;      // a segment_done "stopped" of this poll, while running
  std::string observer_exception_;  // the first exception an observer threw, not yet acted on
};

void RunEngine::configure_press() {
  press_.configure(plan_.sample.geometry());
  press_configured_ = true;
}

void RunEngine::arm() {
  if (armed_) return;
  if (!press_configured_) configure_press();
  if (const PressStatus activated = press_.activate(LimitSupervisor(plan_.limits).frame_detectors());
      !activated.ok()) {
    press_.deactivate();
    throw PressError("the press did not activate: " + activated.message);
  }
  for (const protocol::PlannedStage& stage : plan_.stages)
    if (const PressStatus queued = press_.queue(stage.segment); !queued.ok()) {
      press_.deactivate();
      throw PressError(refused_stage_text(stage, queued));
    }
  armed_ = true;
}

RunOutcome RunEngine::run(const std::atomic<bool>& abort_requested,
                          const std::atomic<bool>* pause_requested) {
  if (!press_configured_) configure_press();
  Session session(*this, abort_requested, pause_requested);
  press_.watch_abort(&abort_requested);
  struct Unwatch {
    Press& press;
    ~Unwatch() { press.watch_abort(nullptr); }
  } unwatch{press_};
  return session.run();
}

}  // namespace pressrig::engine
