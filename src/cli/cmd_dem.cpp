// `pressrig dem SCENE.json --out FILE.h5`: runs a DEM scene (docs/dem.md) and records it in an HDF5 file.
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <iomanip>
#include <limits>
#include <new>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <thread>

#include "cli/abort_signals.hpp"
#include "cli/commands.hpp"
#include "cli/exit_codes.hpp"
#include "cli/option_parsing.hpp"
#include "cli/version.hpp"
#include "dem_scene/dem_run_file.hpp"
#include "dem_scene/dem_state_file.hpp"
#include "dem_scene/load_scene.hpp"
#include "record/run_recorder.hpp"
#include "record/writer_lock.hpp"
#include "sim/dem/dem_state.hpp"

namespace pressrig::cli {

namespace {

// The processors this process may run on (its affinity mask: taskset, a container's cpuset), not the host's.
unsigned usable_processors() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) return static_cast<unsigned>(CPU_COUNT(&set));
  return std::thread::hardware_concurrency();
}

constexpr const char* dem_usage =
    "usage: pressrig dem SCENE.json --out FILE.h5 [--overwrite] [--state-out STATE.h5] [--threads N]\n"
    "                    [--steps N]\n"
    "\n"
    "Runs a DEM scene (format in docs/dem.md, examples in sim/dem/scenes/) and writes its thermo table,\n"
    "trajectories of the tracked grains and contact snapshots to FILE.h5 (layout: docs/dem.md, \"Output "
    "file\").\n"
    "\n"
    "options:\n"
    "  --out FILE.h5   the run file to write (required); one that exists is refused (exit 5) unless\n"
    "                  --overwrite is given\n"
    "  --overwrite     replace FILE.h5 if it exists (never one of the run's inputs: the scene, its particle\n"
    "                  or state file)\n"
    "  --state-out STATE.h5\n"
    "                  also save the system as the run ends (grains, walls, every contact's history), for a\n"
    "                  scene to continue from: \"particles\": {\"source\": \"state\", \"path\": "
    "\"STATE.h5\"};\n"
    "                  written when the run completed or was interrupted, not when it blew up or failed;\n"
    "                  a file already at STATE.h5 is then replaced, with or without --overwrite (a run\n"
    "                  that saves no state leaves it as it was, and says it is an earlier run's)\n"
    "  --threads N     OpenMP threads, overriding the scene's `threads`\n"
    "  --steps N       number of steps, overriding the scene's `steps` (0: the grains as built, recorded)\n"
    "  --help          this text\n"
    "\n"
    "exit codes: 0 the run completed; 2 the scene (or its particle file) is malformed or unphysical, or\n"
    "its grains need more memory than this machine has; 1 out of memory during the run (or a bug);\n"
    "4 the run ended failed: the integration blew up (message and step in the file and on stderr);\n"
    "5 the scene could not be read or the output (the run file or the state) could not be written;\n"
    "64 a bad flag;\n"
    "130 interrupted (Ctrl-C, SIGTERM, SIGHUP): the file keeps what was recorded, end_status aborted.\n";

struct DemArgs {
  std::string scene;
  std::string out;
  std::string state_out;
  bool overwrite = false;
  std::optional<int> threads;
  std::optional<std::uint64_t> steps;
  bool help = false;
};

std::uint64_t count_option(const std::string& flag, const std::string& text, std::uint64_t min,
                           std::uint64_t max) {
  try {
    std::size_t used = 0;
    const unsigned long long value = std::stoull(text, &used);
    if (is_digits(text) && used == text.size() && value >= min && value <= max) return value;
  } catch (const std::exception&) {
  }
  throw UsageError{flag + " \"" + text + "\": expected an integer from " + std::to_string(min) + " to " +
                   std::to_string(max)};
}

// Whether two paths name one file, existing or not (neither need exist yet).
bool names_one_file(const std::string& a, const std::string& b) {
  std::error_code error;
  if (std::filesystem::equivalent(a, b, error)) return true;
  return std::filesystem::absolute(a, error).lexically_normal() ==
         std::filesystem::absolute(b, error).lexically_normal();
}

DemArgs parse_dem_args(const Args& args) {
  DemArgs parsed;
  auto value_of = [&](std::size_t& i) -> const std::string& { return option_value(args, i); };
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "--help" || arg == "-h") {
      parsed.help = true;
    } else if (arg == "--out") {
      parsed.out = value_of(i);
    } else if (arg == "--overwrite") {
      parsed.overwrite = true;
    } else if (arg == "--state-out") {
      parsed.state_out = value_of(i);
    } else if (arg == "--threads") {
      parsed.threads = static_cast<int>(count_option(arg, value_of(i), 1, 1024));
    } else if (arg == "--steps") {
      // 0, as in a scene's "steps": the grains as built, recorded, without a step
      parsed.steps = count_option(arg, value_of(i), 0, std::numeric_limits<std::uint64_t>::max() / 2);
    } else if (!arg.empty() && arg[0] == '-') {
      throw UsageError{"unknown option " + arg};
    } else if (parsed.scene.empty()) {
      parsed.scene = arg;
    } else {
      throw UsageError{"one scene file only (got \"" + parsed.scene + "\" and \"" + arg + "\")"};
    }
  }
  if (parsed.help) return parsed;
  if (parsed.scene.empty()) throw UsageError{"missing SCENE.json"};
  if (parsed.out.empty()) throw UsageError{"missing --out FILE.h5"};
  if (!parsed.state_out.empty() && names_one_file(parsed.state_out, parsed.out))
    throw UsageError{"--state-out " + parsed.state_out + " is the run file (--out); name a file of its own"};
  return parsed;
}

// The scene and, when it names one, its particle or state file: neither is kept in the run file.
std::vector<InputFile> scene_inputs(const dem_scene::LoadedScene& loaded) {
  std::vector<InputFile> inputs = {{loaded.path, "the scene file"}};
  const auto& particles = loaded.scene.particles;
  if (particles.kind == dem::ParticleSource::Kind::lammps_data ||
      particles.kind == dem::ParticleSource::Kind::xyzr)
    inputs.push_back({particles.path, "the scene's particle file"});
  if (particles.kind == dem::ParticleSource::Kind::state)
    inputs.push_back({particles.path, "the state the scene continues from"});
  return inputs;
}

void print_summary(std::ostream& out, const dem_scene::LoadedScene& loaded,
                   const dem_scene::PreparedScene& prepared, const dem::SceneResult& result, double seconds,
                   const std::string& path) {
  const dem::ThermoRow& last = result.last;
  const double particle_steps = static_cast<double>(result.grains) * static_cast<double>(result.steps_done);
  out << "scene " << loaded.scene.name << ": " << result.grains << (result.grains == 1 ? " grain" : " grains")
      << ", dt " << std::setprecision(4) << result.time_step
      << " s = " << result.time_step / prepared.rayleigh_time << " t_R (t_R " << prepared.rayleigh_time
      << " s), " << result.steps_done << " of " << loaded.scene.steps << " steps, " << loaded.scene.threads
      << (loaded.scene.threads == 1 ? " thread\n" : " threads\n");
  if (std::isfinite(last.pressure) && std::isfinite(last.kinetic_energy) &&
      std::isfinite(last.elastic_energy))
    out << "final: pressure " << std::setprecision(6) << last.pressure << std::setprecision(4)
        << " Pa, coordination " << last.coordination << " (" << last.coordination_without_rattlers
        << " without rattlers), sliding fraction " << last.sliding_fraction << '\n';
  else  // a blown-up run's last row: "pressure -nan Pa" said nothing
    out << "final: the state is not finite (its energies or pressure are NaN or infinite)\n";
  // the steps' rate apart from the setup, which a short run of a large system would otherwise be mostly
  const double stepping = std::max(0.0, seconds - result.setup_seconds);
  out << "speed: " << (stepping > 0.0 ? particle_steps / stepping : 0.0) << " particle-steps/s (" << stepping
      << " s stepping and recording, after " << result.setup_seconds << " s building the system; " << seconds
      << " s wall)\n";
  // Said where the checks weigh on the run, or may: a damping near its time-step limit makes each check
  // iterate.
  const dem::StabilityCost& checks = result.checks;
  if (checks.damping_iterated > 0 || (stepping > 0.0 && checks.seconds >= 0.05 * stepping)) {
    out << "checks: " << checks.checks << " stability checks, every " << loaded.scene.check_every
        << " steps, took " << checks.seconds << " s";
    if (stepping > 0.0)
      out << " (" << std::setprecision(2) << 100.0 * checks.seconds / stepping << " % of the stepping)"
          << std::setprecision(4);
    // No pass at all: a grain's own damping rate was past the limit already, which decides without
    // iterating (the line had said "Lanczos, 0 passes each").
    if (checks.damping_iterated > 0 && checks.damping_iterations == 0)
      out << "; at " << checks.damping_iterated << " of them"
          << " the quick bound could not prove the damping stable, and a grain's own damping rate, past the "
             "time step's limit, decided it without iterating";
    else if (checks.damping_iterated > 0)
      out << "; at " << checks.damping_iterated
          << " of them the damping's fastest rate had to be iterated for (Lanczos, "
          << static_cast<double>(checks.damping_iterations) / static_cast<double>(checks.damping_iterated)
          << " passes each), its damping being too near the time step's limit for the quick bound to prove "
             "it";
    // a run of no more steps than check_every is checked at its first and last steps only, whatever it is
    const bool fewer_would_help = loaded.scene.steps > loaded.scene.check_every;
    if (fewer_would_help) out << ". To check less often: a larger stability.check_every";
    if (checks.damping_iterated > 0)
      out << (fewer_would_help ? ", or " : ". To check less: ")
          << "stability.check_damping false once the scene is known to run";
    out << '\n';
  }
  out << "wrote " << path << '\n';
}

// An --out already there without --overwrite, found before the grains are built or at the file's creation.
int refuse_existing_out(const std::string& out, std::ostream& err) {
  err << "pressrig dem: " << out << " exists (use --overwrite to replace it)\n";
  return exit_io_error;
}

}  // namespace

int dem_command(const Args& args, std::ostream& out, std::ostream& err) {
  DemArgs parsed;
  try {
    parsed = parse_dem_args(args);
  } catch (const UsageError& usage) {
    err << "pressrig dem: " << usage.message << "\n\n" << dem_usage;
    return exit_usage;
  }
  if (parsed.help) {
    out << dem_usage;
    return exit_ok;
  }
  try {
    for (const auto& [flag, path] :
         {std::pair{"--out", parsed.out}, std::pair{"--state-out", parsed.state_out}})
      if (!path.empty())
        if (const std::string problem = output_path_problem(path); !problem.empty()) {
          err << "pressrig dem: " << flag << " " << path << " " << problem << "; name a "
              << (flag == std::string("--out") ? "FILE.h5" : "STATE.h5") << '\n';
          return path == "-" ? exit_usage : exit_io_error;
        }
  } catch (const std::filesystem::filesystem_error& error) {
    err << "pressrig dem: " << error.path1().string() << ": " << error.code().message() << '\n';
    return exit_io_error;
  }
  dem_scene::LoadedScene loaded;
  dem_scene::PreparedScene prepared;
  try {
    loaded = dem_scene::load_scene_file(parsed.scene);
    if (const std::string input = input_named_by(parsed.out, scene_inputs(loaded)); !input.empty()) {
      err << "pressrig dem: --out " << parsed.out << " is " << input << "; name a new FILE.h5\n";
      return exit_usage;
    }
    if (!parsed.state_out.empty())
      if (const std::string input = input_named_by(parsed.state_out, scene_inputs(loaded)); !input.empty()) {
        err << "pressrig dem: --state-out " << parsed.state_out << " is " << input
            << "; name a new STATE.h5\n";
        return exit_usage;
      }
    // Before the grains are built (a million take seconds), as `run` refuses before its press: a repeated
    // command line had replaced a finished run's file silently (a 20k-step run was lost so). A path the
    // system cannot look at was refused above; one that has become so since is left to the creation, which
    // refuses an existing file too.
    if (std::error_code unknown; !parsed.overwrite && std::filesystem::exists(parsed.out, unknown))
      return refuse_existing_out(parsed.out, err);
    // Before the grains are built (a million take seconds): a viewer holding the file is found now.
    if (const std::string refusal = record::WriterLock::replace_refusal(parsed.out); !refusal.empty()) {
      err << "pressrig dem: cannot write " << parsed.out << ": " << refusal << '\n';
      return exit_io_error;
    }
    if (parsed.threads) loaded.scene.threads = *parsed.threads;
    if (parsed.steps) loaded.scene.steps = *parsed.steps;
    prepared = dem_scene::prepare_scene(loaded);
  } catch (const dem_scene::SceneFileError& unreadable) {
    err << "pressrig dem: " << unreadable.what() << '\n';
    return exit_io_error;
  } catch (const dem_scene::SceneError& invalid) {
    err << invalid.what();
    return exit_invalid_input;
  }

  // More threads than processors give the same bits, but each step's barrier then waits for a thread the
  // system has descheduled: 999 threads on 2 cores took 7.2 s for what 1 thread did in milliseconds.
  if (const unsigned processors = usable_processors();
      processors > 0 && static_cast<unsigned>(loaded.scene.threads) > processors)
    err << "pressrig dem: warning: " << loaded.scene.threads << " threads on " << processors
        << " processors: the run gives the same results, much more slowly than on " << processors << "\n";
  if (prepared.time_step > dem_scene::accurate_time_step_rayleigh * prepared.rayleigh_time)
    err << "pressrig dem: warning: dt " << std::setprecision(4) << prepared.time_step << " s is "
        << prepared.time_step / prepared.rayleigh_time << " Rayleigh times (the grains' shortest t_R): above "
        << dem_scene::accurate_time_step_rayleigh
        << " t_R the stresses of a dense packing drift from their converged values (the LAMMPS packing's "
           "pressure by 7.7 % at 0.83 t_R; docs/dem.md, \"Stability and the time step\")\n";
  const dem_scene::DemRunInfo info{loaded.scene.name,
                                   loaded.path,
                                   loaded.text,
                                   loaded.sha256,
                                   version,
                                   dem_scene::utc_now_iso8601(),
                                   prepared.grains,
                                   prepared.time_step,
                                   prepared.rayleigh_time,
                                   loaded.scene.steps,
                                   loaded.scene.threads,
                                   prepared.continued_from,
                                   prepared.continued_info.scene_sha256,
                                   prepared.continued_info.written_time,
                                   prepared.packing.continued ? prepared.packing.continued->steps : 0};
  // From before the outputs are touched to after they are closed: a Ctrl-C or SIGTERM that came while the
  // file was being created killed the process and left a file no reader could open (and the one that had
  // been at the path gone); one that comes now ends the run before it starts, or at its first step.
  std::atomic<bool> stop{false};
  const AbortSignals signals(stop, "ending the DEM run after the current stretch of steps",
                             "still ending the DEM run; the file is kept");
  // The state is written when the run ends: a place it cannot go is found now, not after the whole run.
  if (!parsed.state_out.empty())
    if (const std::string problem = dem_scene::dem_state_file_problem(parsed.state_out); !problem.empty()) {
      err << "pressrig dem: cannot save the state to " << parsed.state_out << ": " << problem << '\n';
      return exit_io_error;
    }
  if (stop.load()) {
    err << "pressrig dem: interrupted before the run started; " << parsed.out << " was not written\n";
    return exit_aborted;
  }
  std::optional<dem_scene::DemRunFile> file;
  try {
    // Created only if none is there: another process may have made one since the check above, while the
    // grains were built.
    file.emplace(parsed.out, info,
                 parsed.overwrite ? record::ExistingFile::replace : record::ExistingFile::refuse);
  } catch (const record::FileExistsError&) {
    return refuse_existing_out(parsed.out, err);
  } catch (const record::RecorderError& unwritable) {
    err << "pressrig dem: cannot write " << parsed.out << ": " << unwritable.what() << '\n';
    return exit_io_error;
  }

  dem::SceneResult result;
  std::string state_failure;  // why --state-out could not be written
  bool state_saved = false;
  std::optional<std::uint64_t> first_non_finite;  // the step of the first thermo row that is not finite
  std::string interrupted;    // said once the file is finished, with what it keeps
  int code = exit_ok;
  std::string status = dem_scene::end_completed;
  const auto start = std::chrono::steady_clock::now();
  try {
    dem::SceneCallbacks callbacks = file->callbacks();
    // Ctrl-C ends the run between stretches of steps, keeping its records (one that came while the file was
    // created, after step 0's); so does a file that cannot be written: steps whose rows would be lost are not
    // worth running
    callbacks.stop_requested = [&stop, &file] {
      return stop.load(std::memory_order_relaxed) || file->failed();
    };
    // A blow-up is found at a check, but its rows may have gone non-finite steps before: the first such row
    // says when it began.
    callbacks.thermo = [&first_non_finite, recorded = callbacks.thermo](const dem::ThermoRow& row) {
      if (!first_non_finite && !(std::isfinite(row.kinetic_energy) && std::isfinite(row.elastic_energy) &&
                                 std::isfinite(row.pressure)))
        first_non_finite = row.step;
      recorded(row);
    };
    // the last step recorded, for a run that ends in an exception (no SceneResult comes back); the
    // callback is given the system's step, which a continued scene counts on from its state's
    const std::uint64_t first_step = prepared.packing.continued ? prepared.packing.continued->steps : 0;
    callbacks.records_done = [&result, first_step, recorded = callbacks.records_done](std::uint64_t step) {
      result.steps_done = step - first_step;
      if (recorded) recorded(step);
    };
    if (!parsed.state_out.empty())
      callbacks.ended = [&](const dem::DemSystem& system) {
        // a run whose file failed ends as if stopped, but is not one to continue: its rows are lost
        if (file->failed()) return;
        const dem_scene::DemStateInfo saved{
            loaded.scene.name,  loaded.sha256,    version, dem_scene::utc_now_iso8601(),
            prepared.time_step, result.steps_done};
        try {
          dem_scene::write_dem_state_file(parsed.state_out, system.state(), saved);
          state_saved = true;
        } catch (const record::RecorderError& unwritable) {
          state_failure = unwritable.what();
        } catch (const std::bad_alloc&) {  // the copy of a large state: the run itself completed
          state_failure = "out of memory while copying the state (about 450 bytes a grain)";
        }
      };
    result = dem::run_scene(loaded.scene, std::move(prepared.packing), callbacks);
    if (file->failed()) {
      status = dem_scene::end_failed;  // finish() reports it
    } else if (result.stopped) {
      status = dem_scene::end_aborted;
      code = exit_aborted;
      // the file says why it ended, as a blown-up or failed run's does
      result.stability.message = "interrupted (Ctrl-C, SIGTERM or SIGHUP) after step " +
                                 std::to_string(result.steps_done) + " of " +
                                 std::to_string(loaded.scene.steps);
      interrupted = "pressrig dem: interrupted after step " + std::to_string(result.steps_done) + " of " +
                    std::to_string(loaded.scene.steps);
    } else if (!result.stability.ok()) {
      status = dem_scene::end_blown_up;
      code = exit_press_failure;
      if (first_non_finite && *first_non_finite < result.stability.step)
        result.stability.message += " The thermo rows are not finite from step " +
                                    std::to_string(*first_non_finite) + " on (checked every " +
                                    std::to_string(loaded.scene.check_every) + " steps).";
      err << "pressrig dem: " << loaded.path << ": the run blew up: " << result.stability.message << '\n';
    }
  } catch (const std::invalid_argument& invalid) {  // run_scene's own validation, which parse_scene also ran
    status = dem_scene::end_failed;
    result.stability.message = invalid.what();
    code = exit_invalid_input;
    err << "pressrig dem: " << loaded.path << ": " << invalid.what() << '\n';
  } catch (const std::bad_alloc&) {
    status = dem_scene::end_failed;
    result.stability.message = "out of memory: the system refused an allocation";
    code = exit_internal_error;
    err << "pressrig dem: " << loaded.path << ": out of memory after step " << result.steps_done
        << " (the system refused an allocation; fewer grains, or a machine with more memory)\n";
  } catch (const std::exception& unexpected) {
    status = dem_scene::end_failed;
    result.stability.message = unexpected.what();
    code = exit_internal_error;
    err << "pressrig dem: internal error: " << unexpected.what() << '\n';
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // A scene continued from the --state-out path would start from whatever is there: a run that saved no
  // state says so where a file is in the way (an earlier run's, which the last chained scene had left), and
  // whenever it blew up.
  const auto say_no_state = [&] {
    if (parsed.state_out.empty() || state_saved) return;
    std::error_code error;
    const bool earlier = std::filesystem::exists(parsed.state_out, error);
    if (!earlier && code != exit_press_failure) return;
    err << "pressrig dem: no state was saved to " << parsed.state_out;
    if (code == exit_press_failure) err << " (a blown-up system is not one to continue from)";
    if (earlier) err << "; the file there is an earlier run's, not where this run ended";
    err << '\n';
  };
  // What the file keeps is said once finish() has told: a file removed or replaced under the run keeps
  // nothing at its path, whatever the run recorded.
  try {
    file->finish(result, status, dem_scene::utc_now_iso8601());
  } catch (const record::RecorderError& unwritable) {
    if (!interrupted.empty()) err << interrupted << '\n';
    err << "pressrig dem: cannot write " << parsed.out << ": " << unwritable.what() << '\n';
    if (file->still_at_path())
      err << "pressrig dem: " << parsed.out << " keeps the rows flushed before the failure\n";
    say_no_state();
    return exit_io_error;
  }
  if (!interrupted.empty())
    err << interrupted << "; " << parsed.out << " keeps what was recorded until then\n";
  if (code == exit_ok || code == exit_press_failure || code == exit_aborted)
    print_summary(out, loaded, prepared, result, seconds, parsed.out);
  if (!state_failure.empty()) {
    err << "pressrig dem: cannot save the state: " << state_failure << '\n';
    say_no_state();
    return exit_io_error;
  }
  say_no_state();
  if (state_saved)
    out << "saved the state to " << parsed.state_out
        << " (continue with \"particles\": {\"source\": \"state\", "
        << "\"path\": ...})\n";
  return code;
}

}  // namespace pressrig::cli
