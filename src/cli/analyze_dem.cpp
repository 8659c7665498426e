#include "cli/analyze_dem.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "analysis/sliding_correlation.hpp"
#include "dem_scene/dem_run_reader.hpp"

namespace pressrig::cli {

namespace {

std::string formatted(double value, const char* format = "%.4g") {
  if (!std::isfinite(value)) return "-";
  char text[40];
  std::snprintf(text, sizeof text, format, value);
  return text;
}

// NaN and infinities are not JSON numbers: null.
nlohmann::json json_number(double value) {
  return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(nullptr);
}

// The waiting times at which too few contacts slide to correlate (no points, see sliding_correlations),
// counted once rather than listed: an impact's thousands of snapshots of one contact are all of them.
struct TooFewSliding {
  std::size_t waiting_times = 0;
  double first = 0.0, last = 0.0;  // t_w [s]
  std::size_t most_sliding = 0;    // contacts sliding at any of them

  explicit TooFewSliding(const std::vector<analysis::SlidingCorrelation>& correlations) {
    for (const analysis::SlidingCorrelation& c : correlations) {
      if (!c.points.empty()) continue;
      if (waiting_times++ == 0) first = c.waiting_time;
      last = c.waiting_time;
      most_sliding = std::max(most_sliding, c.sliding);
    }
  }
  std::string text() const {
    const std::string most =
        most_sliding == 1 ? "1 contact slides" : std::to_string(most_sliding) + " contacts slide";
    return (waiting_times == 1 ? "1 t_w (" + formatted(first) + " s)"
                               : std::to_string(waiting_times) + " t_w (" + formatted(first) + " to " +
                                     formatted(last) + " s)") +
           " not correlated: at most " + most + " at any of them, fewer than the " +
           std::to_string(analysis::min_sliding_contacts_to_fit) + " a fit needs";
  }
};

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
    if (c.points.empty()) continue;  // in "too_few_sliding"
    nlohmann::json entry = {{"waiting_time_s", c.waiting_time},
                            {"step", c.step},
                            {"contacts", c.contacts},
                            {"ambiguous_contacts", c.ambiguous},
                            {"sliding_fraction", json_number(c.sliding_fraction)}};
    nlohmann::json points = nlohmann::json::array();
    for (const analysis::CorrelationPoint& p : c.points)
      points.push_back({{"lag_s", json_number(p.lag)},
                        {"c", json_number(p.plain)},
                        {"c_normalized", json_number(p.normalized)},
                        {"persistence", json_number(p.persistence)},
                        {"sliding_fraction", json_number(p.sliding_fraction)},
                        {"contacts", p.contacts}});
    entry["points"] = points;
    const analysis::StretchedExponentialFit& f = c.fit;
    entry["fit"] = f.fitted ? nlohmann::json{{"model", "exp(-(t / tau_f)^beta)"},
                                             {"tau_f_s", f.tau},
                                             {"tau_f_error_s", json_number(f.tau_error)},
                                             {"beta", f.beta},
                                             {"beta_error", json_number(f.beta_error)},
                                             {"points", f.points},
                                             {"rms_residual", f.rms_residual},
                                             {"tau_f_beyond_lags", f.beyond_lags}}
                            : nlohmann::json{{"message", f.message}};
    list.push_back(entry);
  }
  doc["sliding_correlation"] = list;
  const TooFewSliding few(correlations);
  doc["too_few_sliding"] = {{"waiting_times", few.waiting_times},
                            {"first_waiting_time_s", few.waiting_times ? json_number(few.first) : nullptr},
                            {"last_waiting_time_s", few.waiting_times ? json_number(few.last) : nullptr},
                            {"most_sliding_contacts", few.most_sliding},
                            {"min_sliding_contacts", analysis::min_sliding_contacts_to_fit}};
  if (few.waiting_times) doc["too_few_sliding"]["message"] = few.text();
  return doc;
}

void write_text(std::ostream& out, const dem_scene::DemRunSummary& run, double start_time,
                const std::vector<analysis::SlidingCorrelation>& correlations, const std::string& note) {
  out << "DEM run " << run.path << ": scene " << run.attribute("scene_name") << ", "
      << run.attribute("grains") << (run.attribute("grains") == "1" ? " grain, " : " grains, ")
      << run.attribute("end_status");
  if (!run.attribute("continued_from").empty()) out << ", continued from " << run.attribute("continued_from");
  out << '\n';
  if (run.first && run.last)
    out << "sliding fraction (thermo): " << formatted(run.first->sliding_fraction) << " at step "
        << run.first->step << ", " << formatted(run.last->sliding_fraction) << " at step " << run.last->step
        << '\n';
  if (!note.empty()) out << "note: " << note << '\n';
  if (correlations.empty()) return;
  out << "sliding correlation C(t, t_w) = <s(t + t_w) . s(t_w)> (s = +1 sliding, -1 sticking) over the "
         "contacts\n"
         "present at both times, normalised (its correlation coefficient: it falls as the sliding fraction\n"
         "does, as well as with lost memory; persistence, the share of t_w's sliding contacts still "
         "sliding,\n"
         "tells them apart), fitted by exp(-(t / tau_f)^beta);\n"
         "t_w from the run's first row (t = "
      << formatted(start_time, "%.6g") << " s); C and persistence at the next snapshot:\n";
  const TooFewSliding few(correlations);
  if (few.waiting_times < correlations.size())
    out << "  t_w [s]      step         contacts  sliding  C(next)  persist  tau_f [s]              beta\n";
  std::size_t ambiguous = 0;
  for (const analysis::SlidingCorrelation& c : correlations) {
    ambiguous = std::max(ambiguous, c.ambiguous);
    if (c.points.empty()) continue;  // summarised below
    const bool next = c.points.size() > 1;
    char line[200];
    std::snprintf(line, sizeof line, "  %-12s %-12llu %-9zu %-8s %-8s %-8s ",
                  formatted(c.waiting_time).c_str(), static_cast<unsigned long long>(c.step), c.contacts,
                  formatted(c.sliding_fraction, "%.4f").c_str(),
                  next ? formatted(c.points[1].normalized, "%.4f").c_str() : "-",
                  next ? formatted(c.points[1].persistence, "%.4f").c_str() : "-");
    out << line;
    if (c.fit.fitted)
      out << formatted(c.fit.tau) << " +- " << formatted(c.fit.tau_error, "%.2g") << "  "
          << formatted(c.fit.beta, "%.3f") << " +- " << formatted(c.fit.beta_error, "%.2g")
          << (c.fit.beyond_lags ? "  (tau_f beyond the last lag: extrapolated)" : "") << '\n';
    else
      out << "not fitted: " << c.fit.message << '\n';
  }
  if (few.waiting_times) out << "  " << few.text() << '\n';
  if (ambiguous > 0)
    out << "up to " << ambiguous << " contacts a snapshot left out: their grain pair touches more than once "
        << "(through two periodic images), and the table does not say which is which\n";
}

// Why the table gives no correlation, or what was left out of it; "" when nothing needs saying.
std::string table_note(const dem_scene::DemRunSummary& run, std::size_t snapshots, bool dropped_last,
                       bool correlated) {
  if (!correlated && snapshots >= 2)
    return "the contact table's rows are not in step order: a damaged file, no correlation given";
  if (!correlated)
    return "the sliding correlation needs at least two contact snapshots (record.contacts_every); this run "
           "has " +
           std::to_string(snapshots);
  if (dropped_last)
    return "the file was never finished (" + run.attribute("end_status") +
           "): its last snapshot, which may be incomplete, is left out";
  return "";
}

}  // namespace

void analyze_dem_run(const std::string& path, bool json, std::ostream& out) {
  const dem_scene::DemRunSummary run = dem_scene::read_dem_run(path);
  dem_scene::DemContactTable table = dem_scene::read_dem_contacts(path);
  std::size_t snapshots = 0;
  for (std::size_t row = 0; row < table.step.size(); ++row)
    snapshots += row == 0 || table.step[row] != table.step[row - 1];
  // A file still being written (or killed) may have its last snapshot cut short at its last flush.
  const bool drop_last = run.interrupted() && snapshots >= 1;
  if (drop_last) {
    std::size_t keep = table.step.size();
    while (keep > 0 && table.step[keep - 1] == table.step.back()) --keep;
    table.truncate(keep);
    --snapshots;
  }
  // t_w counts from the run's start: for a hold that continues a step strain, the end of the step
  const double start_time = run.first ? run.first->time : (table.time.empty() ? 0.0 : table.time.front());
  const std::vector<analysis::SlidingCorrelation> correlations =
      analysis::sliding_correlations({table.step, table.time, table.i, table.j, table.sliding}, start_time);
  const std::string note = table_note(run, snapshots, drop_last, !correlations.empty());
  if (json) {
    nlohmann::json doc = to_json(run, start_time, correlations);
    doc["note"] = note;
    out << doc.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
  } else {
    write_text(out, run, start_time, correlations, note);
  }
}

}  // namespace pressrig::cli
