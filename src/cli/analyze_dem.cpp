#include "cli/analyze_dem.hpp"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "analysis/sliding_correlation.hpp"
#include "dem_scene/dem_run_reader.hpp"

namespace pressrig::cli {

namespace {

std::string number(double value, const char* format = "%.4g") {
  if (!std::isfinite(value)) return "-";
  char text[40];
  std::snprintf(text, sizeof text, format, value);
  return text;
}

// NaN and infinities are not JSON numbers: null.
nlohmann::json json_number(double value) {
  return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(nullptr);
}

nlohmann::json to_json(const dem_scene::DemRunSummary& run, double start_time,
                       const std::vector<analysis::SlidingCorrelation>& correlations) {
  nlohmann::json doc;
  doc["file"] = run.path;
  doc["scene_name"] = run.attribute("scene_name");
  doc["continued_from"] = run.attribute("continued_from");
  doc["end_status"] = run.attribute("end_status");
  if (run.first && run.last) {
    doc["sliding_fraction"] = {
        {"first",
         {{"step", run.first->step}, {"time_s", run.first->time}, {"value", run.first->sliding_fraction}}},
        {"last",
         {{"step", run.last->step}, {"time_s", run.last->time}, {"value", run.last->sliding_fraction}}}};
  }
  doc["waiting_time_origin_s"] = json_number(start_time);
  nlohmann::json list = nlohmann::json::array();
  for (const analysis::SlidingCorrelation& c : correlations) {
    nlohmann::json entry = {{"waiting_time_s", c.waiting_time},
                            {"step", c.step},
                            {"contacts", c.contacts},
                            {"sliding_fraction", json_number(c.sliding_fraction)}};
    nlohmann::json points = nlohmann::json::array();
    for (const analysis::CorrelationPoint& p : c.points)
      points.push_back({{"lag_s", p.lag},
                        {"c", json_number(p.plain)},
                        {"c_normalized", json_number(p.normalized)},
                        {"contacts", p.contacts}});
    entry["points"] = points;
    const analysis::StretchedExponentialFit& f = c.fit;
    entry["fit"] = f.fitted ? nlohmann::json{{"model", "exp(-(t / tau_f)^beta)"},
                                             {"tau_f_s", f.tau},
                                             {"tau_f_error_s", json_number(f.tau_error)},
                                             {"beta", f.beta},
                                             {"beta_error", json_number(f.beta_error)},
                                             {"points", f.points},
                                             {"rms_residual", f.rms_residual}}
                            : nlohmann::json{{"message", f.message}};
    list.push_back(entry);
  }
  doc["sliding_correlation"] = list;
  return doc;
}

void write_text(std::ostream& out, const dem_scene::DemRunSummary& run, double start_time,
                const std::vector<analysis::SlidingCorrelation>& correlations, std::size_t snapshots) {
  out << "DEM run " << run.path << ": scene " << run.attribute("scene_name") << ", "
      << run.attribute("grains") << " grains, " << run.attribute("end_status");
  if (!run.attribute("continued_from").empty()) out << ", continued from " << run.attribute("continued_from");
  out << '\n';
  if (run.first && run.last)
    out << "sliding fraction (thermo): " << number(run.first->sliding_fraction) << " at step "
        << run.first->step << ", " << number(run.last->sliding_fraction) << " at step " << run.last->step
        << '\n';
  if (correlations.empty()) {
    out << "sliding correlation: needs at least two contact snapshots (record.contacts_every); this run has "
        << snapshots << '\n';
    return;
  }
  out << "sliding correlation C(t, t_w) = <s(t + t_w) . s(t_w)> (s = +1 sliding, -1 sticking) over the "
         "contacts\n"
         "present at both times, normalised (its correlation coefficient), fitted by exp(-(t / "
         "tau_f)^beta);\n"
         "t_w from the run's first row (t = "
      << number(start_time, "%.6g") << " s):\n";
  out << "  t_w [s]      step         contacts  sliding  C(next)  tau_f [s]                beta\n";
  for (const analysis::SlidingCorrelation& c : correlations) {
    char line[200];
    std::snprintf(line, sizeof line, "  %-12s %-12llu %-9zu %-8s %-8s ", number(c.waiting_time).c_str(),
                  static_cast<unsigned long long>(c.step), c.contacts,
                  number(c.sliding_fraction, "%.4f").c_str(),
                  c.points.size() > 1 ? number(c.points[1].normalized, "%.4f").c_str() : "-");
    out << line;
    if (c.fit.fitted)
      out << number(c.fit.tau) << " +- " << number(c.fit.tau_error, "%.2g") << "  "
          << number(c.fit.beta, "%.3f") << " +- " << number(c.fit.beta_error, "%.2g") << '\n';
    else
      out << "not fitted: " << c.fit.message << '\n';
  }
}

}  // namespace

void analyze_dem_run(const std::string& path, bool json, std::ostream& out) {
  const dem_scene::DemRunSummary run = dem_scene::read_dem_run(path);
  const dem_scene::DemContactTable table = dem_scene::read_dem_contacts(path);
  // t_w counts from the run's start: for a hold that continues a step strain, the end of the step
  const double start_time = run.first ? run.first->time : (table.time.empty() ? 0.0 : table.time.front());
  const std::vector<analysis::SlidingCorrelation> correlations =
      analysis::sliding_correlations({table.step, table.time, table.i, table.j, table.sliding}, start_time);
  if (json)
    out << to_json(run, start_time, correlations)
               .dump(2, ' ', false, nlohmann::json::error_handler_t::replace)
        << '\n';
  else
    write_text(out, run, start_time, correlations, run.contact_steps);
}

}  // namespace pressrig::cli
