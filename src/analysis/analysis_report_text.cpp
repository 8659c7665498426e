#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ostream>

#include "analysis/analysis_report.hpp"

namespace pressrig::analysis {
namespace {

// printf-style formatting (g++ 12 has no <format>); NaN prints as "n/a".
template <typename... Values>
std::string format(const char* pattern, Values... values) {
  char buffer[256];
  std::snprintf(buffer, sizeof buffer, pattern, values...);
  return buffer;
}

std::string value(double x, const char* pattern = "%.4g") {
  return std::isnan(x) ? "n/a" : format(pattern, x);
}

std::string estimate(const Estimate& e, const char* pattern = "%.4g") {
  return value(e.value, pattern) + " +- " + value(e.standard_error, "%.2g");
}

std::string quoted(const std::string& name) {
  return name.empty() ? "" : " \"" + name + "\"";
}

void write_relaxations(std::ostream& out, const RunAnalysis& analysis) {
  if (analysis.relaxations.empty()) return;
  out << "\nRelaxation holds: Ds(t)/Ds(0) = A + B exp(-t/tau1) - C ln t, t in s from the end of the step\n";
  for (const RelaxationResult& r : analysis.relaxations) {
    const RelaxationFit& f = r.fit;
    out << "  stage " << r.hold_stage << quoted(r.name) << " after step stage " << r.step_stage
        << ": baseline " << value(r.baseline_stress * 1e-6) << " MPa, Ds(0) " << value(r.step_stress * 1e-6)
        << " MPa, step strain " << value(r.step_strain, "%.3g") << " in " << value(r.step_duration, "%.3g")
        << " s\n";
    out << "    fit " << to_string(f.status) << ": ";
    if (f.status == RelaxationFitStatus::ok || f.status == RelaxationFitStatus::log_only) {
      out << "A = " << estimate(f.A);
      if (f.exponential_resolved) out << "  B = " << estimate(f.B);
      out << "  C = " << estimate(f.C, "%.3g");
      if (f.exponential_resolved) out << "  tau1 = " << estimate(f.tau1, "%.3g") << " s";
      out << "\n";
      out << "    rms " << value(f.residual_rms, "%.2g") << ", " << f.points << " log-spaced points from "
          << f.usable_samples << " samples (" << f.early_samples << " within the step's duration, "
          << value(r.step_duration, "%.3g") << " s, after its end left out), t = " << value(f.t_first, "%.3g")
          << " .. " << value(f.t_last, "%.4g") << " s\n";
    } else {
      out << "no fit\n";
    }
    if (!f.message.empty()) out << "    " << f.message << "\n";
  }
}

void write_compactions(std::ostream& out, const RunAnalysis& analysis) {
  if (analysis.compactions.empty()) return;
  out << "\nCycle stages: cycle-averaged height h = h1 - b ln t, t in s from the stage start\n";
  for (const CompactionResult& c : analysis.compactions) {
    out << "  stage " << c.stage << quoted(c.name) << ": " << c.control << " amplitude ";
    if (c.control == "stress" && !std::isnan(c.stress_amplitude)) {
      out << value(c.stress_amplitude * 1e-6) << " MPa";
    } else {  // a load cycle's amplitude is a load, with the stress it makes beside it
      out << value(c.amplitude) << (c.control == "position" ? " m" : c.control == "load" ? " N" : "");
      if (!std::isnan(c.stress_amplitude)) out << " (stress " << value(c.stress_amplitude * 1e-6) << " MPa)";
    }
    out << ", " << value(c.frequency) << " Hz, " << c.height.t.size() << " cycle averages over "
        << value(c.duration) << " s\n";
    if (!std::isnan(c.measured_amplitude)) {  // what the frame did, in the unit the stage was given in
      const bool force = c.control == "load" || c.control == "stress";
      out << "    measured: ";
      if (c.control == "stress" && !std::isnan(c.stress_amplitude) && c.amplitude > 0.0) {
        // the load columns as stress, by the ratio the plan converted the stress with (the sample area)
        const double per_newton = c.stress_amplitude / c.amplitude * 1e-6;
        out << "amplitude " << value(c.measured_amplitude * per_newton) << " MPa, mean "
            << value(c.measured_mean * per_newton) << " MPa";
      } else {
        out << "amplitude " << value(c.measured_amplitude) << (force ? " N" : "") << ", mean "
            << value(c.measured_mean) << (force ? " N" : "");
      }
      out << ", " << value(c.samples_per_cycle, "%.3g") << " samples per cycle\n";
    }
    const LogSlope& s = c.slope;
    if (s.status == LogSlopeStatus::ok) {
      out << "    b = " << estimate(s.slope, "%.4g") << " m per e-fold of time (strain "
          << estimate(c.strain_slope, "%.4g")
          << " per e-fold), h1 = " << value(s.intercept.value * 1e3, "%.6g") << " mm\n";
      out << "    window t = " << value(s.window_start) << " .. " << value(s.window_end)
          << " s (t >= " << value(100.0 * s.window_start / c.duration, "%.3g") << "% of the stage), "
          << s.points << " points, rms " << value(s.residual_rms, "%.2g")
          << " m; +- is the fit's alone, a lower bound (docs/analysis.md)\n";
      if (!s.message.empty()) out << "    " << s.message << "\n";
    } else {
      out << "    no slope: " << s.message << "\n";
    }
  }
}

void write_releases(std::ostream& out, const RunAnalysis& analysis) {
  if (analysis.releases.empty()) return;
  out << "\nReleases: height = fill height * (1 - strain), mean of the last 10 samples of the release or of "
         "the ~0-load settle after it\n";
  for (const ReleaseResult& r : analysis.releases) {
    out << "  stage " << r.stage << quoted(r.name) << " after cycle stage " << r.cycle_stage << " (amplitude "
        << (r.cycle_control == "stress" && !std::isnan(r.cycle_stress_amplitude)
                ? value(r.cycle_stress_amplitude * 1e-6) + " MPa"
                : value(r.cycle_amplitude) + (r.cycle_control == "position" ? " m"
                                              : r.cycle_control == "load"   ? " N"
                                                                            : ""))
        << ")" << (r.height_stage != r.stage ? ", at the end of stage " + std::to_string(r.height_stage) : "")
        << ": final load " << value(r.final_load, "%.3g") << " N, height "
        << value(r.final_height * 1e3, "%.5g") << " mm, volume fraction "
        << (!std::isnan(r.volume_fraction) ? value(r.volume_fraction, "%.4f")
            : std::isnan(r.final_height)   ? std::string("n/a (no finite strain reading at the end)")
                                           : std::string("n/a (sample mass or density unknown)"))
        << "\n";
  }
  if (analysis.releases.size() < 2) return;
  out << "\nVolume fraction vs amplitude (ladder, in run order)\n";
  out << "  cycle stage  amplitude (MPa)  volume fraction  height (mm)\n";
  for (const ReleaseResult& r : analysis.releases) {
    out << format("  %11u  %15s  %15s  %11s\n", r.cycle_stage, value(r.cycle_stress_amplitude * 1e-6).c_str(),
                  value(r.volume_fraction, "%.4f").c_str(), value(r.final_height * 1e3, "%.5g").c_str());
  }
}

}  // namespace

void write_text_report(std::ostream& out, const RunAnalysis& analysis, const SampleDescription& sample,
                       const std::string& path) {
  out << "Analysis of " << path << "\n";
  out << "  sample: fill height " << value(sample.height * 1e3) << " mm, cup diameter "
      << value(sample.cup_diameter * 1e3) << " mm, mass "
      << (sample.mass > 0.0 ? value(sample.mass) + " kg" : "unknown") << ", grain density "
      << (sample.density > 0.0 ? value(sample.density) + " kg/m^3" : "unknown") << "\n";
  const std::size_t headline = std::min(analysis.headline_notes, analysis.notes.size());
  if (headline > 0) {  // before the figures they qualify, not after them
    out << "\nRead first\n";
    for (std::size_t i = 0; i < headline; ++i) out << "  " << analysis.notes[i] << "\n";
  }
  if (analysis.empty()) {
    // A run cut short can plan such stages and record none of them: the notes name those.
    out << "Nothing to analyse: no relaxation hold (strain hold after a strain step), cycle stage or release "
           "with samples in this run"
        << (analysis.notes.size() > headline ? "; see the notes below.\n"
            : headline > 0                   ? "; see above.\n"
                                             : ".\n");
  }
  write_relaxations(out, analysis);
  write_compactions(out, analysis);
  write_releases(out, analysis);
  if (analysis.notes.size() > headline) {
    out << "\nNotes\n";
    for (std::size_t i = headline; i < analysis.notes.size(); ++i) out << "  " << analysis.notes[i] << "\n";
  }
}

}  // namespace pressrig::analysis
