// pressrig run: compile a protocol, run it on a press, record it to HDF5.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>

#include "cli/abort_signals.hpp"
#include "cli/commands.hpp"
#include "cli/exit_codes.hpp"
#include "cli/option_parsing.hpp"
#include "cli/pause_signal.hpp"
#include "cli/recording_observer.hpp"
#include "cli/version.hpp"
#include "drivers/press_factory.hpp"
#include "drivers/wire/wire_text.hpp"
#include "drivers/wire/wire_uri.hpp"
#include "engine/logged_press.hpp"
#include "engine/run_engine.hpp"
#include "engine/terminal_progress.hpp"
#include "protocol/display.hpp"
#include "protocol/load_protocol.hpp"
#include "protocol/plan_summary.hpp"
#include "record/run_recorder.hpp"
#include "record/writer_lock.hpp"
#include "sim/specimen/specimen_factory.hpp"

namespace pressrig::cli {

namespace {

constexpr const char* run_usage =
    "usage: pressrig run PROTOCOL [options]\n"
    "\n"
    "Runs a protocol file on a press and records the run to one HDF5 file.\n"
    "\n"
    "options:\n"
    "  --press URI               sim (default: the embedded simulated press), tcp://HOST:PORT or\n"
    "                            serial:DEVICE (docs/wire-protocol.md); the next four options are the\n"
    "                            embedded press's (a frame on the wire has its own: `pressrig sim`)\n"
    "  --specimen MODEL          simulated specimen: granular (default) or elastic\n"
    "  --specimen-param NAME=V   override a specimen model parameter (SI value), repeatable\n"
    "  --seed N                  seed of the simulated press (default 1)\n"
    "  --speed max|realtime|Fx   pace of the simulated press: as fast as it computes (default), real time,\n"
    "                            or F times real time (e.g. 10x; at least 0.5x)\n"
    "  --set NAME=VALUE          set a protocol parameter, e.g. --set confining=\"1 MPa\", repeatable\n"
    "  --out FILE.h5             output file (default: PROTOCOL-STEM-<UTC time>_001.h5 in the current\n"
    "                            directory, or _002, _003... when a run started in the same second has it)\n"
    "  --overwrite               replace FILE.h5 if it exists\n"
    "  --quiet                   no progress display\n"
    "  --verbose                 log to stderr every command the engine gives the press (limit\n"
    "                            detectors, segments) with its result, and every event the press reports\n"
    "\n"
    "while it runs: Ctrl-C (or SIGTERM, SIGHUP) ends the run safely: stop, unload, the file kept; Ctrl-Z\n"
    "(SIGTSTP) pauses it: the press holds the stage where it is, recorded and supervised, and Ctrl-Z\n"
    "again lets the stage go on (its own clock stood still)\n"
    "\n"
    "exit codes: 0 completed, 2 invalid protocol, 3 limit tripped, 4 press failure, 5 file error,\n"
    "            64 bad option, 130 aborted by the operator; 1 is an internal error (a bug: please report "
    "it)\n";

struct RunArgs {
  std::string protocol;
  std::string press = "sim";
  std::string speed_text = "max";
  std::string out;
  bool overwrite = false;
  bool quiet = false;
  bool verbose = false;
  bool help = false;
  SimPressOptions sim;
  std::map<std::string, std::string> parameters;
};

RunArgs parse_run_args(const Args& args) {
  RunArgs parsed;
  std::vector<std::string> simulator_options;  // given, and meaningful for the embedded press only
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    std::string name, value;
    if (arg == "--specimen" || arg == "--specimen-param" || arg == "--seed" || arg == "--speed")
      simulator_options.push_back(arg);
    if (arg == "--help" || arg == "-h") {
      parsed.help = true;
    } else if (arg == "--press") {
      parsed.press = option_value(args, i);
    } else if (arg == "--specimen") {
      parsed.sim.specimen_model = option_value(args, i);
    } else if (arg == "--specimen-param") {
      add_specimen_parameter(option_value(args, i), parsed.sim.specimen_parameters);
    } else if (arg == "--seed") {
      parsed.sim.seed = parse_seed(option_value(args, i));
    } else if (arg == "--speed") {
      parsed.speed_text = option_value(args, i);
      parsed.sim.speed = parse_speed(parsed.speed_text);
    } else if (arg == "--set") {
      const std::string& assignment = option_value(args, i);
      if (!split_assignment(assignment, name, value))
        throw UsageError{"--set \"" + assignment + "\": expected NAME=VALUE"};
      parsed.parameters[name] = value;
    } else if (arg == "--out") {
      parsed.out = option_value(args, i);
      if (parsed.out.empty()) throw UsageError{"--out \"\": expected a file name"};
    } else if (arg == "--overwrite") {
      parsed.overwrite = true;
    } else if (arg == "--quiet") {
      parsed.quiet = true;
    } else if (arg == "--verbose") {
      parsed.verbose = true;
    } else if (arg.starts_with("-")) {
      throw UsageError{"unknown option \"" + arg + "\""};
    } else if (parsed.protocol.empty()) {
      parsed.protocol = arg;
    } else {
      throw UsageError{"more than one protocol file given (\"" + parsed.protocol + "\", \"" + arg + "\")"};
    }
  }
  if (!parsed.help && parsed.protocol.empty()) throw UsageError{"no protocol file given"};
  if (parsed.help) return parsed;
  // Which press and which simulated specimen are command-line choices: a mistake in them is a bad option,
  // found before the protocol is read.
  if (parsed.press != "sim") {
    if (!wire::is_wire_uri(parsed.press))
      throw UsageError{"--press \"" + parsed.press +
                       "\": expected sim, tcp://HOST:PORT or serial:DEVICE[?baud=N]"};
    try {
      wire::parse_wire_uri(parsed.press);
    } catch (const PressError& malformed) {
      throw UsageError{std::string("--press: ") + malformed.what()};
    }
    // The frame at the other end has its own specimen, seed and pace: taken here they would be ignored, and
    // written into the file as if they had been used.
    if (!simulator_options.empty())
      throw UsageError{simulator_options.front() + " applies to the embedded simulated press; a frame at " +
                       parsed.press + " has its own (give them to `pressrig sim`)"};
  }
  check_specimen_options(parsed.sim.specimen_model, parsed.sim.specimen_parameters);
  return parsed;
}

std::string utc_now(const char* format) {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[64];
  std::strftime(text, sizeof text, format, &utc);
  return text;
}

int exit_code_for(record::EndStatus status) {
  switch (status) {
    case record::EndStatus::completed: return exit_ok;
    case record::EndStatus::aborted: return exit_aborted;
    case record::EndStatus::limit_tripped: return exit_limit_tripped;
    case record::EndStatus::failed: return exit_press_failure;
  }
  return exit_internal_error;
}

}  // namespace

int run_command(const Args& args, std::ostream& out, std::ostream& err) {
  RunArgs parsed;
  try {
    parsed = parse_run_args(args);
  } catch (const UsageError& error) {
    err << "pressrig run: " << error.message << "\n\n" << run_usage;
    return exit_usage;
  }
  if (parsed.help) {
    out << run_usage;
    return exit_ok;
  }

  protocol::StagePlan plan;
  try {
    protocol::LoadOptions options;
    options.parameters = parsed.parameters;
    plan = protocol::load_protocol(parsed.protocol, options);
  } catch (const protocol::ProtocolIoError& error) {
    err << "pressrig run: " << error.what() << '\n';
    return exit_io_error;
  } catch (const protocol::ProtocolError& error) {
    err << protocol::format(error.diagnostics()) << '\n';
    return exit_invalid_input;
  }

  const bool named_by_default = parsed.out.empty();
  std::string default_stem;
  int default_suffix = 0;
  // _001, _002... up to _999: the runs of one second list in run order, in byte order and in a desktop
  // locale alike (which sorts on the letters and digits alone). Until 2026-12-25 the first had no suffix and
  // the next "-2": "-2" listed before the first in either order, and "-10" before "-2".
  constexpr int last_default_suffix = 999;
  const auto next_default_name = [&] {
    char suffix[16];
    std::snprintf(suffix, sizeof suffix, "_%03d.h5", ++default_suffix);
    return default_stem + suffix;
  };
  // A path the system cannot even look at (a name too long, a directory without search permission) is a file
  // error, not a bug.
  try {
    if (named_by_default) {
      // a name of its own: two runs started within one second must not meet at one file, whose "exists, use
      // --overwrite" would have the second destroy the first
      default_stem = std::filesystem::path(parsed.protocol).stem().string() + "-" + utc_now("%Y%m%dT%H%M%SZ");
      parsed.out = next_default_name();
      while (std::filesystem::exists(parsed.out) && default_suffix < last_default_suffix)
        parsed.out = next_default_name();
    }
    if (const std::string problem = output_path_problem(parsed.out); !problem.empty()) {
      err << "pressrig run: --out " << parsed.out << " " << problem << "; name a FILE.h5\n";
      return parsed.out == "-" ? exit_usage : exit_io_error;
    }
    std::vector<InputFile> inputs = {{parsed.protocol, "the protocol file"}};
    for (const auto& base : plan.base_sources) inputs.push_back({base.path, "a file the protocol extends"});
    if (const std::string input = input_named_by(parsed.out, inputs); !input.empty()) {
      err << "pressrig run: --out " << parsed.out << " is " << input << "; name a new FILE.h5\n";
      return exit_usage;
    }
    if (!parsed.overwrite && std::filesystem::exists(parsed.out)) {
      if (named_by_default)  // not "use --overwrite": that would replace a run of this second
        err << "pressrig run: every default name of this second is taken (" << default_stem
            << "_001.h5 to _999.h5); name the file with --out\n";
      else
        err << "pressrig run: " << parsed.out << " exists (use --overwrite to replace it)\n";
      return exit_io_error;
    }
    // Before the press is configured and armed: a viewer holding last run's file was found only when the
    // file was created, after the frame had been set up for a run that then did not start.
    if (const std::string refusal = record::WriterLock::replace_refusal(parsed.out); !refusal.empty()) {
      err << "pressrig run: run file '" << parsed.out << "': cannot create the file: " << refusal << '\n';
      return exit_io_error;
    }
  } catch (const std::filesystem::filesystem_error& error) {
    err << "pressrig run: --out " << parsed.out << ": " << error.code().message() << '\n';
    return exit_io_error;
  }

  auto logger = std::make_shared<spdlog::logger>("engine", std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  // The engine's log says only what its events say, which the terminal shows (and --quiet's summary): without
  // --verbose its error line only repeated them, glued to the progress line on a terminal.
  logger->set_level(parsed.verbose ? spdlog::level::debug : spdlog::level::off);

  std::unique_ptr<Press> press;
  std::optional<engine::RunEngine> engine;
  try {
    press = open_press(parsed.press, parsed.sim);
    // --verbose had promised the engine's decisions and logged only its warnings: what the engine tells the
    // press, and what the press tells it back, is logged on the way.
    if (parsed.verbose) press = std::make_unique<engine::LoggedPress>(std::move(press), logger);
    engine.emplace(plan, *press, logger);
    // Before any file exists, so a bad specimen or an unreachable press leaves nothing behind.
    engine->configure_press();
  } catch (const PressError& error) {
    err << "pressrig run: " << error.what() << '\n';
    return parsed.press == "sim" ? exit_invalid_input : exit_press_failure;
  }

  // From before the press is armed to after the file is closed: a Ctrl-C or SIGTERM that came while the file
  // was being created killed the process and left a file no reader could open (and, with --overwrite, the old
  // one gone); one that comes now ends the run before it starts, the press deactivated.
  std::atomic<bool> abort_requested{false};
  AbortSignals signals(abort_requested);
  std::atomic<bool> pause_requested{false};
  const PauseSignal pause_signal(pause_requested);
  try {
    // Also before the file: a stage the frame refuses (a stream rate it cannot give) recorded a failed run of
    // no samples at the path, and with --overwrite the run that file had held was gone.
    engine->arm();
  } catch (const PressError& error) {
    err << "pressrig run: " << error.what() << "; nothing moved and no file was written\n";
    return exit_press_failure;
  }

  record::RunMetadata meta;
  meta.software_version = version;
  meta.start_time_utc = utc_now("%Y-%m-%dT%H:%M:%SZ");
  meta.press = press->description();
  meta.press_uri = parsed.press;
  if (parsed.press == "sim") {
    meta.specimen_model = parsed.sim.specimen_model;
    meta.seed = parsed.sim.seed;
    meta.speed = parsed.speed_text;
    const auto& overrides = parsed.sim.specimen_parameters;
    for (const sim::ParameterSpec& spec : sim::specimen_parameters(parsed.sim.specimen_model)) {
      const auto given = overrides.find(spec.name);
      const double value = given == overrides.end() ? spec.default_value : given->second;
      meta.specimen_parameters += spec.name + "=" + wire::format_number(value) + " " + spec.unit + "\n";
    }
    for (const auto& [name, value] : overrides)
      meta.specimen_overrides += name + "=" + wire::format_number(value) + "\n";
  }

  std::unique_ptr<record::RunRecorder> recorder;
  // The file is created only if none is there: another run may have made one since the check above (while
  // this one opened its press), and without --overwrite it is kept. A default name moves on to the next.
  const auto existing = parsed.overwrite ? record::ExistingFile::replace : record::ExistingFile::refuse;
  for (;;) {
    try {
      recorder = record::RunRecorder::create(parsed.out, plan, meta, existing);
      break;
    } catch (const record::FileExistsError& error) {
      if (!named_by_default || default_suffix >= last_default_suffix) {
        err << "pressrig run: " << error.what() << '\n';
        return exit_io_error;
      }
      parsed.out = next_default_name();
    } catch (const record::RecorderError& error) {
      err << "pressrig run: " << error.what() << '\n';
      return exit_io_error;
    }
  }

  for (const auto& stage : plan.stages) {  // even with --quiet: a run that may not end, or not be analysed
    if (const std::string why = protocol::open_ended(stage); !why.empty())
      err << "pressrig run: warning: " << why << '\n';
    if (const std::string why = protocol::sparsely_sampled(stage); !why.empty())
      err << "pressrig run: warning: " << why << '\n';
  }
  if (!parsed.quiet) {
    out << "pressrig run: " << plan.name << " (" << plan.stages.size() << " stages, "
        << protocol::show_duration(plan.estimated_duration) << " of protocol time"
        << protocol::unknown_length_note(plan) << ") on " << press->description() << "\nrecording to "
        << parsed.out << '\n';
  }

  RecordingObserver recording(*recorder);
  engine->add_observer(recording);
  std::optional<engine::TerminalProgress> progress;
  if (!parsed.quiet) {
    progress.emplace(out, &out == &std::cout && ::isatty(STDOUT_FILENO));
    engine->add_observer(*progress);
  }

  engine::RunOutcome outcome;
  bool internal_error = false;
  try {
    outcome = engine->run(abort_requested, &pause_requested);
  } catch (const PressError& error) {
    outcome.status = record::EndStatus::failed;
    outcome.message = error.what();
  } catch (const std::exception& error) {  // a bug: the engine promises no other exception
    outcome.status = record::EndStatus::failed;
    outcome.message = std::string("internal error, the run stopped without its safe ending: ") + error.what();
    internal_error = true;
  }
  if (progress) progress->finish();

  // A disk slower than the run holds its end while the queue drains: say so, rather than sit silent after
  // the Ctrl-C (34 s at 200 ms a write, measured).
  if (!parsed.quiet)
    recorder->on_slow_finish(
        [&err, &path = parsed.out](std::uint64_t samples_left) {
          err << "pressrig run: the disk is behind the run: " << samples_left
              << " samples are not yet flushed to " << path << '\n';
        },
        std::chrono::seconds(1));
  std::string finish_error;
  const bool finished = recorder->finish(outcome.status, outcome.message, finish_error);
  out << "pressrig run: " << record::to_string(outcome.status) << ": " << outcome.message << '\n'
      << "  protocol time " << protocol::show_duration(outcome.frame_time) << ", ";
  if (finished) {
    out << outcome.samples_kept << " samples recorded to " << parsed.out << '\n';
  } else if (recorder->file_moved()) {
    out << recorder->samples_in_file() << " of " << outcome.samples_kept << " samples in the file that was "
        << parsed.out << " (renamed while it was written; see below)\n";
  } else if (recorder
                 ->file_removed()) {  // "0 of 504 (those of its last successful flush)" blamed the flushes
    out << "none of its " << outcome.samples_kept << " samples kept: " << parsed.out
        << " was removed while it was written (see below)\n";
  } else {  // what reached the file, not what the engine kept
    out << recorder->samples_in_file() << " of " << outcome.samples_kept << " samples in " << parsed.out
        << " (those of its last successful flush)\n";
  }
  if (!finished) {
    err << "pressrig run: the file could not be completed: " << finish_error << '\n';
    return exit_io_error;
  }
  return internal_error ? exit_internal_error : exit_code_for(outcome.status);
}

}  // namespace pressrig::cli
