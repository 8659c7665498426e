// `pressrig inspect FILE.h5 [--json]`: summary of a run file, as text or JSON.
#include <algorithm>
#include <cstdint>
#include <exception>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "cli/commands.hpp"
#include "cli/exit_codes.hpp"
#include "cli/inspect_dem.hpp"
#include "cli/inspect_dem_state.hpp"
#include "cli/report_text.hpp"
#include "dem_scene/dem_run_file.hpp"
#include "dem_scene/dem_state_file.hpp"
#include "protocol/json_text.hpp"
#include "record/h5_read.hpp"
#include "record/open_for_write_flag.hpp"
#include "record/run_file.hpp"
#include "record/run_summary.hpp"
#include "record/writer_lock.hpp"

namespace pressrig::cli {

namespace {

constexpr const char* usage_text =
    "usage: pressrig inspect FILE.h5 [--json]\n"
    "Summarizes a pressrig run file: protocol, times, end status (and whether the run was interrupted),\n"
    "press, sample, samples per stage, events, load and stress ranges. For the file of a `pressrig dem`\n"
    "run: its scene, end status, grains, time step, steps, tables and first and last thermo rows. For a\n"
    "DEM state file (--state-out): its scene, time, grains, contacts, box and walls.\n"
    "  --json   print the same as one JSON object\n"
    "  --help   print this help\n"
    "exit codes: 0 summarised (an interrupted run too, said on stderr), 5 not a readable or not a pressrig\n"
    "run file (damaged, truncated, foreign; a DAMAGED run file that still opens is summarised all the same,\n"
    "and said so on stderr), 64 bad arguments, 1 internal error\n";

struct InspectOptions {
  std::string path;
  bool json = false;
  bool help = false;
};

// Returns an error message, or "" when the arguments are usable.
std::string parse(const Args& args, InspectOptions& options) {
  for (const auto& arg : args) {
    if (arg == "--json") {
      options.json = true;
    } else if (arg == "--help" || arg == "-h") {
      options.help = true;
    } else if (arg.size() > 1 && arg[0] == '-') {
      return "unknown option '" + arg + "'";
    } else if (!options.path.empty()) {
      return "one run file expected, got '" + options.path + "' and '" + arg + "'";
    } else {
      options.path = arg;
    }
  }
  if (options.path.empty() && !options.help) return "missing run file";
  return "";
}

// The lines of a one-per-line attribute: the --set overrides of the run (protocol_overrides), the specimen's
// parameters and their overrides. Two runs of one protocol file with different overrides or bases (below) are
// different runs.
std::vector<std::string> lines_of(const record::RunFile& run, const char* attribute) {
  std::vector<std::string> lines;
  const std::string all = run.attribute(attribute);
  for (std::size_t start = 0; start < all.size();) {
    const std::size_t end = std::min(all.find('\n', start), all.size());
    if (end > start) lines.push_back(all.substr(start, end - start));
    start = end + 1;
  }
  return lines;
}

struct BaseFile {
  std::string path, sha256;
};
std::vector<BaseFile> bases_of(const record::RunFile& run) {
  std::vector<BaseFile> bases;
  // 0 when absent; a chain holds at most 8 (docs/protocol-format.md), so a damaged count cannot run on
  const auto count =
      std::min<std::int64_t>(integer_from_text<std::int64_t>(run.attribute("protocol_extends")), 8);
  for (std::int64_t n = 1; n <= count; ++n) {
    const std::string prefix = "protocol_base" + std::to_string(n) + "_";
    bases.push_back({run.attribute(prefix + "path"), run.attribute(prefix + "sha256")});
  }
  return bases;
}

// Rows or events past the valid table in a file whose run finished: the file was damaged, or cut and extended
// again (`truncate -s`), and what the summary below counts is what was before it. "" for an intact file.
std::string damage_held(const record::RunFile& run, const record::RunSummary& summary) {
  if (summary.interrupted || (run.unwritten_rows() == 0 && run.unwritten_events() == 0)) return "";
  std::string held;
  if (run.unwritten_rows())
    held = "the sample datasets hold " + std::to_string(run.unwritten_rows()) +
           " rows after the last valid sample that are no samples (fill values, zeros, or rows out of order)";
  if (run.unwritten_events())
    held += std::string(held.empty() ? "" : ", and ") + "/events holds " +
            std::to_string(run.unwritten_events()) + " rows without a kind after its last event";
  return held;
}

std::string damage_note(const record::RunFile& run, const record::RunSummary& summary) {
  const std::string held = damage_held(run, summary);
  if (held.empty()) return "";
  // a failed run may have kept, as the evidence of its failure, a sample the frame sent without a valid time
  const std::string cause =
      summary.end_status == "failed"
          ? "the run failed, and may have kept a bad sample as evidence of it; or the file "
            "was damaged (cut short and extended by `truncate -s`)"
          : "the file was damaged: cut short and extended by `truncate -s`, or written over";
  return "DAMAGED: " + held + ": " + cause + ". What is shown is what comes before them";
}

// A stage the protocol's end fell in holds samples past it, until the stop reached the frame (a frame that
// held on its watchdog streamed 10 s of its hold, tagged with the cycle stage it had held in).
std::string after_ending_text(const record::StageSummary& stage, const record::RunSummary& summary) {
  if (stage.samples_after_ending == 0 || !summary.ending) return "";
  return "; ended by " + summary.ending->kind + " at " + number(summary.ending->time, "s") + ": " +
         std::to_string(stage.samples - stage.samples_after_ending) + " samples to then, " +
         std::to_string(stage.samples_after_ending) + " after it, before the safe ending began";
}

// The engine tags its unload with the index after the plan's last stage.
bool is_safe_ending(const record::RunFile& run, const record::StageSummary& stage) {
  return !stage.in_plan && stage.stage == run.plan().size();
}

std::string stage_label(const record::RunFile& run, const record::StageSummary& stage) {
  if (is_safe_ending(run, stage)) return "(safe ending: the engine's unload)";
  return stage.in_plan ? stage.name : "(not in plan)";
}

struct StageCounts {
  std::size_t planned_with_samples = 0;
  bool safe_ending = false;
  std::vector<std::uint32_t> stray;  // tags of no stage of the plan, nor the safe ending
};

StageCounts count_stages(const record::RunFile& run, const record::RunSummary& summary) {
  StageCounts counts;
  for (const auto& stage : summary.stages) {
    if (stage.in_plan)
      ++counts.planned_with_samples;
    else if (is_safe_ending(run, stage))
      counts.safe_ending = true;
    else
      counts.stray.push_back(stage.stage);
  }
  return counts;
}

// The safe ending and a stray tag are no stages of the plan: counted with them, a tripped 2-stage run whose
// second stage never ran read "2 planned, 2 with samples".
std::string stage_count_text(const record::RunFile& run, const record::RunSummary& summary) {
  const StageCounts counts = count_stages(run, summary);
  std::string text = std::to_string(run.plan().size()) + " planned, " +
                     std::to_string(counts.planned_with_samples) + " with samples";
  if (counts.safe_ending) text += ", + safe ending";
  if (!counts.stray.empty()) {
    text += ", + " + std::to_string(counts.stray.size()) + (counts.stray.size() == 1 ? " tag" : " tags") +
            " of no stage in the plan (";
    for (std::size_t i = 0; i < counts.stray.size(); ++i)
      text += (i ? ", " : "") + std::to_string(counts.stray[i]);
    text += ")";
  }
  return text;
}

// A protocol without a grain diameter, mass or density records 0 for it: "mass 0 kg" read as a measurement.
std::string known(double value, const char* unit) {
  return value > 0.0 ? number(value, unit) : "unknown";
}

void print_text(const record::RunFile& run, const record::RunSummary& summary, bool being_recorded,
                std::ostream& out) {
  const auto attribute = [&run](const char* name) { return run.attribute(name); };
  out << "run file        " << run.path() << "\n"
      << "protocol        " << attribute("protocol_name") << " (" << attribute("protocol_path") << ")\n"
      << "protocol sha256 " << attribute("protocol_sha256") << "\n";
  for (const auto& base : bases_of(run))
    out << "  extends       " << base.path << " (sha256 " << base.sha256 << ")\n";
  const auto overrides = lines_of(run, "protocol_overrides");
  if (!overrides.empty()) {
    out << "overrides      ";
    for (const auto& line : overrides) {  // as an operator would type it: a value with a space quoted
      const std::size_t equals = line.find('=');
      const bool quote = line.find(' ') != std::string::npos && equals != std::string::npos;
      out << " --set " << (quote ? line.substr(0, equals + 1) + "\"" + line.substr(equals + 1) + "\"" : line);
    }
    out << "\n";
  }
  out << "started         " << attribute("start_time_utc") << "\n";
  if (summary.interrupted) {
    out << "end status      " << running_file_status(being_recorded, "samples") << "\n";
  } else {
    out << "ended           " << attribute("end_time_utc") << "\n"
        << "end status      " << summary.end_status;
    if (!attribute("end_message").empty()) out << ": " << attribute("end_message");
    out << "\n";
  }
  if (const std::string note = damage_note(run, summary); !note.empty())
    out << "file            " << note << "\n";
  out << "press           " << attribute("press") << " (" << attribute("press_uri") << ")\n";
  if (attribute("seed").empty()) {
    out << "specimen model  not recorded: the frame was on the wire (its own is in press)\n";
  } else {
    out << "specimen model  " << attribute("specimen_model") << ", seed " << attribute("seed") << ", speed "
        << attribute("speed") << "\n";
    // Files written before 2026-12-24 did not record the model's parameters.
    if (!attribute("specimen_parameters").empty()) {
      const std::vector<std::string> overrides = lines_of(run, "specimen_overrides");
      out << "specimen params ";
      if (overrides.empty()) out << "the model's defaults";
      for (std::size_t i = 0; i < overrides.size(); ++i) out << (i ? ", " : "") << overrides[i];
      out << " (all in specimen_parameters)\n";
    }
  }
  out << "software        " << attribute("software_version") << "\n";

  const auto& sample = run.sample();
  out << "sample          " << (sample.material.empty() ? "material not recorded" : sample.material)
      << ": cup diameter " << number(sample.cup_diameter, "m") << ", height " << number(sample.height, "m")
      << ", grain diameter " << known(sample.grain_diameter, "m") << ", mass " << known(sample.mass, "kg")
      << ", density " << known(sample.density, "kg/m^3") << ", area " << number(sample.area(), "m^2") << "\n";

  out << "samples         " << summary.samples;
  if (summary.samples > 0)
    out << " from " << number(summary.first_time, "s") << " to " << number(summary.last_time, "s") << " (span "
        << number(summary.last_time - summary.first_time, "s") << ")\n"
        << "load            " << number(summary.min_load, "N") << " .. " << number(summary.max_load, "N") << "\n"
        << "stress          " << number(summary.min_stress, "Pa") << " .. " << number(summary.max_stress, "Pa");
  out << "\n";

  out << "stages          " << stage_count_text(run, summary) << "\n";
  for (const auto& stage : summary.stages)
    out << "  [" << stage.stage << "] " << stage_label(run, stage) << ": " << stage.samples << " samples, "
        << number(stage.first_time, "s") << " .. " << number(stage.last_time, "s")
        << after_ending_text(stage, summary) << "\n";

  out << "events          " << run.events().size() << "\n";
  for (const auto& event : run.events()) {
    out << "  " << number(event.time, "s") << "  " << event.kind;
    if (event.stage >= 0) out << " [" << event.stage << "]";
    if (!event.message.empty()) out << "  " << event.message;
    out << "\n";
  }
}

nlohmann::json to_json(const record::RunFile& run, const record::RunSummary& summary, bool being_recorded) {
  using nlohmann::json;
  json report;
  report["file"] = run.path();
  for (const char* name : {"format", "software_version", "start_time_utc", "end_time_utc", "end_message", "press",
                           "press_uri", "specimen_model", "speed", "protocol_name", "protocol_path",
                           "protocol_sha256"})
    report[name] = run.attribute(name);
  report["format_version"] = integer_from_text<std::int64_t>(run.attribute("format_version"));
  if (run.attribute("seed").empty()) {
    report["seed"] = nullptr;  // a frame on the wire: its seed is not the host's to know
  } else {
    report["seed"] = integer_from_text<std::uint64_t>(run.attribute("seed"));
  }
  json bases = json::array();
  for (const auto& base : bases_of(run)) bases.push_back({{"path", base.path}, {"sha256", base.sha256}});
  report["protocol_bases"] = bases;
  report["protocol_overrides"] = lines_of(run, "protocol_overrides");
  report["specimen_parameters"] = lines_of(run, "specimen_parameters");  // empty for a frame on the wire
  report["specimen_overrides"] = lines_of(run, "specimen_overrides");
  report["unwritten_rows"] = run.unwritten_rows();
  report["unwritten_events"] = run.unwritten_events();
  report["damaged"] = !damage_note(run, summary).empty();
  report["end_status"] = summary.end_status;
  report["interrupted"] = summary.interrupted && !being_recorded;
  report["being_recorded"] = summary.interrupted && being_recorded;
  const auto& sample = run.sample();
  report["sample"] = {{"material", sample.material},
                      {"cup_diameter", sample.cup_diameter},
                      {"height", sample.height},
                      {"grain_diameter", sample.grain_diameter},
                      {"mass", sample.mass},
                      {"density", sample.density},
                      {"area", sample.area()},
                      // as load and stress name theirs; 0 for a mass or density the protocol did not give
                      {"units",
                       {{"cup_diameter", "m"},
                        {"height", "m"},
                        {"grain_diameter", "m"},
                        {"mass", "kg"},
                        {"density", "kg/m^3"},
                        {"area", "m^2"}}}};
  report["samples"] = {{"count", summary.samples},
                       {"first_time", summary.first_time},
                       {"last_time", summary.last_time},
                       {"units", "s"}};
  report["load"] = {{"min", summary.min_load}, {"max", summary.max_load}, {"units", "N"}};
  report["stress"] = {{"min", summary.min_stress}, {"max", summary.max_stress}, {"units", "Pa"}};
  report["planned_stages"] = run.plan().size();
  const StageCounts counts = count_stages(run, summary);
  report["planned_stages_with_samples"] = counts.planned_with_samples;
  report["safe_ending_has_samples"] = counts.safe_ending;
  report["stray_stage_tags"] = counts.stray;
  json stages = json::array();
  for (const auto& stage : summary.stages)
    stages.push_back(
        {{"stage", stage.stage},
         {"name", stage.name},
         {"safe_ending", is_safe_ending(run, stage)},  // the engine's unload, no stage of the plan
         {"in_plan", stage.in_plan},
         {"samples", stage.samples},
         {"first_time", stage.first_time},
         {"last_time", stage.last_time},
         {"samples_after_ending", stage.samples_after_ending},
         {"units", "s"}});
  report["stages"] = stages;
  report["protocol_ending"] = nullptr;
  if (summary.ending)
    report["protocol_ending"] = {{"time", summary.ending->time},
                                 {"kind", summary.ending->kind},
                                 {"stage", summary.ending->stage},
                                 {"message", summary.ending->message},
                                 {"units", "s"}};
  json events = json::array();
  for (const auto& event : run.events())
    events.push_back({{"time", event.time},
                      {"kind", event.kind},
                      {"stage", event.stage},
                      {"message", event.message},
                      {"units", "s"}});
  report["events"] = events;
  return report;
}

}  // namespace

int inspect_command(const Args& args, std::ostream& out, std::ostream& err) {
  InspectOptions options;
  if (const std::string problem = parse(args, options); !problem.empty()) {
    err << "pressrig inspect: " << protocol::displayable(problem) << "\n" << usage_text;
    return exit_usage;
  }
  if (options.help) {
    out << usage_text;
    return exit_ok;
  }
  try {
    record::h5::silence_error_printing();
    const std::string format = record::h5::read_format(options.path, "run file '" + options.path + "'");
    if (format == dem_scene::dem_run_format) return inspect_dem_run(options.path, options.json, out, err);
    if (format == dem_scene::dem_state_format) return inspect_dem_state(options.path, options.json, out, err);
    const auto run = record::RunFile::open(options.path);
    const auto summary = record::summarize(run);
    // a file that says `running` may be one a live run writes: its writer lock says which
    const bool being_recorded = summary.interrupted && record::WriterLock::held_on(options.path);
    if (options.json) {
      out << to_json(run, summary, being_recorded)
                 .dump(2, ' ', false, nlohmann::json::error_handler_t::replace)
          << "\n";
    } else {
      print_text(run, summary, being_recorded, out);
    }
    if (being_recorded)
      err << "pressrig inspect: '" << options.path << "' is still being recorded\n";
    else if (summary.interrupted)
      err << interrupted_run_note(options.path,
                                  record::write_mark(options.path) == record::WriteMark::open_for_swmr_write);
    // Summarised, but not whole: a script that checks the exit code must not take it for an intact run.
    if (const std::string held = damage_held(run, summary); !held.empty()) {
      err << "pressrig inspect: '" << options.path << "' is DAMAGED: " << held
          << "; the summary is of what comes before them\n";
      return exit_io_error;
    }
    return exit_ok;
  } catch (const record::RecorderError& error) {
    err << "pressrig inspect: " << error.what() << "\n";
    return exit_io_error;
  } catch (const std::exception& error) {
    err << "pressrig inspect: internal error reading '" << options.path << "': " << error.what() << "\n";
    return exit_internal_error;
  }
}

}  // namespace pressrig::cli
