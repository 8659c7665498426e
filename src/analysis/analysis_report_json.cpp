#include <cmath>

#include "analysis/analysis_report.hpp"

namespace pressrig::analysis {
namespace {

using nlohmann::json;

json number(double x) {
  return std::isfinite(x) ? json(x) : json(nullptr);
}

json estimate(const Estimate& e) {
  return {{"value", number(e.value)}, {"standard_error", number(e.standard_error)}};
}

json relaxation(const RelaxationResult& r) {
  const RelaxationFit& f = r.fit;
  return {
      {"hold_stage", r.hold_stage},
      {"step_stage", r.step_stage},
      {"name", r.name},
      {"baseline_stress_Pa", number(r.baseline_stress)},
      {"step_stress_Pa", number(r.step_stress)},
      {"step_strain", number(r.step_strain)},
      {"step_end_time_s", number(r.step_end_time)},
      {"step_duration_s", number(r.step_duration)},
      {"model", "Ds(t)/Ds(0) = A + B exp(-t/tau1) - C ln(t/1 s)"},
      {"fit",
       {{"status", to_string(f.status)},
        {"exponential_resolved", f.exponential_resolved},
        {"A", estimate(f.A)},
        {"B", estimate(f.B)},
        {"C", estimate(f.C)},
        {"tau1_s", estimate(f.tau1)},
        {"residual_rms", number(f.residual_rms)},
        {"points", f.points},
        {"usable_samples", f.usable_samples},
        {"rejected_samples", f.rejected_samples},
        {"early_samples", f.early_samples},
        {"t_first_s", number(f.t_first)},
        {"t_last_s", number(f.t_last)},
        {"C_first_half", estimate(f.early_C)},
        {"C_second_half", estimate(f.late_C)},
        {"C_halves_from_s", number(f.halves_from)},
        {"C_halves_split_s", number(f.halves_split)},
        {"message", f.message}}},
  };
}

// The unit of a /plan row's values, those of the frame mode its control runs in (a stress stage runs in load
// control): the one pair of keys whose unit a key cannot name, `mean_si` and `amplitude_si`, says it beside.
const char* mode_unit(const std::string& control) {
  if (control == "position") return "m";
  if (control == "load" || control == "stress") return "N";
  return "1";
}

json compaction(const CompactionResult& c) {
  const LogSlope& s = c.slope;
  return {
      {"stage", c.stage},
      {"name", c.name},
      {"control", c.control},
      {"mean_si", number(c.mean)},
      {"amplitude_si", number(c.amplitude)},
      {"mean_amplitude_units", mode_unit(c.control)},
      {"stress_amplitude_Pa", number(c.stress_amplitude)},
      {"frequency_Hz", number(c.frequency)},
      {"duration_s", number(c.duration)},
      {"measured_mean_si", number(c.measured_mean)},  // N for load/stress control, as mean_si
      {"measured_amplitude_si", number(c.measured_amplitude)},
      {"samples_per_cycle", number(c.samples_per_cycle)},
      {"model", "h(t) = h1 - b ln(t/1 s), cycle-averaged height, t from the stage start"},
      {"log_slope",
       {{"status", s.status == LogSlopeStatus::ok        ? "ok"
                   : s.status == LogSlopeStatus::aliased ? "aliased"
                                                         : "too_few_points"},
        {"b_m_per_efold", estimate(s.slope)},
        {"b_strain_per_efold", estimate(c.strain_slope)},
        {"h1_m", estimate(s.intercept)},
        {"window_start_s", number(s.window_start)},
        {"window_end_s", number(s.window_end)},
        {"points", s.points},
        {"residual_rms_m", number(s.residual_rms)},
        {"b_first_half_m_per_efold", estimate(s.early_slope)},
        {"b_second_half_m_per_efold", estimate(s.late_slope)},
        {"message", s.message}}},
      {"cycle_averages", {{"t_s", c.height.t}, {"height_m", c.height.value}}},
  };
}

json release(const ReleaseResult& r) {
  return {
      {"stage", r.stage},
      {"cycle_stage", r.cycle_stage},
      {"height_stage", r.height_stage},
      {"name", r.name},
      {"final_load_N", number(r.final_load)},
      {"final_height_m", number(r.final_height)},
      {"volume_fraction", number(r.volume_fraction)},
      {"cycle_amplitude_si", number(r.cycle_amplitude)},
      {"cycle_amplitude_units", mode_unit(r.cycle_control)},
      {"cycle_stress_amplitude_Pa", number(r.cycle_stress_amplitude)},
  };
}

}  // namespace

json to_json(const RunAnalysis& analysis, const SampleDescription& sample, const std::string& path) {
  json out;
  out["file"] = path;
  out["sample"] = {{"height_m", number(sample.height)},
                   {"cup_diameter_m", number(sample.cup_diameter)},
                   {"mass_kg", number(sample.mass)},
                   {"density_kg_per_m3", number(sample.density)}};
  out["nothing_to_analyse"] = analysis.empty();
  out["relaxations"] = json::array();
  for (const auto& r : analysis.relaxations) out["relaxations"].push_back(relaxation(r));
  out["compactions"] = json::array();
  for (const auto& c : analysis.compactions) out["compactions"].push_back(compaction(c));
  out["releases"] = json::array();
  json ladder = json::array();
  for (const auto& r : analysis.releases) {
    out["releases"].push_back(release(r));
    ladder.push_back({{"cycle_stage", r.cycle_stage},
                      {"stress_amplitude_Pa", number(r.cycle_stress_amplitude)},
                      {"volume_fraction", number(r.volume_fraction)}});
  }
  out["volume_fraction_vs_amplitude"] = ladder;
  out["notes"] = analysis.notes;
  return out;
}

}  // namespace pressrig::analysis
