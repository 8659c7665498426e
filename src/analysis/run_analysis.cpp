#include "analysis/run_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

namespace pressrig::analysis {
namespace {

struct SampleRange {
  std::size_t first = 0;
  std::size_t last = 0;  // inclusive
};

// Sample index ranges per stage tag: the first and last sample carrying it.
std::map<std::uint32_t, SampleRange> stage_ranges(std::span<const std::uint32_t> stage, std::size_t n) {
  std::map<std::uint32_t, SampleRange> ranges;
  for (std::size_t i = 0; i < n; ++i) {
    auto [it, inserted] = ranges.try_emplace(stage[i], SampleRange{i, i});
    if (!inserted) it->second.last = i;
  }
  return ranges;
}

bool is(const StageRow& row, const char* kind, const char* control) {
  return row.kind == kind && row.control == control;
}

bool is_force_control(const std::string& control) {
  return control == "load" || control == "stress";
}

std::string four_digits(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", x);
  return text;
}

std::string stage_label(const StageRow& row) {
  return "stage " + std::to_string(row.index) + (row.name.empty() ? "" : " (" + row.name + ")");
}

// The sample of the tick on which the step reached its target is tagged with the hold, which begins on that
// tick (a sample at a stage boundary belongs to the stage that starts there). It is the state just after the
// perturbation, the paper's Ds(0); the step's own last sample is a tick short of the target.
std::size_t step_end_index(const RunInput& in, const StageRow& hold, const SampleRange& step_range,
                           const SampleRange& hold_range) {
  constexpr double same_tick = 1e-6;  // s: far below any tick or sampling interval
  const bool hold_starts_with_a_sample =
      std::isfinite(hold.start_time) && std::abs(in.time[hold_range.first] - hold.start_time) <= same_tick;
  return hold_starts_with_a_sample ? hold_range.first : step_range.last;
}

RelaxationResult analyze_relaxation(const RunInput& in, const StageRow& step, const StageRow& hold,
                                    const SampleRange& step_range, const SampleRange& hold_range,
                                    const AnalysisOptions& options) {
  RelaxationResult result;
  result.hold_stage = hold.index;
  result.step_stage = step.index;
  result.name = hold.name;
  const std::size_t baseline_index = step_range.first - 1;  // caller ensures step_range.first > 0
  result.baseline_stress = in.stress[baseline_index];
  const std::size_t end_index = step_end_index(in, hold, step_range, hold_range);
  result.step_end_time = std::isfinite(hold.start_time) ? hold.start_time : in.time[end_index];
  result.step_stress = in.stress[end_index] - result.baseline_stress;
  result.step_strain = in.strain[end_index] - in.strain[baseline_index];
  if (!(std::abs(result.step_stress) > 0.0) || !std::isfinite(result.step_stress)) {
    result.fit.status = RelaxationFitStatus::degenerate;
    result.fit.message = "no stress step: Ds(0) is zero or not finite, so Ds(t)/Ds(0) is undefined";
    return result;
  }
  const RelaxationSeries series =
      relaxation_series(in.time, in.stress, result.baseline_stress, result.step_stress, result.step_end_time,
                        hold_range.first, hold_range.last + 1);
  const double step_start = std::isfinite(step.start_time) ? step.start_time : in.time[baseline_index];
  result.step_duration = result.step_end_time - step_start;
  RelaxationFitOptions fit_options = options.relaxation;
  if (options.skip_step_duration && std::isfinite(result.step_duration)) {
    fit_options.min_time = std::max(fit_options.min_time, result.step_duration);
  }
  result.fit = fit_relaxation(series.t, series.ratio, fit_options);
  return result;
}

// Whether the frame followed the cycle the plan asked for, and whether the samples can average one: a frame
// asked for more than its servo follows runs a smaller, shifted oscillation, and cycles faster than a quarter
// of the sampling rate leave too few samples in each window to average (each "cycle average" is then a
// sample or two at a drifting phase).
// validate's warning (protocol::sparsely_sampled) uses the same 4: the layers share no header (this library
// knows no protocol), so the number is written on both sides.
constexpr double min_samples_per_cycle = 4.0;

void measure_cycles(const RunInput& in, const StageRow& row, const SampleRange& range,
                    CompactionResult& result, std::vector<std::string>& notes) {
  constexpr double amplitude_tolerance = 0.1;  // of the commanded amplitude
  const std::size_t count = range.last - range.first + 1;
  if (count >= 2 && result.duration > 0.0 && result.frequency > 0.0 && std::isfinite(result.frequency)) {
    result.samples_per_cycle = static_cast<double>(count) / (result.duration * result.frequency);
    if (result.samples_per_cycle < min_samples_per_cycle)
      notes.push_back(
          stage_label(row) + ": " + four_digits(result.samples_per_cycle) + " samples per cycle of " +
          four_digits(result.frequency) +
          " Hz, too few to average a cycle: its cycle averages alias the oscillation (sample it at " +
          four_digits(min_samples_per_cycle * result.frequency) + " Hz or more)");
  }
  const double* column = is_force_control(row.control) ? in.load.data()
                         : row.control == "strain"     ? in.strain.data()
                                                       : nullptr;
  if (column == nullptr || count < 2) return;
  double sum = 0.0, squares = 0.0;
  std::size_t finite = 0;
  for (std::size_t i = range.first; i <= range.last; ++i) {
    if (!std::isfinite(column[i])) continue;
    sum += column[i];
    ++finite;
  }
  // Samples at a drifting phase (or the same one, 100 Hz sampled at 20 Hz) measure no amplitude: 353 N was
  // printed beside a commanded 1013 N.
  if (finite < 2 || result.samples_per_cycle < min_samples_per_cycle) return;
  const double mean = sum / static_cast<double>(finite);
  for (std::size_t i = range.first; i <= range.last; ++i)
    if (std::isfinite(column[i])) squares += (column[i] - mean) * (column[i] - mean);
  result.measured_mean = mean;
  result.measured_amplitude = std::sqrt(2.0 * squares / static_cast<double>(finite));
  // The rms of less than one whole cycle is no amplitude (an aborted run's 0.1 s of a 1 Hz stage read 19 %).
  // The samples span one interval less than the stage: a completed one-cycle stage covers its cycle.
  const double covered = result.duration * static_cast<double>(count) / static_cast<double>(count - 1);
  const bool whole_cycle = covered * result.frequency >= 1.0 - 1e-9;
  const double commanded = std::abs(result.amplitude);
  if (whole_cycle && commanded > 0.0 &&
      std::abs(result.measured_amplitude - commanded) > amplitude_tolerance * commanded) {
    const char* unit = is_force_control(row.control) ? " N" : "";
    notes.push_back(stage_label(row) + ": the frame did not follow the cycle: amplitude " +
                    four_digits(result.measured_amplitude) + unit + " (" +
                    four_digits(100.0 * result.measured_amplitude / commanded) + " % of the commanded " +
                    four_digits(commanded) + unit + "), mean " + four_digits(mean) + unit + " (commanded " +
                    four_digits(result.mean) + unit + ")");
  }
}

CompactionResult analyze_cycles(const RunInput& in, const StageRow& row, const SampleRange& range,
                                const AnalysisOptions& options, std::vector<std::string>& notes) {
  CompactionResult result;
  result.stage = row.index;
  result.name = row.name;
  result.control = row.control;
  result.mean = row.mean;
  result.amplitude = row.amplitude;
  result.frequency = row.frequency;
  const double area = cylinder_area(in.sample.cup_diameter);
  if (is_force_control(row.control) && area > 0.0) result.stress_amplitude = row.amplitude / area;

  const std::size_t count = range.last - range.first + 1;
  const auto time = in.time.subspan(range.first, count);
  std::vector<double> height(count);
  for (std::size_t i = 0; i < count; ++i) {
    height[i] = height_from_strain(in.strain[range.first + i], in.sample.height);
  }
  const double origin =
      std::isfinite(row.start_time) && row.start_time <= time.front() ? row.start_time : time.front();
  if (in.events_lost && !std::isfinite(row.start_time))
    notes.push_back(stage_label(row) +
                    ": its stage_start is not among the events the damaged file kept: t = 0 is its first "
                    "sample's time, " +
                    four_digits(time.front()) + " s");
  result.duration = time.back() - origin;
  double window = 1.0 / row.frequency;
  if (!(window > 0.0) || !std::isfinite(window)) {
    window = result.duration / 100.0;
    notes.push_back(stage_label(row) + ": no cycle frequency in the plan; averaged over 100 equal windows");
  }
  measure_cycles(in, row, range, result, notes);
  result.height = window_averages(time, height, origin, window);
  result.slope = fit_log_slope(result.height.t, result.height.value,
                               options.compaction_window_fraction * result.duration);
  if (result.samples_per_cycle < min_samples_per_cycle) {  // its "cycle averages" are samples at some phase
    result.slope = LogSlope{};
    result.slope.status = LogSlopeStatus::aliased;
    result.slope.message = "not fitted: " + four_digits(result.samples_per_cycle) +
                           " samples per cycle, too few to average a cycle (see the notes)";
  }
  if (in.sample.height > 0.0) {
    result.strain_slope = {result.slope.slope.value / in.sample.height,
                           result.slope.slope.standard_error / in.sample.height};
  }
  return result;
}

// Over the finite readings among the last `samples`: one NaN had made the height, and the volume fraction,
// n/a.
double mean_height_of_last(const RunInput& in, const SampleRange& range, std::size_t samples) {
  const std::size_t count = std::min(std::max<std::size_t>(samples, 1), range.last - range.first + 1);
  double sum = 0.0;
  std::size_t finite = 0;
  for (std::size_t i = range.last + 1 - count; i <= range.last; ++i) {
    if (!std::isfinite(in.strain[i])) continue;
    sum += in.strain[i];
    ++finite;
  }
  if (finite == 0) return std::nan("");
  return height_from_strain(sum / static_cast<double>(finite), in.sample.height);
}

bool boundaries_known(const StageRow& step, const StageRow& hold) {
  return std::isfinite(step.start_time) && std::isfinite(hold.start_time);
}

// Fitted from the sample tags alone, the hold of a damaged smoke run read Ds(0) 0.6424 instead of 0.6451 MPa
// and A 0.9702 instead of 0.966, with nothing to tell the reader which one the file's run had.
std::string lost_boundary_text(const StageRow& step, const StageRow& hold) {
  const std::string missing = !std::isfinite(hold.start_time) && !std::isfinite(step.start_time)
                                  ? "the step's and the hold's stage_start"
                              : std::isfinite(hold.start_time) ? "the step's stage_start"
                                                               : "the hold's stage_start";
  return missing +
         " (the end of the step, its t = 0 and Ds(0), and the step's duration) are not among the events the "
         "damaged file kept";
}

}  // namespace

RelaxationSeries relaxation_series(std::span<const double> time, std::span<const double> stress,
                                   double baseline_stress, double step_stress, double step_end_time,
                                   std::size_t hold_begin, std::size_t hold_end) {
  RelaxationSeries series;
  hold_end = std::min({hold_end, time.size(), stress.size()});
  for (std::size_t i = hold_begin; i < hold_end; ++i) {
    series.t.push_back(time[i] - step_end_time);
    series.ratio.push_back((stress[i] - baseline_stress) / step_stress);
  }
  return series;
}

RunAnalysis analyze_run(const RunInput& in, const AnalysisOptions& options) {
  RunAnalysis analysis;
  const std::size_t n =
      std::min({in.time.size(), in.load.size(), in.stress.size(), in.strain.size(), in.stage.size()});
  const RunInput input{in.sample,          in.stages,          in.time.first(n),  in.load.first(n),
                       in.stress.first(n), in.strain.first(n), in.stage.first(n), in.events_lost};
  const auto ranges = stage_ranges(input.stage, n);
  auto range_of = [&ranges](const StageRow& row) -> const SampleRange* {
    const auto it = ranges.find(row.index);
    return it == ranges.end() ? nullptr : &it->second;
  };
  const auto& rows = input.stages;

  for (std::size_t i = 1; i < rows.size(); ++i) {
    if (!is(rows[i], "hold", "strain") || !is(rows[i - 1], "step", "strain")) continue;
    const SampleRange* step = range_of(rows[i - 1]);
    const SampleRange* hold = range_of(rows[i]);
    if (step == nullptr || hold == nullptr) {
      analysis.notes.push_back(stage_label(rows[i]) + ": relaxation hold without samples (run ended early?)");
    } else if (input.events_lost && !boundaries_known(rows[i - 1], rows[i])) {
      analysis.notes.push_back(stage_label(rows[i]) +
                               ": not fitted: " + lost_boundary_text(rows[i - 1], rows[i]));
    } else if (step->first == 0) {
      analysis.notes.push_back(stage_label(rows[i]) + ": no sample before the step, so no baseline stress");
    } else {
      const RelaxationResult& result = analysis.relaxations.emplace_back(
          analyze_relaxation(input, rows[i - 1], rows[i], *step, *hold, options));
      // A compressive step that leaves the stress lower (or the reverse) was not carried by the specimen: its
      // Ds(t)/Ds(0) is no relaxation, though the fit still runs.
      if (result.step_strain * result.step_stress < 0.0)
        analysis.notes.push_back(stage_label(rows[i]) + ": the stress jumped by " +
                                 four_digits(result.step_stress * 1e-6) + " MPa against the strain step of " +
                                 four_digits(result.step_strain) +
                                 ": the specimen did not carry the step, so its fit is no relaxation");
    }
  }

  for (std::size_t c = 0; c < rows.size(); ++c) {
    if (rows[c].kind != "cycle") continue;
    const SampleRange* cycles = range_of(rows[c]);
    if (cycles == nullptr) {
      analysis.notes.push_back(stage_label(rows[c]) + ": cycle stage without samples (run ended early?)");
      continue;
    }
    analysis.compactions.push_back(analyze_cycles(input, rows[c], *cycles, options, analysis.notes));

    double peak_load = 0.0;
    for (std::size_t i = cycles->first; i <= cycles->last; ++i) {
      if (std::isfinite(input.load[i])) peak_load = std::max(peak_load, std::abs(input.load[i]));
    }
    const double near_zero = options.release_load_fraction * peak_load;
    auto stays_near_zero = [&](const SampleRange& range) {
      for (std::size_t i = range.first; i <= range.last; ++i) {
        if (!(std::abs(input.load[i]) <= near_zero)) return false;
      }
      return true;
    };
    for (std::size_t j = c + 1; j < rows.size() && rows[j].kind != "cycle"; ++j) {
      const bool load_path = is_force_control(rows[j].control) || rows[j].control == "position";
      const SampleRange* release = range_of(rows[j]);
      if (!load_path || release == nullptr) continue;
      if (!(std::abs(input.load[release->last]) <= near_zero)) continue;
      std::size_t height_row = j;
      const SampleRange* height_range = release;
      for (std::size_t k = j + 1; k < rows.size() && rows[k].kind != "cycle"; ++k) {
        const SampleRange* next = range_of(rows[k]);
        if (next == nullptr || !stays_near_zero(*next)) break;
        height_row = k;
        height_range = next;
      }
      ReleaseResult result;
      result.stage = rows[j].index;
      result.cycle_stage = rows[c].index;
      result.height_stage = rows[height_row].index;
      result.name = rows[j].name;
      result.final_load = input.load[height_range->last];
      result.final_height = mean_height_of_last(input, *height_range, options.release_average_samples);
      const double area = cylinder_area(input.sample.cup_diameter);
      result.volume_fraction =
          volume_fraction(input.sample.mass, input.sample.density, area, result.final_height);
      result.cycle_amplitude = rows[c].amplitude;
      result.cycle_control = rows[c].control;
      result.cycle_stress_amplitude = analysis.compactions.back().stress_amplitude;
      analysis.releases.push_back(result);
      break;
    }
  }
  return analysis;
}

}  // namespace pressrig::analysis
