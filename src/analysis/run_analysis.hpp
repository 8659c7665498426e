// Analysis of a whole recorded run: finds the relaxation holds, cycle stages and releases in the plan and
// runs the fits on their samples.
//
// Lifecycle: stateless; analyze_run() reads the columns it is given (it keeps no reference) and returns plain
// results. Pure, safe from any thread, never throws on bad data: each result carries its own status/message.
// Knows nothing of HDF5: `pressrig analyze` (src/cli/cmd_analyze.cpp) copies a RunFile into a RunInput.
//
// Stage identification (from the plan rows, the /plan table):
//   relaxation hold: a "hold" stage in "strain" control directly after a "step" stage in "strain" control;
//     baseline = stress of the last sample before the step; t = 0 at the hold's start_time, where the step
//     reached its target, and Ds(0) from the sample of that tick (the hold's first; the step's last sample
//     when the hold has none there or its start is unknown); the fit starts at t = the step's duration
//     (start_time to start_time; from the baseline sample when the step's start is unknown).
//   cycle stage: any "cycle" stage; t = 0 at its start_time (the first sample's time when unknown).
//   With events_lost, a relaxation hold whose step or hold has no start_time is not fitted (a note says
//   so): its t = 0, Ds(0) and step duration all come from those boundaries.
//   release: after a cycle stage (and before the next one), the first "load"/"stress"/"position" stage whose
//     last sample's |load| is below release_load_fraction of the cycle stage's peak load. Its final height is
//     taken at the end of the last directly following stage that stays below that load (a settle hold at
//     ~0, the paper's point D), else at the end of the release itself.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "analysis/compaction.hpp"
#include "analysis/relaxation_fit.hpp"

namespace pressrig::analysis {

// One row of the plan, as recorded: kind "ramp" | "hold" | "cycle" | "step", control "position" | "load" |
// "stress" | "strain"; values in SI of the frame's mode (stress stages run as load control: N).
struct StageRow {
  std::uint32_t index = 0;
  std::string name;
  std::string kind;
  std::string control;
  double mean = not_available;
  double amplitude = not_available;
  double frequency = not_available;   // Hz
  double start_time = not_available;  // s, frame clock, from the stage_start event; NaN: first sample's time
};

struct SampleDescription {
  double height = 0.0;        // m, initial fill height = strain gauge length
  double cup_diameter = 0.0;  // m
  double mass = 0.0;          // kg, 0 when unknown
  double density = 0.0;       // kg/m^3, 0 when unknown
};

// Sample columns, all the same length, in time order.
struct RunInput {
  SampleDescription sample;
  std::vector<StageRow> stages;
  std::span<const double> time, load, stress, strain;
  std::span<const std::uint32_t> stage;
  // The file lost the end of its /events (a damaged file: rows of zeros): a stage without a start_time may
  // have had one there, so a figure that needs a stage boundary cannot be told from one taken at the wrong
  // place.
  bool events_lost = false;
};

struct AnalysisOptions {
  RelaxationFitOptions relaxation;
  // Fit a relaxation hold only from t >= the step's duration (see RelaxationFitOptions::min_time).
  bool skip_step_duration = true;
  double compaction_window_fraction = 0.1;  // the -ln t slope uses t >= this fraction of the cycle stage
  double release_load_fraction = 0.05;
  std::size_t release_average_samples = 10;  // final height: mean over the release's last samples
};

struct RelaxationResult {
  std::uint32_t hold_stage = 0;
  std::uint32_t step_stage = 0;
  std::string name;
  double baseline_stress = not_available;  // Pa
  double step_stress = not_available;      // Ds(0), Pa
  double step_strain = not_available;      // strain change over the step
  double step_end_time = not_available;    // s, frame clock: t = 0 of the fit (the hold's stage_start)
  double step_duration = not_available;    // s, stage_start of the step to that of the hold
  RelaxationFit fit;
};

struct CompactionResult {
  std::uint32_t stage = 0;
  std::string name;
  std::string control;
  double mean = not_available;  // SI of the control (N for load/stress)
  double amplitude = not_available;
  double stress_amplitude = not_available;  // Pa, for load/stress control
  double frequency = not_available;
  double duration = not_available;  // s, from the samples
  // What the frame did, from the samples (load for load/stress control, in N; strain for strain control; not
  // available for position control): the mean, and sqrt(2) x the RMS deviation from it, a sine's amplitude.
  double measured_mean = not_available;
  double measured_amplitude = not_available;
  double samples_per_cycle = not_available;
  WindowAverages height;            // m, per cycle
  LogSlope slope;                   // of height: m per e-fold of time
  Estimate strain_slope;            // slope / sample height: strain per e-fold
};

struct ReleaseResult {
  std::uint32_t stage = 0;
  std::uint32_t cycle_stage = 0;
  std::uint32_t height_stage = 0;  // the stage whose last samples give the final height
  std::string name;
  double final_load = not_available;    // N
  double final_height = not_available;  // m
  double volume_fraction = not_available;
  double cycle_amplitude = not_available;         // SI of the cycle's control
  std::string cycle_control;                      // that control ("" when there is no cycle)
  double cycle_stress_amplitude = not_available;  // Pa
};

struct RunAnalysis {
  std::vector<RelaxationResult> relaxations;
  std::vector<CompactionResult> compactions;
  std::vector<ReleaseResult> releases;
  std::vector<std::string> notes;  // stages recognised but skipped, and why
  // How many of the first notes concern the whole file (damage, an early end): read before any figure.
  std::size_t headline_notes = 0;
  bool empty() const { return relaxations.empty() && compactions.empty() && releases.empty(); }
};

RunAnalysis analyze_run(const RunInput& input, const AnalysisOptions& options = {});

// Ds(t)/Ds(0) for the samples [hold_begin, hold_end) with t from `step_end`; the building block of
// analyze_run, public for tests.
struct RelaxationSeries {
  std::vector<double> t, ratio;
};
RelaxationSeries relaxation_series(std::span<const double> time, std::span<const double> stress,
                                   double baseline_stress, double step_stress, double step_end_time,
                                   std::size_t hold_begin, std::size_t hold_end);

}  // namespace pressrig::analysis
