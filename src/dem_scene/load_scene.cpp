#include "dem_scene/load_scene.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <new>
#include <nlohmann/json.hpp>
#include <sstream>
#include <utility>

#include "dem_scene/dem_state_file.hpp"
#include "dem_scene/scene_fields.hpp"
#include "dem_scene/scene_sections.hpp"
#include "protocol/json_locator.hpp"
#include "protocol/json_text.hpp"
#include "protocol/sha256.hpp"
#include "protocol/text_file.hpp"
#include "sim/dem/time_scales.hpp"

namespace pressrig::dem_scene {

using nlohmann::json;

SceneError::SceneError(std::vector<protocol::Diagnostic> diagnostics)
    : std::runtime_error(protocol::format(diagnostics)), diagnostics_(std::move(diagnostics)) {}

dem::Scene parse_scene(std::string_view text, const std::string& file,
                       const std::filesystem::path& base_dir) {
  std::vector<protocol::Diagnostic> diagnostics;
  json document;
  if (const auto problem = protocol::parse_json_text(text, document)) {
    const protocol::TextLocation where = protocol::location_of_offset(text, problem->offset);
    throw SceneError({{file, where.line, where.column, "", problem->message}});
  }
  const protocol::JsonLocator locator = protocol::JsonLocator::scan(text);
  const DiagnosticContext context{file, &locator, &diagnostics};
  for (const auto& pointer : locator.duplicate_keys())
    context.error(pointer, "duplicate key; each key may appear once in an object");
  dem::Scene scene;
  read_scene(context, document, base_dir, scene);
  if (diagnostics.empty()) {
    // The core's own checks back up the ones above (e.g. combinations this reader does not know about).
    try {
      dem::validate_scene(scene);
    } catch (const std::invalid_argument& problem) {
      context.error("", problem.what());
    }
  }
  // in file order, so an operator fixes them top to bottom
  std::stable_sort(diagnostics.begin(), diagnostics.end(), [](const auto& a, const auto& b) {
    return a.line != b.line ? a.line < b.line : a.column < b.column;
  });
  if (!diagnostics.empty()) throw SceneError(std::move(diagnostics));
  return scene;
}

LoadedScene load_scene_file(const std::string& path) {
  // Large packings belong in a particle file; an inline "list" of a few hundred thousand grains fits.
  constexpr std::size_t max_scene_bytes = std::size_t{256} << 20;
  protocol::TextFile file = protocol::read_text_file(path, max_scene_bytes);
  if (file.problem != protocol::TextFileProblem::none)
    throw SceneFileError("cannot read scene " + path + ": " +
                         protocol::describe(file.problem, max_scene_bytes));
  LoadedScene loaded;
  loaded.path = path;
  loaded.text = std::move(file.text);
  loaded.sha256 = protocol::sha256_hex(loaded.text);
  loaded.scene = parse_scene(loaded.text, path, std::filesystem::path(path).parent_path());
  return loaded;
}

namespace {

// What this process's memory cgroup still allows, or 0 when it sets no limit or there is none: a container's
// or a batch job's limit is the one the kernel enforces, whatever the machine has. cgroup v2 (the "0::" line
// of /proc/self/cgroup) or v1 (the "memory" controller's line).
std::uint64_t cgroup_headroom_bytes() {
  std::ifstream membership("/proc/self/cgroup");
  std::string line;
  std::string limit_file, usage_file;
  while (std::getline(membership, line)) {
    if (line.rfind("0::", 0) == 0 && limit_file.empty()) {
      const std::string path = line.substr(3);
      const std::string directory = "/sys/fs/cgroup" + (path == "/" ? std::string() : path);
      limit_file = directory + "/memory.max";
      usage_file = directory + "/memory.current";
    }
    if (const auto at = line.find(":memory:"); at != std::string::npos) {
      const std::string path = line.substr(at + 8);
      const std::string directory = "/sys/fs/cgroup/memory" + (path == "/" ? std::string() : path);
      limit_file = directory + "/memory.limit_in_bytes";
      usage_file = directory + "/memory.usage_in_bytes";
    }
  }
  std::string limit_text;
  std::uint64_t usage = 0;
  if (!(std::ifstream(limit_file) >> limit_text) || limit_text == "max") return 0;
  if (!(std::ifstream(usage_file) >> usage)) return 0;
  const std::uint64_t limit = std::strtoull(limit_text.c_str(), nullptr, 10);
  if (limit >= (std::uint64_t{1} << 62)) return 0;  // v1's "no limit" is a page-rounded 2^63
  return limit > usage ? limit - usage : 1;
}

}  // namespace

std::uint64_t available_memory_bytes() {
  std::uint64_t available = 0;
  std::ifstream meminfo("/proc/meminfo");
  std::string key, unit;
  std::uint64_t kilobytes = 0;
  while (meminfo >> key >> kilobytes >> unit)
    if (key == "MemAvailable:") available = kilobytes * 1024;
  if (const std::uint64_t headroom = cgroup_headroom_bytes(); headroom > 0)
    available = available == 0 ? headroom : std::min(available, headroom);
  return available;  // 0: unknown, no check
}

std::string memory_problem(std::uint64_t grains, std::uint64_t available_bytes) {
  const double needed = static_cast<double>(grains) * peak_bytes_per_grain;
  if (available_bytes == 0 || needed <= static_cast<double>(available_bytes)) return "";
  char text[200];
  std::snprintf(text, sizeof text,
                "%.3g grains need about %.3g GB (up to %.0f bytes each, built and running), and this machine "
                "has %.3g GB available",
                static_cast<double>(grains), needed * 1e-9, peak_bytes_per_grain,
                static_cast<double>(available_bytes) * 1e-9);
  return text;
}

namespace {

// A state file's grains and box, with the rest of the saved system in `continued`.
dem::Packing continued_packing(const std::string& path, DemStateInfo& info) {
  LoadedDemState saved = read_dem_state_file(path);
  info = saved.info;
  try {  // here, before any output file exists, not when the run builds its system
    dem::validate_state(saved.state);
  } catch (const std::invalid_argument& bad) {
    throw std::invalid_argument("DEM state file " + path + ": " + bad.what());
  }
  dem::Packing packing;
  packing.particles = std::move(saved.state.particles);
  packing.box = saved.state.box;
  packing.continued = std::make_shared<dem::DemState>(std::move(saved.state));
  return packing;
}

// Where a scene gives grain k's velocity: its own entry for listed grains, the generator's speed, or the
// particle source (a LAMMPS file's Velocities section, a state file).
std::string velocity_pointer(const dem::Scene& s, std::size_t k, const char* key) {
  switch (s.particles.kind) {
    case dem::ParticleSource::Kind::listed: return "/particles/grains/" + std::to_string(k) + "/" + key;
    case dem::ParticleSource::Kind::random_gas:
    case dem::ParticleSource::Kind::fcc: return "/particles/speed";
    default: return "/particles";
  }
}

}  // namespace

std::string initial_velocity_problem(const dem::Scene& s, const dem::Packing& packing, double time_step,
                                     std::string& pointer) {
  const dem::ParticleSystem& g = packing.particles;
  const std::string source =
      s.particles.kind == dem::ParticleSource::Kind::lammps_data ? " (" + s.particles.path + "'s Velocities)"
      : s.particles.kind == dem::ParticleSource::Kind::state     ? " (in " + s.particles.path + ")"
                                                                 : "";
  const double fraction = initial_step_fraction(s.stability);
  for (std::size_t k = 0; k < g.size(); ++k) {
    const std::string grain = "grain " + std::to_string(g.id[k]);
    if (!g.velocity[k].allFinite() || !g.angular_velocity[k].allFinite()) {
      pointer = velocity_pointer(s, k, g.velocity[k].allFinite() ? "angular_velocity" : "velocity");
      return grain + source + ": its " + (g.velocity[k].allFinite() ? "angular velocity" : "velocity") +
             " is not a finite number";
    }
    // A continued run at its state's time step goes on as the run that never stopped would have, which
    // checked its grains' speeds only as it started: a state's grains may be fast (a hot gas) where a scene's
    // first grains may not. At another time step they are a new start's, and checked.
    const bool same_step = packing.continued && packing.continued->clock.time_step == time_step;
    if (s.particles.kind == dem::ParticleSource::Kind::state && same_step) continue;
    // stableNorm: 1e300 m/s is reported as that, not as the infinity its square overflows to
    const double speed = g.velocity[k].stableNorm(), step = speed * time_step;
    if (!(std::isfinite(speed) && step <= fraction * g.radius[k])) {
      pointer = velocity_pointer(s, k, "velocity");
      char text[600];
      std::snprintf(
          text, sizeof text,
          "%s%s starts at %.4g m/s: it would move %.4g m in one time step of %.4g s, more than %.4g %% of "
          "its radius (%.4g m), half the overlap a contact may reach (stability.max_overlap_fraction, "
          "%.4g %%), since two grains close at their speeds' sum: it would pass into or through "
          "another grain between checks. Slow it, or shorten the time step",
          grain.c_str(), source.c_str(), speed, step, time_step, 100.0 * fraction, g.radius[k],
          100.0 * s.stability.max_overlap_fraction);
      return text;
    }
  }
  return "";
}

std::string drag_problem(const dem::Scene& s, const dem::Packing& packing, double time_step,
                         std::string& pointer) {
  // The drag is each grain's own: its rate is known from the grain alone, before any contact, and one past
  // the limit makes the grain's velocity flip sign and grow at every step whatever else the run does.
  const dem::ParticleSystem& g = packing.particles;
  const dem::GlobalDrag::Coefficients drag = s.drag.coefficients();
  for (std::size_t k = 0; k < g.size(); ++k) {
    const double motion = drag.translation(g.radius[k]) * g.inv_mass[k];
    const double spin = drag.spin(g.radius[k]) * g.inv_inertia[k];
    const double rate = std::max(motion, spin);
    if (!(rate * time_step >= 2.0)) continue;
    pointer = drag.fixed ? "/drag/fixed_coefficient" : "/drag/viscosity";
    char text[600];
    std::snprintf(text, sizeof text,
                  "the drag damps grain %lld (r = %.4g m) at %.4g 1/s (%s): rate x dt = %.4g with the time "
                  "step of %.4g s, and velocity-Verlet needs it below 2, or the grain's %s flips sign and "
                  "grows at every step. Less drag, or a time step below %.4g s",
                  static_cast<long long>(g.id[k]), g.radius[k], rate,
                  motion >= spin
                      ? (drag.fixed ? "fixed_coefficient / m on its motion" : "6 pi eta r / m on its motion")
                      : "8 pi eta r^3 / I on its spin",
                  rate * time_step, time_step, motion >= spin ? "velocity" : "spin", 2.0 / rate);
    return text;
  }
  return "";
}

std::string first_strain_problem(const dem::Scene& s, const dem::Packing& packing, double time_step,
                                 std::string& pointer) {
  // A strain-rate axis changes the box as the grains do not matter: its first change is the one
  // BoxControl::apply makes on the packing's box, at the first multiple of box_control.every the run steps
  // through. (A stress axis's depends on the stress, and later ones on the run: those the run finds.)
  const dem::BoxControl& control = s.box_control;
  if (!control.active() || s.box_control_every == 0) return "";
  const std::uint64_t first = packing.continued ? packing.continued->steps : 0;
  const std::uint64_t every = s.box_control_every;
  const std::uint64_t applied = first % every == 0 ? first : (first / every + 1) * every;
  if (applied >= first + s.steps) return "";
  const auto& radii = packing.particles.radius;
  const double minimum = dem::Box::min_periodic_length(*std::max_element(radii.begin(), radii.end()),
                                                       dem::scene_settings(s, packing).skin);
  const dem::Box& box = packing.box;
  for (std::size_t k = 0; k < 3; ++k) {
    const dem::AxisControl& axis = control.axes[k];
    if (axis.mode != dem::AxisMode::strain_rate || !box.periodic[k]) continue;
    const double dt = static_cast<double>(every) * time_step;
    const double length = box.hi[k] - box.lo[k];
    const double grown = length * std::exp(axis.strain_rate * dt);
    const double centre = 0.5 * (box.lo[k] + box.hi[k]);
    // the bounds apply() would set, whose difference it judges
    const double judged = (centre + 0.5 * grown) - (centre - 0.5 * grown);
    if (std::isfinite(grown) && grown > 0.0 && minimum < judged) continue;
    pointer = "/box_control/axes/" + std::to_string(k) + "/strain_rate";
    char text[600];
    std::snprintf(
        text, sizeof text,
        "a strain rate of %.4g 1/s over the box control's %llu step(s) of %.4g s takes periodic axis "
        "%c from %.4g m to %.4g m at its first change (step %llu), and its neighbour list needs more "
        "than %.4g m (2 (2 r + skin)). A smaller rate, or a shorter time step",
        axis.strain_rate, static_cast<unsigned long long>(every), time_step, "xyz"[k], length, grown,
        static_cast<unsigned long long>(applied), minimum);
    return text;
  }
  return "";
}

PreparedScene prepare_scene(const LoadedScene& loaded) {
  return prepare_scene(loaded, available_memory_bytes());
}

PreparedScene prepare_scene(const LoadedScene& loaded, std::uint64_t available_bytes) {
  const dem::Scene& s = loaded.scene;
  dem::Packing packing;
  DemStateInfo continued_info;
  const auto at = [&](const std::string& pointer, const std::string& message) {
    const protocol::TextLocation where = protocol::JsonLocator::scan(loaded.text).find(pointer);
    return SceneError({{loaded.path, where.line, where.column, pointer, message}});
  };
  // A sim/dem check's message, located at `where`: the diagnostic names the scene file and the key, so the
  // check's own "Scene NAME: " and its dotted key ("record.tracked_ids: ") are not said a second time.
  const auto at_checked = [&](const char* where, std::string message) {
    if (const std::string named = "Scene " + s.name + ": "; message.starts_with(named))
      message.erase(0, named.size());
    std::string dotted = std::string(where).substr(1);
    std::replace(dotted.begin(), dotted.end(), '/', '.');
    if (message.starts_with(dotted + ": ")) message.erase(0, dotted.size() + 2);
    return at(where, message);
  };
  // A generator's grain count is known before a byte is allocated: refuse a scene this machine cannot hold,
  // rather than meet the allocator's failure (or the kernel's OOM killer) minutes later.
  const std::uint64_t generated =
      s.particles.kind == dem::ParticleSource::Kind::random_gas ? s.particles.count
      : s.particles.kind == dem::ParticleSource::Kind::fcc
          ? 4 * std::uint64_t(s.particles.fcc_cells) * s.particles.fcc_cells * s.particles.fcc_cells
          : 0;
  if (const std::string problem = memory_problem(generated, available_bytes); !problem.empty())
    throw at("/particles", problem);
  try {
    packing = s.particles.kind == dem::ParticleSource::Kind::state
                  ? continued_packing(s.particles.path, continued_info)
                  : dem::build_packing(s);
  } catch (const std::bad_alloc&) {
    throw at("/particles", "out of memory while building the grains");
  } catch (const std::exception& problem) {
    // particle file contents ("packing reader: FILE:LINE: ..."), a generator that could not place grains, or
    // a state file that cannot be read ("DEM state file FILE: ...")
    throw at_checked("/particles", problem.what());
  }
  // before the output file exists, each check's problem located where the scene gives what it checks
  using PackingCheck = void (*)(const dem::Scene&, const dem::Packing&);
  const std::pair<PackingCheck, const char*> checks[] = {
      {dem::validate_packing, "/particles"},     {dem::validate_tracked_ids, "/record/tracked_ids"},
      {dem::validate_walls, "/walls"},           {dem::validate_overlaps, "/particles"},
      {dem::validate_continued_walls, "/walls"}, {dem::validate_continued_box, "/box_control"},
      {dem::validate_step_count, "/steps"},      {dem::validate_wall_speeds, "/walls"}};
  for (const auto& [check, where] : checks) {
    try {
      check(s, packing);
    } catch (const std::invalid_argument& problem) {
      throw at_checked(where, problem.what());
    }
  }
  PreparedScene prepared;
  if (s.particles.kind == dem::ParticleSource::Kind::state) {
    std::error_code ignored;
    prepared.continued_from =
        std::filesystem::absolute(s.particles.path, ignored).lexically_normal().string();
    prepared.continued_info = continued_info;
  }
  prepared.packing = std::move(packing);
  prepared.grains = prepared.packing.particles.size();
  const dem::GrainTime shortest = dem::shortest_rayleigh_time(s.material, prepared.packing.particles);
  prepared.rayleigh_time = shortest.time;
  prepared.time_step = dem::scene_settings(s, prepared.packing).time_step;
  if (!(prepared.time_step <= max_time_step_rayleigh * prepared.rayleigh_time)) {
    const dem::ParticleSystem& g = prepared.packing.particles;
    std::ostringstream message;
    message << "time step " << prepared.time_step << " s is " << prepared.time_step / prepared.rayleigh_time
            << " Rayleigh times (the grains' shortest t_R, " << prepared.rayleigh_time << " s, grain "
            << g.id[shortest.grain] << "'s: r = " << g.radius[shortest.grain] << " m, density "
            << shortest.density << " kg/m^3); above the stability limit of " << max_time_step_rayleigh
            << " t_R (dense packings need 0.1-0.2 t_R)";
    throw at("/time_step", message.str());
  }
  std::string pointer;
  if (const std::string problem = initial_velocity_problem(s, prepared.packing, prepared.time_step, pointer);
      !problem.empty())
    throw at(pointer, problem);
  if (const std::string problem = drag_problem(s, prepared.packing, prepared.time_step, pointer);
      !problem.empty())
    throw at(pointer, problem);
  if (const std::string problem = first_strain_problem(s, prepared.packing, prepared.time_step, pointer);
      !problem.empty())
    throw at(pointer, problem);
  return prepared;
}

}  // namespace pressrig::dem_scene
