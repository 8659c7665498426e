#include "protocol/stage_compiler.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "protocol/condition.hpp"
#include "protocol/display.hpp"

namespace pressrig::protocol {

using nlohmann::json;
namespace dims = units::dims;

namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

// How a `control` value is written in the file and what it becomes on the frame.
struct ControlInfo {
  StageControl control;
  frame::ControlMode mode;
  Expectation setpoint;
  Expectation rate;
};

std::optional<ControlInfo> control_info(const std::string& name) {
  if (name == "position")
    return ControlInfo{StageControl::position, frame::ControlMode::position, {dims::length, "a position"},
                       {dims::velocity, "a crosshead speed"}};
  if (name == "load")
    return ControlInfo{StageControl::load, frame::ControlMode::load, {dims::force, "a load"},
                       {dims::force_rate, "a load rate"}};
  if (name == "stress")
    return ControlInfo{StageControl::stress, frame::ControlMode::load, {dims::stress, "a stress"},
                       {dims::stress_rate, "a stress rate"}};
  if (name == "strain")
    return ControlInfo{StageControl::strain, frame::ControlMode::strain, {dims::dimensionless, "a strain"},
                       {dims::frequency, "a strain rate"}};
  return std::nullopt;
}

std::optional<StageKind> stage_kind(const std::string& name) {
  if (name == "ramp") return StageKind::ramp;
  if (name == "hold") return StageKind::hold;
  if (name == "cycle") return StageKind::cycle;
  if (name == "step") return StageKind::step;
  return std::nullopt;
}

frame::SegmentKind segment_kind(StageKind kind) {
  switch (kind) {
    case StageKind::ramp: return frame::SegmentKind::ramp;
    case StageKind::hold: return frame::SegmentKind::hold;
    case StageKind::cycle: return frame::SegmentKind::sine;
    case StageKind::step: return frame::SegmentKind::step;
  }
  return frame::SegmentKind::hold;
}

std::optional<double>& state_of(FrameState& state, frame::ControlMode mode) {
  switch (mode) {
    case frame::ControlMode::position: return state.position;
    case frame::ControlMode::load: return state.load;
    case frame::ControlMode::strain: return state.strain;
  }
  return state.load;
}

std::optional<double>& state_of(FrameState& state, frame::Channel channel) {
  switch (channel) {
    case frame::Channel::position: return state.position;
    case frame::Channel::strain: return state.strain;
    default: return state.load;
  }
}

// Compiles one stage; members hold what the fields said so far.
class StageBuilder {
 public:
  StageBuilder(FieldReader& reader, const StageContext& context, FrameState& state, double& peak_load)
      : reader_(reader), context_(context), state_(state), peak_load_(peak_load), area_(context.sample.area()) {}

  std::optional<PlannedStage> build(const std::string& name_prefix, std::uint32_t index) {
    const std::size_t errors_before = reader_.sink().count();
    const json* kind_value = reader_.raw("kind");
    if (!reader_.is_object()) {
      reader_.error("", "expected an object (a stage or a sweep block), got " + quoted(reader_.value()));
      return std::nullopt;
    }
    if (!kind_value) {
      reader_.error("", "missing required key \"kind\" (ramp, hold, cycle or step; or \"sweep\" for a sweep block)");
      return std::nullopt;
    }
    if (!kind_value->is_string()) {
      reader_.error("kind", "expected one of \"ramp\", \"hold\", \"cycle\", \"step\", got " + quoted(*kind_value));
      return std::nullopt;
    }
    const auto kind_name = kind_value->get<std::string>();
    const auto kind = stage_kind(kind_name);
    if (!kind) {
      reader_.error("kind",
                    "unknown stage kind " + quoted_text(kind_name) + " (expected ramp, hold, cycle or step)");
      return std::nullopt;
    }
    check_keys(*kind);

    stage_.index = index;
    stage_.kind = *kind;
    stage_.source_pointer = reader_.pointer();
    const TextLocation where = reader_.file().locator.find(reader_.pointer());
    stage_.source_place = place(reader_.file().path, where.line, where.column);
    const auto own_name = reader_.text("name");
    if (own_name && (own_name->find_first_not_of(" \t") == std::string::npos ||
                     own_name->find('/') != std::string::npos)) {
      reader_.error("name", "a stage name must be non-blank and without '/' (sweeps use it to build names)");
    }
    stage_.name = name_prefix + own_name.value_or(kind_name);

    reader_.require("control");
    const auto control_name = reader_.text("control");
    std::optional<ControlInfo> control;
    if (control_name) {
      control = control_info(*control_name);
      if (!control) {
        reader_.error("control", "unknown control " + quoted_text(*control_name) +
                                     " (expected position, load, stress or strain)");
      }
    }
    if (const json* acquisition = reader_.raw("acquisition")) {
      FieldReader nested(reader_.file(), reader_.pointer_of("acquisition"), *acquisition, reader_.scope(),
                         reader_.sink());
      stage_.acquisition = read_acquisition(nested, context_.default_acquisition).value_or(Acquisition{});
    } else {
      stage_.acquisition = context_.default_acquisition;
    }
    read_duration();
    if (control) {
      info_ = *control;
      stage_.control = info_.control;
      stage_.segment.kind = segment_kind(*kind);
      stage_.segment.mode = info_.mode;
      read_until();
      switch (*kind) {
        case StageKind::ramp: read_ramp(); break;
        case StageKind::hold: read_hold(); break;
        case StageKind::cycle: read_cycle(); break;
        case StageKind::step: read_step(); break;
      }
    }
    if (reader_.sink().count() != errors_before) {
      state_ = FrameState{};  // later stages must not build on what this one would have done
      return std::nullopt;
    }
    stage_.segment.tag = index;
    stage_.segment.stream_rate = stage_.acquisition.stream_rate();
    finish_state();
    return stage_;
  }

 private:
  void check_keys(StageKind kind) {
    switch (kind) {
      case StageKind::ramp:
        reader_.check_object({"name", "kind", "control", "to", "rate", "until", "duration", "acquisition", "comment"});
        break;
      case StageKind::hold:
        reader_.check_object({"name", "kind", "control", "until", "duration", "acquisition", "comment"});
        break;
      case StageKind::cycle:
        reader_.check_object({"name", "kind", "control", "mean", "amplitude", "frequency", "count", "until",
                              "duration", "acquisition", "comment"});
        break;
      case StageKind::step:
        reader_.check_object(
            {"name", "kind", "control", "to", "by", "rate", "until", "duration", "acquisition", "comment"});
        break;
    }
  }

  std::string stage_label() const { return "stage \"" + stage_.name + "\""; }

  void read_duration() {
    const auto duration = reader_.quantity("duration", {dims::time, "a duration"});
    if (!duration) return;
    if (*duration <= 0.0) {
      reader_.error("duration", "the duration must be positive, got " + show_number(*duration) + " s" +
                                    reader_.origin("duration"));
      return;
    }
    stage_.segment.duration = *duration;
  }

  void read_until() {
    const json* until = reader_.raw("until");
    if (!until) return;
    if (until->is_array()) {
      if (until->empty()) reader_.error("until", "expected at least one condition");
      if (until->size() > frame::max_until_conditions)
        reader_.error("until", std::to_string(until->size()) + " conditions, more than the " +
                                   std::to_string(frame::max_until_conditions) +
                                   " a press's segment holds (the wire format's limit)");
      for (std::size_t i = 0; i < until->size(); ++i) {
        read_condition((*until)[i], reader_.pointer_of("until") + "/" + std::to_string(i));
      }
    } else {
      read_condition(*until, reader_.pointer_of("until"));
    }
  }

  void read_condition(const json& value, const std::string& pointer) {
    std::string note;
    const auto resolved = reader_.substitute(value, pointer, note);
    if (!resolved) return;
    if (!resolved->is_string()) {
      report(pointer, "expected a condition like \"stress >= 0.5 MPa\", got " + quoted(*resolved) + note);
      return;
    }
    try {
      const WrittenCondition written = parse_condition(resolved->get<std::string>());
      const frame::ChannelCondition condition = to_frame_condition(written, area_);
      check_condition_limit(condition, pointer);
      stage_.segment.until.push_back(condition);
    } catch (const ConditionError& problem) {
      report(pointer, std::string(problem.what()) + note);
    }
  }

  void check_condition_limit(const frame::ChannelCondition& condition, const std::string& pointer) {
    const bool at_most = condition.comparison == frame::Comparison::less_equal;
    // (a load of at least 0 N too: the unloaded sample reads it, and a cycle "until load >= 0 N" ran no
    // cycle)
    if (condition.channel == frame::Channel::load &&
        (at_most ? condition.threshold < 0.0 : condition.threshold <= 0.0)) {
      report(pointer, stage_label() + (at_most ? " waits for " : " ends at once on ") +
                          show_load(condition.threshold) + (at_most ? ", a tensile load" : "") +
                          ": the press only compresses, so " +
                          (at_most ? "it is never reached" : "it holds from the start"));
      return;
    }
    const Limits& limits = context_.limits;
    const double height = context_.sample.height;
    if (condition.channel == frame::Channel::load && !at_most && condition.threshold > limits.max_load) {
      report(pointer, stage_label() + " waits for " + show_load(condition.threshold) +
                          ", above the limit max load " + show_load(limits.max_load));
      return;
    }
    // Position and strain go both ways, and so does the stroke: "position <= -50 mm" under a 10 mm stroke is
    // as far out of reach as "position >= 50 mm".
    if (condition.channel == frame::Channel::position || condition.channel == frame::Channel::strain) {
      const bool strain = condition.channel == frame::Channel::strain;
      const double travel = strain ? condition.threshold * height : condition.threshold;
      if (at_most ? travel < -limits.max_stroke : travel > limits.max_stroke) {
        report(pointer, stage_label() + " waits for " +
                            (strain ? "strain " + show_strain(condition.threshold) : show_position(travel)) +
                            ", beyond the limit max stroke " + (at_most ? "-" : "") +
                            show_position(limits.max_stroke));
        return;
      }
    }
    // A condition the channel meets at the stage's start, where the plan knows its value (the unloaded sample
    // of the first stage; a stage that ended on its target), ends the stage at once, like "load >= 0 N":
    // "load <= 5 N" as the first stage's end backed off no crosshead.
    if (const auto start = state_of(state_, condition.channel);
        start && (at_most ? *start <= condition.threshold : *start >= condition.threshold)) {
      report(pointer, stage_label() + " ends at once on " + channel_noun(condition.channel) +
                          (at_most ? " <= " : " >= ") + show_channel(condition.channel, condition.threshold) +
                          ": the " + channel_noun(condition.channel) + " is " +
                          show_channel(condition.channel, *start) + " at its start, which already meets it");
    }
  }

  static std::string show_channel(frame::Channel channel, double value) {
    switch (channel) {
      case frame::Channel::position: return show_position(value);
      case frame::Channel::strain: return show_strain(value);
      default: return show_load(value);
    }
  }

  static const char* channel_noun(frame::Channel channel) {
    switch (channel) {
      case frame::Channel::position: return "position";
      case frame::Channel::strain: return "strain";
      default: return "load";
    }
  }

  void report(const std::string& pointer, std::string message) {
    reader_.sink().error(reader_.file(), pointer, std::move(message));
  }

  // Converts a value written in the control's unit to the segment's unit (stress -> load).
  double to_segment(double written) const { return info_.control == StageControl::stress ? written * area_ : written; }

  // Checks a setpoint (segment units) against the limits, reporting at `key`.
  void check_setpoint(double value, const std::string& key, const std::string& what) {
    const Limits& limits = context_.limits;
    const std::string shown = show_setpoint(info_.control, value, area_);
    switch (info_.mode) {
      case frame::ControlMode::load:
        if (value > limits.max_load * (1 + 1e-12)) {
          reader_.error(key, stage_label() + ": " + what + " " + shown + " is above the limit max load " +
                                 show_load(limits.max_load));
        } else if (value < -1e-9) {
          reader_.error(key, stage_label() + ": " + what + " " + shown +
                                 " is a tensile load; a compression press cannot pull on the sample");
        }
        break;
      case frame::ControlMode::position:
        if (std::abs(value) > limits.max_stroke) {
          reader_.error(key, stage_label() + ": " + what + " " + shown + " is beyond the limit max stroke " +
                                 show_position(limits.max_stroke));
        }
        break;
      case frame::ControlMode::strain:
        if (std::abs(value) * context_.sample.height > limits.max_stroke) {
          reader_.error(key, stage_label() + ": " + what + " " + shown + " needs " +
                                 show_position(std::abs(value) * context_.sample.height) +
                                 " of travel, beyond the limit max stroke " + show_position(limits.max_stroke));
        }
        break;
    }
    if (info_.mode == frame::ControlMode::load) peak_load_ = std::max(peak_load_, value);
  }

  // An increment from a start the plan cannot know (after a ramp "until"): wherever the stage starts within
  // the limits, an increment wider than the whole range they allow (load 0 .. max, position -max .. max)
  // cannot be reached.
  void check_increment(double increment, const std::string& key) {
    const Limits& limits = context_.limits;
    const std::string shown = show_setpoint(info_.control, increment, area_);
    const double travel = info_.mode == frame::ControlMode::strain
                              ? std::abs(increment) * context_.sample.height
                              : std::abs(increment);
    if (info_.mode == frame::ControlMode::load && travel > limits.max_load * (1 + 1e-12)) {
      reader_.error(key, stage_label() + ": increment " + shown +
                             " is more than the whole load range (0 to " + show_load(limits.max_load) +
                             "), from any start");
    } else if (info_.mode != frame::ControlMode::load && travel > 2.0 * limits.max_stroke) {
      reader_.error(key, stage_label() + ": increment " + shown + " needs " + show_position(travel) +
                             " of travel, more than the whole stroke range (-" +
                             show_position(limits.max_stroke) + " to " + show_position(limits.max_stroke) +
                             "), from any start");
    }
  }

  void check_rate(double rate, const std::string& key) {
    const double height = context_.sample.height;
    double speed = nan;
    if (info_.mode == frame::ControlMode::position) speed = std::abs(rate);
    if (info_.mode == frame::ControlMode::strain) speed = std::abs(rate) * height;
    if (std::isfinite(speed) && speed > context_.limits.max_rate * (1 + 1e-12)) {
      // (a position rate is a crosshead speed already: "needs" it would say it twice)
      const std::string needs =
          info_.mode == frame::ControlMode::position ? " is" : " needs " + show_speed(speed) + ",";
      reader_.error(key, stage_label() + ": rate " + show_rate(info_.control, rate, area_) + needs +
                             " above the limit max rate " + show_speed(context_.limits.max_rate));
    }
  }

  std::optional<double> read_rate(bool must_be_positive) {
    reader_.require("rate");
    const auto rate = reader_.quantity("rate", info_.rate);
    if (!rate) return std::nullopt;
    if (*rate == 0.0 || (must_be_positive && *rate < 0.0)) {
      reader_.error("rate",
                    (must_be_positive ? "the rate must be positive; the direction comes from the target"
                                      : "the rate must not be zero") +
                        reader_.origin("rate"));
      return std::nullopt;
    }
    const double segment_rate = to_segment(*rate);
    check_rate(segment_rate, "rate");
    return segment_rate;
  }

  void require_an_end(const char* what) {
    if (stage_.segment.until.empty() && std::isnan(stage_.segment.duration) && !reader_.has("until") &&
        !reader_.has("duration")) {
      reader_.error("", std::string(what) + " needs an end: give \"until\" or \"duration\"");
    }
  }

  void read_ramp() {
    const auto target = reader_.quantity("to", info_.setpoint);
    const auto rate = read_rate(reader_.has("to"));
    if (!reader_.has("to")) require_an_end("a ramp without \"to\"");
    if (target) {
      stage_.segment.target = to_segment(*target);
      check_setpoint(stage_.segment.target, "to", "target");
    }
    if (rate) stage_.segment.rate = *rate;
    const auto start = state_of(state_, info_.mode);
    // A ramp that only its duration ends runs to a setpoint the plan knows from a known start: a load ramp
    // at -10 N/s from the unloaded sample asked the frame for tension, and ran the crosshead back at its
    // fastest until the stroke limit tripped.
    if (!target && rate && start && stage_.segment.until.empty() && std::isfinite(stage_.segment.duration))
      check_setpoint(*start + *rate * stage_.segment.duration, "duration", "the setpoint at the end of the ramp");
    if (target && rate && start) {
      estimate(std::abs(stage_.segment.target - *start) / std::abs(*rate));
    } else {
      estimate(nan);
    }
  }

  void read_hold() {
    require_an_end("a hold");
    estimate(nan);
  }

  void read_cycle() {
    reader_.require("mean");
    reader_.require("amplitude");
    reader_.require("frequency");
    const auto mean = reader_.quantity("mean", info_.setpoint);
    const auto amplitude = reader_.quantity("amplitude", info_.setpoint);
    const auto frequency = reader_.quantity("frequency", {dims::frequency, "a frequency"});
    const auto count = reader_.count("count");
    if (!reader_.has("count")) require_an_end("a cycle without \"count\"");
    if (amplitude && *amplitude < 0.0)
      reader_.error("amplitude", "the amplitude must not be negative" + reader_.origin("amplitude"));
    if (frequency && *frequency <= 0.0)
      reader_.error("frequency", "the frequency must be positive" + reader_.origin("frequency"));
    if (mean) stage_.segment.mean = to_segment(*mean);
    if (amplitude) stage_.segment.amplitude = to_segment(*amplitude);
    if (frequency) stage_.segment.frequency = *frequency;
    if (count) stage_.segment.cycles = *count;
    if (mean && amplitude && *amplitude >= 0.0) {
      check_setpoint(stage_.segment.mean + stage_.segment.amplitude, "amplitude", "the cycle's peak");
      check_setpoint(stage_.segment.mean - stage_.segment.amplitude, "amplitude", "the cycle's trough");
      if (frequency && *frequency > 0.0) {
        // the fastest the setpoint moves is 2 pi f A
        check_rate(2 * std::numbers::pi * *frequency * stage_.segment.amplitude, "frequency");
      }
    }
    if (count && frequency && *frequency > 0.0) {
      estimate(static_cast<double>(*count) / *frequency);
    } else {
      estimate(nan);
    }
  }

  void read_step() {
    const bool absolute = reader_.has("to");
    const bool relative = reader_.has("by");
    if (absolute == relative) {
      reader_.error("", absolute ? "a step takes either \"to\" or \"by\", not both"
                                 : "a step needs \"to\" (absolute target) or \"by\" (increment)");
    }
    const auto rate = read_rate(true);
    if (rate) stage_.segment.rate = *rate;
    const auto start = state_of(state_, info_.mode);
    if (absolute) {
      const auto target = reader_.quantity("to", info_.setpoint);
      if (!target) return;
      stage_.segment.target = to_segment(*target);
      check_setpoint(stage_.segment.target, "to", "target");
      estimate(rate && start ? std::abs(stage_.segment.target - *start) / *rate : nan);
    } else if (relative) {
      const auto increment = reader_.quantity("by", info_.setpoint);
      if (!increment) return;
      stage_.segment.target = to_segment(*increment);
      stage_.segment.target_is_relative = true;
      if (stage_.segment.target == 0.0) {  // the analysis would take the load cell's noise for its response
        reader_.error("by", stage_label() + ": a step by " + show_setpoint(info_.control, 0.0, area_) +
                                " does not move; a hold holds where it is");
        return;
      }
      if (start) {
        check_setpoint(*start + stage_.segment.target, "by", "target");
      } else {
        check_increment(stage_.segment.target, "by");
      }
      estimate(rate ? std::abs(stage_.segment.target) / *rate : nan);
    }
  }

  void estimate(double from_setpoint_motion) {
    double estimate = from_setpoint_motion;
    const double duration = stage_.segment.duration;
    if (!std::isnan(duration)) {
      // Only a stage nothing but its duration ends lasts its duration: one with a target from an unknown
      // start ends on it as often (smoke.json's 3 s stress step took 1.1 s).
      const bool ends_on_duration_alone = stage_.segment.until.empty() && std::isnan(stage_.segment.target);
      estimate = std::isnan(estimate) ? (ends_on_duration_alone ? duration : nan) : std::min(estimate, duration);
    }
    if (stage_.kind == StageKind::hold && stage_.segment.until.empty()) estimate = duration;
    stage_.estimated_duration = estimate;
  }

  // What the plan knows once this stage has ended.
  void finish_state() {
    const frame::Segment& segment = stage_.segment;
    std::optional<double> end_value;
    const bool ends_only_on_its_target = segment.until.empty() && std::isnan(segment.duration);
    switch (stage_.kind) {
      case StageKind::ramp:
      case StageKind::step: {
        const auto start = state_of(state_, segment.mode);
        if (ends_only_on_its_target && !std::isnan(segment.target)) {
          if (!segment.target_is_relative) end_value = segment.target;
          else if (start) end_value = *start + segment.target;
        }
        break;
      }
      case StageKind::hold:
        end_value = state_of(state_, segment.mode);
        break;
      case StageKind::cycle:
        if (ends_only_on_its_target && segment.cycles > 0) end_value = segment.mean;  // whole cycles end at the mean
        break;
    }
    FrameState next;
    state_of(next, segment.mode) = end_value;
    if (segment.until.size() == 1 && std::isnan(segment.target) && std::isnan(segment.duration) &&
        stage_.kind != StageKind::cycle) {
      // an open-ended stage stops on its single condition: the channel is at the threshold then
      state_of(next, segment.until.front().channel) = segment.until.front().threshold;
    }
    state_ = next;
    if (state_.load) peak_load_ = std::max(peak_load_, *state_.load);
  }

  FieldReader& reader_;
  const StageContext& context_;
  FrameState& state_;
  double& peak_load_;
  double area_;
  ControlInfo info_{};
  PlannedStage stage_;
};

}  // namespace

std::optional<Acquisition> read_acquisition(FieldReader& reader, const Acquisition& defaults) {
  // (`comment` is allowed in every object that is not a parameter list: the doc says so, and these three
  // had refused it)
  if (!reader.check_object({"rate", "log", "comment"})) return std::nullopt;
  const std::size_t errors_before = reader.sink().count();
  Acquisition acquisition = defaults;
  if (reader.has("rate") && reader.has("log")) {
    reader.error("", "give either \"rate\" (uniform sampling) or \"log\" (log-spaced), not both");
  }
  if (const auto rate = reader.quantity("rate", {dims::frequency, "a sampling rate"})) {
    if (*rate <= 0.0) reader.error("rate", "the sampling rate must be positive" + reader.origin("rate"));
    acquisition.rate = *rate;
    acquisition.log_spaced = false;
  }
  if (const json* log = reader.raw("log")) {
    FieldReader nested(reader.file(), reader.pointer_of("log"), *log, reader.scope(), reader.sink());
    if (nested.check_object({"first", "per_decade", "comment"})) {
      acquisition.log_spaced = true;
      acquisition.rate = log_stream_rate;
      if (const auto first = nested.quantity("first", {dims::time, "the first sample time"})) {
        if (*first <= 0.0)
          nested.error("first", "the first sample time must be positive" + nested.origin("first"));
        acquisition.log_first = *first;
      }
      if (const auto per_decade = nested.count("per_decade")) {
        if (*per_decade > 1000) nested.error("per_decade", "at most 1000 samples per decade");
        acquisition.log_per_decade = static_cast<int>(std::min<std::uint64_t>(*per_decade, 1000));
      }
    }
  }
  if (reader.sink().count() != errors_before) return std::nullopt;
  return acquisition;
}

std::optional<PlannedStage> compile_stage(FieldReader& reader, const std::string& name_prefix, std::uint32_t index,
                                          const StageContext& context, FrameState& state, double& peak_load) {
  return StageBuilder(reader, context, state, peak_load).build(name_prefix, index);
}

}  // namespace pressrig::protocol
