#include "cli/inspect_dem.hpp"

#include <cstdint>
#include <cstdlib>
#include <exception>
#include <nlohmann/json.hpp>

#include "cli/exit_codes.hpp"
#include "cli/report_text.hpp"
#include "dem_scene/dem_run_reader.hpp"
#include "record/open_for_write_flag.hpp"
#include "record/run_recorder.hpp"
#include "record/writer_lock.hpp"

namespace pressrig::cli {

namespace {

using dem_scene::DemRunSummary;
using dem_scene::DemThermoPoint;

double double_attribute(const DemRunSummary& run, const char* name) {
  return std::strtod(run.attribute(name).c_str(), nullptr);
}

std::string thermo_text(const DemThermoPoint& row) {
  return "step " + std::to_string(row.step) + ", " + number(row.time, "s") + ": pressure " +
         number(row.pressure, "Pa") + ", kinetic energy " + number(row.kinetic_energy, "J") +
         ", coordination " + plain_number(row.coordination) + " (" +
         plain_number(row.coordination_without_rattlers) + " without rattlers), sliding fraction " +
         plain_number(row.sliding_fraction);
}

void print_text(const DemRunSummary& run, bool being_recorded, std::ostream& out) {
  const auto attribute = [&run](const char* name) { return run.attribute(name); };
  out << "run file        " << run.path << "\n"
      << "DEM scene       " << attribute("scene_name") << " (" << attribute("scene_file") << ")\n"
      << "scene sha256    " << attribute("scene_sha256") << "\n";
  if (!attribute("continued_from").empty()) {
    out << "continued from  " << attribute("continued_from");
    if (!attribute("continued_from_step").empty())
      out << " (step " << attribute("continued_from_step") << ", written "
          << attribute("continued_from_written_time") << " by a scene of sha256 "
          << attribute("continued_from_scene_sha256") << ")";
    out << "\n";
  }
  out << "started         " << attribute("start_time") << "\n";
  if (run.interrupted()) {
    out << "end status      " << running_file_status(being_recorded, "rows") << "\n";
  } else {
    out << "ended           " << attribute("end_time") << "\n"
        << "end status      " << attribute("end_status");
    if (attribute("end_status") == "blown_up") out << " at step " << attribute("blowup_step");
    if (!attribute("blowup_message").empty()) out << ": " << attribute("blowup_message");
    out << "\n";
  }
  const double dt = double_attribute(run, "time_step"), rayleigh = double_attribute(run, "rayleigh_time");
  out << "software        " << attribute("software_version") << "\n"
      << "grains          " << attribute("grains") << " on " << attribute("threads") << " thread(s)\n"
      << "time step       " << number(dt, "s") << " = " << plain_number(dt / rayleigh)
      << " Rayleigh times (t_R " << number(rayleigh, "s") << ", the grains' shortest)\n"
      << "steps           "
      << (run.interrupted() ? std::string("unknown (the run did not finish)") : attribute("steps_done"))
      << " of " << attribute("steps_requested") << "\n"
      << "thermo          " << run.thermo_rows << " rows\n";
  if (run.first) out << "  first         " << thermo_text(*run.first) << "\n";
  if (run.last) {
    out << "  last          " << thermo_text(*run.last) << "\n"
        << "  box           " << plain_number(run.last->box_length[0]) << " x "
        << plain_number(run.last->box_length[1]) << " x " << number(run.last->box_length[2], "m")
        << " at the last row\n";
  }
  out << "trajectories    " << run.trajectory_rows << " rows of " << run.tracked_grains << " grain(s)\n"
      << "contacts        " << run.contact_rows << " rows at " << run.contact_steps << " step(s)\n";
}

nlohmann::json thermo_json(const DemThermoPoint& row) {
  return {{"step", row.step},
          {"time", row.time},
          {"pressure", row.pressure},
          {"kinetic_energy", row.kinetic_energy},
          {"coordination", row.coordination},
          {"coordination_without_rattlers", row.coordination_without_rattlers},
          {"sliding_fraction", row.sliding_fraction},
          {"box_length", row.box_length}};
}

nlohmann::json to_json(const DemRunSummary& run, bool being_recorded) {
  nlohmann::json report;
  report["file"] = run.path;
  for (const char* name : {"format", "scene_name", "scene_file", "scene_sha256", "software_version",
                           "continued_from", "continued_from_scene_sha256", "continued_from_written_time",
                           "start_time", "end_time", "end_status", "blowup_message"})
    report[name] = run.attribute(name);
  report["continued_from_step"] =
      run.attribute("continued_from_step").empty()
          ? nlohmann::json()
          : nlohmann::json(integer_from_text<std::uint64_t>(run.attribute("continued_from_step")));
  for (const char* name :
       {"format_version", "grains", "threads", "steps_requested", "steps_done", "blowup_step"})
    report[name] = integer_from_text<std::uint64_t>(run.attribute(name));
  report["time_step"] = double_attribute(run, "time_step");
  report["rayleigh_time"] = double_attribute(run, "rayleigh_time");
  report["interrupted"] = run.interrupted() && !being_recorded;
  report["being_recorded"] = being_recorded;
  report["units"] = {{"time_step", "s"}, {"rayleigh_time", "s"},  {"time", "s"},
                     {"pressure", "Pa"}, {"kinetic_energy", "J"}, {"box_length", "m"}};
  report["thermo"] = {{"rows", run.thermo_rows}};
  if (run.first) report["thermo"]["first"] = thermo_json(*run.first);
  if (run.last) report["thermo"]["last"] = thermo_json(*run.last);
  report["trajectories"] = {{"rows", run.trajectory_rows}, {"grains", run.tracked_grains}};
  report["contacts"] = {{"rows", run.contact_rows}, {"steps", run.contact_steps}};
  return report;
}

}  // namespace

int inspect_exit_code(const std::string& path, std::ostream& err, const std::function<void()>& report) {
  try {
    report();
    return exit_ok;
  } catch (const record::RecorderError& error) {
    err << "pressrig inspect: " << error.what() << "\n";
    return exit_io_error;
  } catch (const std::exception& error) {
    err << "pressrig inspect: internal error reading '" << path << "': " << error.what() << "\n";
    return exit_internal_error;
  }
}

int inspect_dem_run(const std::string& path, bool json, std::ostream& out, std::ostream& err) {
  return inspect_exit_code(path, err, [&] {
    const DemRunSummary run = dem_scene::read_dem_run(path);
    // once, so that what stdout and stderr say agree even if the run ends meanwhile
    const bool being_recorded = run.interrupted() && record::WriterLock::held_on(path);
    if (json) {
      out << to_json(run, being_recorded).dump(2, ' ', false, nlohmann::json::error_handler_t::replace)
          << "\n";
    } else {
      print_text(run, being_recorded, out);
    }
    if (being_recorded)
      err << "pressrig inspect: '" << path << "' is still being recorded\n";
    else if (run.interrupted())
      err << interrupted_run_note(path, record::write_mark(path) == record::WriteMark::open_for_swmr_write);
  });
}

}  // namespace pressrig::cli
