// `pressrig analyze FILE.h5 [--json]`: relaxation fits, compaction slopes and volume fractions of a run.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <new>
#include <optional>
#include <ostream>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "analysis/analysis_report.hpp"
#include "analysis/run_analysis.hpp"
#include "cli/analyze_dem.hpp"
#include "cli/commands.hpp"
#include "cli/exit_codes.hpp"
#include "dem_scene/dem_run_file.hpp"
#include "dem_scene/dem_state_file.hpp"
#include "protocol/json_text.hpp"
#include "record/file_layout.hpp"
#include "record/h5_read.hpp"
#include "record/run_file.hpp"
#include "record/run_summary.hpp"
#include "record/writer_lock.hpp"

namespace pressrig::cli {
namespace {

constexpr const char* usage =
    "usage: pressrig analyze FILE.h5 [--json]\n"
    "\n"
    "Analyses a recorded run:\n"
    "  relaxation holds (a strain hold right after a strain step): fit of\n"
    "    Ds(t)/Ds(0) = A + B exp(-t/tau1) - C ln t  (t in s from the end of the step),\n"
    "    or A - C ln t when the exponential is not resolved;\n"
    "  cycle stages: slope b of the cycle-averaged height h = h1 - b ln t over t >= 10% of the stage;\n"
    "  releases (the first load/stress/position stage after a cycle stage that ends near zero load):\n"
    "    final height and volume fraction, and the volume fraction vs amplitude table of a ladder.\n"
    "A DEM run file (pressrig dem): the sliding fraction, and the sliding correlation\n"
    "  C(t, t_w) = <s(t + t_w) . s(t_w)> of its contact snapshots (s = +1 sliding, -1 sticking),\n"
    "  with exp(-(t / tau_f)^beta) fitted for each waiting time t_w (from the run's start).\n"
    "\n"
    "  --json   print the results as JSON (SI units, named in the keys)\n"
    "  --help   print this help\n"
    "\n"
    "Exit codes: 0 done (also when there is nothing to analyse), 1 internal error, 5 file unreadable or not a\n"
    "run, 64 usage.\n";

struct Options {
  std::string path;
  bool json = false;
  bool help = false;
};

// Returns an empty string on success, else what is wrong with the arguments.
std::string parse(const Args& args, Options& options) {
  for (const std::string& arg : args) {
    if (arg == "--json") {
      options.json = true;
    } else if (arg == "--help" || arg == "-h") {
      options.help = true;
    } else if (!arg.empty() && arg[0] == '-') {
      return "unknown option '" + arg + "'";
    } else if (!options.path.empty()) {
      return "more than one file given ('" + options.path + "', '" + arg + "')";
    } else {
      options.path = arg;
    }
  }
  if (options.path.empty() && !options.help) return "no run file given";
  return {};
}

analysis::StageRow stage_row(const record::PlanRow& row) {
  return {row.index, row.name,      row.kind,      row.control,
          row.mean,  row.amplitude, row.frequency, analysis::not_available};
}

std::string frame_time(double seconds) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", seconds);
  return text;
}

std::string stage_text(const record::RunFile& file, std::uint32_t stage) {
  const auto row = std::find_if(file.plan().begin(), file.plan().end(),
                                [stage](const record::PlanRow& r) { return r.index == stage; });
  if (row == file.plan().end()) return "";
  return "stage " + std::to_string(stage) + (row->name.empty() ? "" : " (" + row->name + ")");
}

// The samples analysed: those up to the event that ended the protocol. A frame that held on its watchdog
// streamed 10 s of its hold tagged with the cycle stage it held in (1296 samples of a 500-sample stage),
// and the cycles were averaged and fitted across the hold.
std::size_t analysed_samples(const record::RunFile& file, const std::optional<record::EventRow>& ending) {
  const std::vector<double>& time = file.samples().time;
  if (!ending) return time.size();
  return static_cast<std::size_t>(std::upper_bound(time.begin(), time.end(), ending->time) - time.begin());
}

// Where the analysed samples end: the protocol's ending, in the stage it fell in, and what the file holds of
// the plan's stages after it. "" when the cut leaves out none of them.
std::string ending_text(const record::RunFile& file, const record::EventRow& ending, std::size_t analysed) {
  const record::SampleColumns& samples = file.samples();
  std::size_t left_out = 0;
  for (std::size_t i = analysed; i < samples.size(); ++i)
    if (!stage_text(file, samples.stage[i]).empty()) ++left_out;
  if (left_out == 0 || analysed == 0) return "";
  const std::uint32_t stage = samples.stage[analysed - 1];
  const auto first = std::find(samples.stage.begin(), samples.stage.end(), stage) - samples.stage.begin();
  const std::string message =
      ending.message == file.attribute("end_message") ? "" : " (" + ending.message + ")";
  return "its protocol was ended by " + ending.kind + message + " at frame time " + frame_time(ending.time) +
         " s in " + stage_text(file, stage) + ": that stage's figures cover " +
         frame_time(samples.time[static_cast<std::size_t>(first)]) + " .. " + frame_time(ending.time) +
         " s, and the " + std::to_string(left_out) +
         " samples of the plan's stages recorded after it (before the safe ending began) are left out";
}

// What a reader of the figures must know first when the run did not complete: the stage it ended in was cut
// short, and any stage after it has no figures.
std::string early_end_note(const record::RunFile& file, const std::optional<record::EventRow>& ending,
                           std::size_t analysed) {
  const std::string status = file.attribute("end_status");
  if (status == record::to_string(record::EndStatus::completed)) return "";
  const record::SampleColumns& samples = file.samples();
  // The last stage of the plan with samples (those after it may carry the safe ending's tag).
  std::string where = "before its first sample";
  for (std::size_t i = samples.size(); i-- > 0;) {
    const std::string stage = stage_text(file, samples.stage[i]);
    if (stage.empty()) continue;
    where = "in " + stage + ", its last sample at frame time " + frame_time(samples.time[i]) + " s";
    break;
  }
  if (status == record::layout::running_status)
    return (record::WriterLock::held_on(file.path())
                ? std::string(
                      "the run is still being recorded (RECORDING: a process holds the file's writer lock); "
                      "it ends for now ")
                : std::string(
                      "the file was never finished (INTERRUPTED: the recorder was killed); it ends ")) +
           where + ", so that stage's figures cover only what reached the disk";
  const std::string message = file.attribute("end_message");
  const std::string ended = "the run ended " + status + (message.empty() ? "" : " (" + message + ")");
  if (ending)
    if (const std::string cut = ending_text(file, *ending, analysed); !cut.empty()) return ended + ": " + cut;
  return ended + " " + where + ": that stage's figures cover only what was recorded of it";
}

// Unwritten rows are normal in a file still being written (or cut by a crash); in a finished one they are
// damage.
bool finished(const record::RunFile& file) {
  return file.attribute("end_status") != record::layout::running_status;
}

bool events_lost(const record::RunFile& file) {
  return finished(file) && file.unwritten_events() > 0;
}

// A finished file whose datasets hold rows past the valid table (one NaN time, a column cut short) was
// damaged: the figures cover only the rows before them, and until 2026-12-25 nothing here said so.
std::string damaged_rows_note(const record::RunFile& file) {
  if (!finished(file) || file.unwritten_rows() == 0) return "";
  const record::SampleColumns& columns = file.samples();
  char time[32];
  std::snprintf(time, sizeof time, "%.6g", columns.time.empty() ? 0.0 : columns.time.back());
  return "the file is DAMAGED: its sample datasets hold " + std::to_string(file.unwritten_rows()) +
         " rows after the last valid sample (frame time " + time +
         " s); the figures below cover only the samples before them (`pressrig inspect`)";
}

// The stage spans, t = 0 of a relaxation and of a cycle stage, come from the stage_start events: a file
// extended by `truncate -s` reads its lost events as zeros, and the fits from the sample tags alone differ
// from the intact file's with no word of it (until 2026-12-25).
std::string lost_events_note(const record::RunFile& file) {
  if (!events_lost(file)) return "";
  return "the file is DAMAGED: /events holds " + std::to_string(file.unwritten_events()) +
         " rows without a kind after its last event (" + std::to_string(file.events().size()) +
         " read): the stage boundaries they held are unknown, so a relaxation hold whose step's or hold's "
         "stage_start is lost is not fitted, and a cycle stage whose stage_start is lost takes t = 0 at its "
         "first sample (`pressrig inspect`)";
}

// The operator's pauses: the press held the stage, whose figures (a cycle stage's averages, a hold's
// relaxation) include that time held.
std::vector<std::string> pause_notes(const record::RunFile& file) {
  std::vector<std::string> notes;
  const auto& events = file.events();
  for (std::size_t i = 0; i < events.size(); ++i) {
    if (events[i].kind != record::to_string(record::EventKind::pause)) continue;
    const auto resumed =
        std::find_if(events.begin() + static_cast<std::ptrdiff_t>(i) + 1, events.end(),
                     [](const auto& e) { return e.kind == record::to_string(record::EventKind::resume); });
    const std::string held = resumed != events.end()
                                 ? "for " + frame_time(resumed->time - events[i].time) + " s"
                                 : "until the run ended";
    std::string where =
        events[i].stage >= 0 ? stage_text(file, static_cast<std::uint32_t>(events[i].stage)) : "";
    if (where.empty()) where = "the run";
    notes.push_back(where + " was paused by the operator at frame time " + frame_time(events[i].time) +
                    " s " + held + ": the press held it, and its figures include that time");
  }
  return notes;
}

// What a reader must know before any figure, in the order to read it.
std::vector<std::string> file_notes(const record::RunFile& file,
                                    const std::optional<record::EventRow>& ending, std::size_t analysed) {
  std::vector<std::string> notes;
  for (std::string note :
       {damaged_rows_note(file), lost_events_note(file), early_end_note(file, ending, analysed)})
    if (!note.empty()) notes.push_back(std::move(note));
  for (std::string note : pause_notes(file)) notes.push_back(std::move(note));
  return notes;
}

}  // namespace

int analyze_command(const Args& args, std::ostream& out, std::ostream& err) {
  Options options;
  if (const std::string problem = parse(args, options); !problem.empty()) {
    err << "pressrig analyze: " << protocol::displayable(problem) << "\n" << usage;
    return exit_usage;
  }
  if (options.help) {
    out << usage;
    return exit_ok;
  }
  try {
    record::h5::silence_error_printing();  // errors become messages, not HDF5's stacks on stderr
    try {
      const std::string format = record::h5::read_format(options.path, "run file '" + options.path + "'");
      if (format == dem_scene::dem_run_format) {
        analyze_dem_run(options.path, options.json, out);
        return exit_ok;
      }
      if (format == dem_scene::dem_state_format) {
        err << "pressrig analyze: '" << options.path << "' is a DEM state file (pressrig dem --state-out), "
            << "which holds no time series: analyze its run file, or summarise it with pressrig inspect\n";
        return exit_io_error;
      }
    } catch (const record::RecorderError& e) {
      err << "pressrig analyze: cannot read '" << options.path << "' as a run file: " << e.what() << "\n";
      return exit_io_error;
    } catch (const std::bad_alloc&) {
      err << "pressrig analyze: out of memory reading the contact snapshots of '" << options.path
          << "' (about 60 bytes per contact per snapshot are held)\n";
      return exit_internal_error;
    }
    std::optional<record::RunFile> file;
    try {
      file.emplace(record::RunFile::open(options.path));
    } catch (const std::exception& e) {
      // RecorderError names the file and the object; other errors (HDF5, allocation) still mean unreadable.
      err << "pressrig analyze: cannot read '" << options.path << "' as a run file: " << e.what() << "\n";
      return exit_io_error;
    }
    const record::SampleColumns& columns = file->samples();
    analysis::RunInput input;
    const protocol::Sample& sample = file->sample();
    input.sample = {sample.height, sample.cup_diameter, sample.mass, sample.density};
    for (const record::PlanRow& row : file->plan()) input.stages.push_back(stage_row(row));
    for (const record::EventRow& event : file->events()) {
      if (event.kind != "stage_start") continue;
      for (analysis::StageRow& row : input.stages) {
        if (static_cast<std::int64_t>(row.index) == event.stage) row.start_time = event.time;
      }
    }
    const std::optional<record::EventRow> ending = record::protocol_ending(*file);
    const std::size_t analysed = analysed_samples(*file, ending);
    input.time = std::span(columns.time).first(analysed);
    input.load = std::span(columns.load).first(analysed);
    input.stress = std::span(columns.stress).first(analysed);
    input.strain = std::span(columns.strain).first(analysed);
    input.stage = std::span(columns.stage).first(analysed);

    input.events_lost = events_lost(*file);

    analysis::RunAnalysis result = analysis::analyze_run(input);
    const std::vector<std::string> headline = file_notes(*file, ending, analysed);
    result.notes.insert(result.notes.begin(), headline.begin(), headline.end());
    result.headline_notes = headline.size();
    if (options.json) {
      out << analysis::to_json(result, input.sample, options.path)
                 .dump(2, ' ', false, nlohmann::json::error_handler_t::replace)
          << "\n";
    } else {
      analysis::write_text_report(out, result, input.sample, options.path);
    }
    return exit_ok;
  } catch (const std::exception& e) {
    err << "pressrig analyze: internal error analysing '" << options.path << "': " << e.what() << "\n";
    return exit_internal_error;
  }
}

}  // namespace pressrig::cli
