// Scene files for `pressrig dem`: the JSON format of docs/dem.md mapped onto dem::Scene, with every problem
// reported as "FILE:LINE:COL: /pointer: message" (sim/dem has no JSON dependency, so the mapping lives here).
//
// Lifecycle: load_scene_file (or parse_scene) once on the loading thread, then prepare_scene, which reads the
// particle file or runs the generator once to learn the grains' shortest Rayleigh time (each grain's radius
// and density) and checks the time step against it, before anything is run or written. Configuration time:
// errors are exceptions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "dem_scene/dem_state_file.hpp"
#include "protocol/diagnostic.hpp"
#include "sim/dem/scene.hpp"

namespace pressrig::dem_scene {

// A scene that is malformed or unphysical; carries every problem found (exit code 2 in the CLI).
class SceneError : public std::runtime_error {
 public:
  explicit SceneError(std::vector<protocol::Diagnostic> diagnostics);
  const std::vector<protocol::Diagnostic>& diagnostics() const { return diagnostics_; }

 private:
  std::vector<protocol::Diagnostic> diagnostics_;
};

// The scene file itself could not be read (exit code 5 in the CLI).
class SceneFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct LoadedScene {
  dem::Scene scene;
  std::string path;    // as given
  std::string text;    // the file's bytes, recorded in the output file
  std::string sha256;  // of `text`
};

// The largest time step accepted, in the grains' shortest Rayleigh time: the dt sweep of docs/dem.md shows
// binary collisions failing above about 1.3 t_R; dense packings need 0.1-0.2 t_R.
inline constexpr double max_time_step_rayleigh = 1.0;
// Above this (in the same units) a scene runs but a dense packing's stresses drift from the converged values:
// the LAMMPS packing's pressure is 2e-4 off at 0.4 t_R and 7.7 % off at 0.83 t_R, which the blow-up checks do
// not see (docs/dem.md, "Stability and the time step"). `pressrig dem` warns above it.
inline constexpr double accurate_time_step_rayleigh = 0.4;

// Throws SceneFileError when `path` cannot be read, SceneError for anything wrong inside it.
LoadedScene load_scene_file(const std::string& path);
// Parses scene text; `file` names it in diagnostics, relative particle paths are resolved against `base_dir`.
dem::Scene parse_scene(std::string_view text, const std::string& file, const std::filesystem::path& base_dir);

struct PreparedScene {
  dem::Packing packing;  // built and checked; run_scene(scene, std::move(packing)) starts from it
  std::size_t grains = 0;
  double time_step = 0.0;      // [s], as run_scene will choose it
  double rayleigh_time = 0.0;  // [s], the grains' shortest (each grain's own density)
  // A continued scene's state file: its absolute path and what the run that saved it wrote of itself, for
  // the run file's provenance (a relative path names nothing once the directory changes). Empty otherwise.
  std::string continued_from;
  DemStateInfo continued_info;
};

// Builds the packing (reading the particle file or running the generator), checks it and the time step;
// throws SceneError with the particle file's line or the time step's place in the scene file. A generator
// whose grains `available_bytes` cannot hold (memory_problem below) is refused before it runs.
PreparedScene prepare_scene(const LoadedScene& loaded, std::uint64_t available_bytes);
PreparedScene prepare_scene(const LoadedScene& loaded);  // with available_memory_bytes()

// The memory a grain may take, built and running: the bound, twice what 1M grains of the LAMMPS
// packing hold while stepping (489 B), for the building's temporaries.
inline constexpr double peak_bytes_per_grain = 1024.0;
// MemAvailable of /proc/meminfo, or what this process's memory cgroup still allows if less, in bytes; 0 when
// unknown.
std::uint64_t available_memory_bytes();
// Why `grains` do not fit in `available_bytes` (empty when they do, or when `available_bytes` is 0);
// prepare_scene refuses a generator's scene with it at /particles.
std::string memory_problem(std::uint64_t grains, std::uint64_t available_bytes);

// The share of its radius a grain may move in one time step at its initial speed: half the overlap at which
// the stability monitor declares a blow-up (StabilityLimits::max_overlap_fraction, 5 % by default), since
// two grains heading for each other close at the sum of their speeds. Faster, a grain could pass into or
// through another between two checks: a probe's grain at 1e5 m/s went through its partner and the run said
// completed, and one at 1e300 m/s was called a blow-up only once the output file was made.
inline double initial_step_fraction(const dem::StabilityLimits& limits) {
  return 0.5 * limits.max_overlap_fraction;
}
// Why the packing's initial velocities cannot run with `time_step` (the first grain that is too fast, or
// whose velocity or angular velocity is not finite), naming the grain and setting `pointer` to where the
// scene gives that velocity; "" when they can. prepare_scene refuses the scene with it.
std::string initial_velocity_problem(const dem::Scene& s, const dem::Packing& packing, double time_step,
                                     std::string& pointer);
// Why the scene's drag cannot run with `time_step`: the first grain it damps at rate x dt >= 2, the limit
// the stability monitor would stop the run at in its first check. `pointer` names the drag's key.
std::string drag_problem(const dem::Scene& s, const dem::Packing& packing, double time_step,
                         std::string& pointer);
// Why a strain-rate axis of the box control cannot make its first change: the periodic length it would give
// is not one the neighbour list can work with (or no length at all). `pointer` names the axis's strain_rate.
std::string first_strain_problem(const dem::Scene& s, const dem::Packing& packing, double time_step,
                                 std::string& pointer);

}  // namespace pressrig::dem_scene
