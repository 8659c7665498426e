#include "protocol/plan_summary.hpp"

#include <cmath>
#include <ostream>

#include "drivers/frame_types.hpp"
#include "protocol/display.hpp"

namespace pressrig::protocol {

namespace {

std::string show_condition(const frame::ChannelCondition& condition, double area) {
  const std::string comparison = condition.comparison == frame::Comparison::greater_equal ? " >= " : " <= ";
  switch (condition.channel) {
    case frame::Channel::position: return "position" + comparison + show_position(condition.threshold);
    case frame::Channel::strain: return "strain" + comparison + show_strain(condition.threshold);
    case frame::Channel::load:
      return "load" + comparison + show_load(condition.threshold) + " (stress " +
             show_stress(condition.threshold / area) + ")";
    case frame::Channel::time: break;
  }
  return "time" + comparison + show_duration(condition.threshold);
}

std::string stage_figures(const PlannedStage& stage, double area) {
  const frame::Segment& s = stage.segment;
  std::string figures;
  const auto add = [&figures](const std::string& text) { figures += (figures.empty() ? "" : ", ") + text; };
  switch (stage.kind) {
    case StageKind::ramp:
    case StageKind::step:
      if (!std::isnan(s.target)) {
        add(std::string(s.target_is_relative ? "by " : "to ") + show_setpoint(stage.control, s.target, area));
      }
      if (!std::isnan(s.rate)) add("at " + show_rate(stage.control, s.rate, area));
      break;
    case StageKind::cycle:
      add("mean " + show_setpoint(stage.control, s.mean, area));
      add("amplitude " + show_setpoint(stage.control, s.amplitude, area));
      add(show_frequency(s.frequency));
      if (s.cycles > 0) add(std::to_string(s.cycles) + " cycles");
      break;
    case StageKind::hold: break;
  }
  if (!std::isnan(s.duration)) {
    const bool only_end = stage.kind == StageKind::hold && s.until.empty();
    add((only_end ? "for " : "for at most ") + show_duration(s.duration));
  }
  for (const auto& condition : s.until) add("until " + show_condition(condition, area));
  if (stage.acquisition.log_spaced) {
    add("log-spaced sampling from " + show_number(stage.acquisition.log_first) + " s, " +
        std::to_string(stage.acquisition.log_per_decade) + "/decade");
  } else {
    const double rate = stage.acquisition.rate;
    const double stream_rate = stage.acquisition.stream_rate();
    std::string sampling = "sampling " + show_frequency(rate);
    if (rate < 1.0) sampling += " (every " + show_number(1.0 / rate) + " s)";  // reads better as a period
    if (stream_rate != rate) sampling += ", streamed at " + show_frequency(stream_rate);
    add(sampling);
  }
  return figures;
}

}  // namespace

std::string open_ended(const PlannedStage& stage) {
  const frame::Segment& segment = stage.segment;
  if (std::isfinite(segment.duration) && segment.duration > 0.0) return "";
  const bool holds = segment.kind == frame::SegmentKind::hold;
  const bool cycles_on = segment.kind == frame::SegmentKind::sine && segment.cycles == 0;
  if (!holds && !cycles_on) return "";
  const std::string what = holds ? "holds" : "cycles";
  return "stage " + std::to_string(stage.index) + " (" + stage.name + ") " + what +
         (segment.until.empty() ? " with no end" : " until its `until` is met, with no duration") +
         ": if the specimen never gets there it " + what + " until stopped (give it a duration as a bound)";
}

std::string sparsely_sampled(const PlannedStage& stage) {
  constexpr double min_samples_per_cycle = 4.0;  // as analyze's check
  const frame::Segment& segment = stage.segment;
  if (segment.kind != frame::SegmentKind::sine || stage.acquisition.log_spaced) return "";
  const double frequency = segment.frequency, rate = stage.acquisition.rate;
  if (!(frequency > 0.0) || !std::isfinite(frequency) || !(rate < min_samples_per_cycle * frequency))
    return "";
  return "stage " + std::to_string(stage.index) + " (" + stage.name + ") cycles at " +
         show_number(frequency) + " Hz but is sampled at " + show_number(rate) + " Hz, " +
         show_number(rate / frequency) +
         " samples per cycle: its cycle averages would alias the oscillation (sample it at " +
         show_number(min_samples_per_cycle * frequency) + " Hz or more)";
}

std::string off_the_millisecond_grid(const PlannedStage& stage) {
  const double rate = stage.segment.stream_rate;
  if (!(rate > 0.0) || !std::isfinite(rate)) return "";
  const double period_ms = 1000.0 / rate;
  if (std::abs(period_ms - std::round(period_ms)) <= 1e-6 * period_ms) return "";
  return "stage " + std::to_string(stage.index) + " (" + stage.name + ") is streamed at " +
         show_number(rate) +
         " Hz, whose period is no whole number of milliseconds: a frame on a 1 kHz servo clock (the embedded "
         "simulated press among them) refuses it when the run starts; 1000/n Hz streams (10, 20, 25, 40, 50, "
         "100, 125, 200, 250, 500, 1000 Hz...) are on that clock";
}

void print_plan_summary(const StagePlan& plan, std::ostream& out) {
  const double area = plan.sample.area();
  out << "protocol  " << plan.name << "\n";
  if (!plan.description.empty()) out << "          " << plan.description << "\n";
  out << "source    " << plan.source_path << " (sha256 " << plan.source_sha256 << ")\n";
  out << "sample    cup " << show_position(plan.sample.cup_diameter) << " diameter, fill height "
      << show_position(plan.sample.height) << ", area " << show_number(area * 1e4) << " cm^2";
  const double phi = plan.sample.volume_fraction(plan.sample.height);
  if (std::isfinite(phi)) out << ", volume fraction " << show_number(phi);
  out << "\n";
  out << "stages    " << plan.stages.size() << "\n";
  for (const auto& stage : plan.stages) {
    out << "  " << stage.index << "  " << stage.name << "  " << to_string(stage.kind) << " " << to_string(stage.control)
        << "  " << stage_figures(stage, area) << "  [~" << show_duration(stage.estimated_duration) << "]\n";
  }
  out << "duration  " << show_duration(plan.estimated_duration) << unknown_length_note(plan) << "\n";
  if (plan.peak_load > 0.0) {
    out << "peak      load " << show_load(plan.peak_load) << " (stress " << show_stress(plan.peak_load / area)
        << ") of limit ";
  } else {  // position and strain stages only: "peak load 0 N" would claim the specimen stays unloaded
    out << "peak      no load commanded (the specimen decides it) within the limit ";
  }
  out << show_load(plan.limits.max_load) << " (" << show_stress(plan.limits.max_load / area) << ")\n";
  // "speed" alone read as the measured-speed trip, which is max_speed: max_rate bounds what may be commanded.
  out << "limits    stroke " << show_position(plan.limits.max_stroke) << ", commanded rate up to "
      << show_speed(plan.limits.max_rate);
  if (plan.limits.max_speed > 0.0)
    out << ", trips above " << show_speed(plan.limits.max_speed) << " measured";
  out << "\n";
  for (const auto& stage : plan.stages) {
    if (const std::string why = open_ended(stage); !why.empty()) out << "warning   " << why << "\n";
    if (const std::string why = sparsely_sampled(stage); !why.empty()) out << "warning   " << why << "\n";
    if (const std::string why = off_the_millisecond_grid(stage); !why.empty())
      out << "warning   " << why << "\n";
  }
}

std::string unknown_length_note(const StagePlan& plan) {
  std::size_t unknown = 0;
  for (const auto& stage : plan.stages) unknown += std::isfinite(stage.estimated_duration) ? 0 : 1;
  return unknown > 0 ? " plus " + std::to_string(unknown) + " stage(s) whose length depends on the specimen"
                     : "";
}

nlohmann::json plan_summary_json(const StagePlan& plan) {
  nlohmann::json stages = nlohmann::json::array();
  for (const auto& stage : plan.stages) {
    const double duration = stage.estimated_duration;
    stages.push_back({{"index", stage.index},
                      {"name", stage.name},
                      {"kind", to_string(stage.kind)},
                      {"control", to_string(stage.control)},
                      {"mode", frame::to_string(stage.segment.mode)},
                      {"pointer", stage.source_pointer},
                      {"estimated_duration_s", std::isfinite(duration) ? nlohmann::json(duration) : nlohmann::json()}});
  }
  nlohmann::json open = nlohmann::json::array(), sparse = nlohmann::json::array(),
                 off_grid = nlohmann::json::array();
  for (const auto& stage : plan.stages) {
    if (const std::string why = open_ended(stage); !why.empty())
      open.push_back({{"index", stage.index}, {"why", why}});
    if (const std::string why = sparsely_sampled(stage); !why.empty())
      sparse.push_back({{"index", stage.index}, {"why", why}});
    if (const std::string why = off_the_millisecond_grid(stage); !why.empty())
      off_grid.push_back({{"index", stage.index}, {"why", why}});
  }
  return {{"name", plan.name},
          {"open_ended_stages", open},
          {"sparsely_sampled_stages", sparse},
          {"off_millisecond_grid_stages", off_grid},
          {"source", plan.source_path},
          {"sha256", plan.source_sha256},
          {"stages", stages},
          {"estimated_duration_s", plan.estimated_duration},
          {"peak_load_N", plan.peak_load},
          {"max_load_N", plan.limits.max_load},
          {"area_m2", plan.sample.area()}};
}

}  // namespace pressrig::protocol
