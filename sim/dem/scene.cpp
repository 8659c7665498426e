#include "sim/dem/scene.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>

#include "sim/dem/dem_state.hpp"
#include "sim/dem/overlaps.hpp"
#include "sim/dem/time_scales.hpp"

namespace pressrig::dem {

namespace {

[[noreturn]] void fail(const Scene& s, const std::string& what) {
  throw std::invalid_argument("Scene " + s.name + ": " + what);
}

std::string metres(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g m", value);
  return text;
}

double mean_volume(const ParticleSource& src) {
  // E[r^3] for r uniform in r0 (1 +- p): r0^3 (1 + p^2)
  return 4.0 / 3.0 * std::numbers::pi * std::pow(src.radius, 3) *
         (1.0 + src.polydispersity * src.polydispersity);
}

Packing random_gas(const Scene& scene) {
  const ParticleSource& src = scene.particles;
  std::mt19937_64 rng(src.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double length = std::cbrt(static_cast<double>(src.count) * mean_volume(src) / src.volume_fraction);
  Packing p;
  p.box.hi = Vec3::Constant(length);
  // random sequential addition on a coarse grid of buckets (minimum image)
  // Buckets at least a contact wide, and no more than about one per grain: a dilute gas would otherwise ask
  // for a grid of (length / diameter)^3 buckets, 5e8 of them for 1000 grains at a volume fraction of 1e-6.
  const double by_size = std::floor(length / (2.0 * src.radius * (1.0 + src.polydispersity)));
  const double by_count = std::ceil(std::cbrt(static_cast<double>(src.count)));
  const int buckets = static_cast<int>(std::clamp(std::min(by_size, by_count), 1.0, 1024.0));
  std::vector<std::vector<std::size_t>> grid(static_cast<std::size_t>(buckets) * buckets * buckets);
  auto bucket = [&](double x) { return std::clamp(static_cast<int>(x / length * buckets), 0, buckets - 1); };
  for (std::size_t n = 0; n < src.count; ++n) {
    const double r = src.radius * (1.0 + src.polydispersity * (2.0 * u(rng) - 1.0));
    bool placed = false;
    for (int attempt = 0; attempt < 100000 && !placed; ++attempt) {
      const Vec3 x(u(rng) * length, u(rng) * length, u(rng) * length);
      const int b[3] = {bucket(x.x()), bucket(x.y()), bucket(x.z())};
      bool free = true;
      for (int dx = -1; dx <= 1 && free; ++dx)
        for (int dy = -1; dy <= 1 && free; ++dy)
          for (int dz = -1; dz <= 1 && free; ++dz) {
            const int c[3] = {(b[0] + dx + buckets) % buckets, (b[1] + dy + buckets) % buckets,
                              (b[2] + dz + buckets) % buckets};
            for (std::size_t j : grid[(static_cast<std::size_t>(c[0]) * buckets + c[1]) * buckets + c[2]]) {
              Vec3 d = x - p.particles.position[j];
              for (int k = 0; k < 3; ++k) d[k] -= length * std::round(d[k] / length);
              if (d.norm() < r + p.particles.radius[j]) {
                free = false;
                break;
              }
            }
          }
      if (!free) continue;
      const Vec3 v = src.speed * Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
      const std::size_t i = p.particles.add(x, r, scene.material.density, v);
      grid[(static_cast<std::size_t>(b[0]) * buckets + b[1]) * buckets + b[2]].push_back(i);
      placed = true;
    }
    if (!placed)
      fail(scene, "random gas: could not place grain " + std::to_string(n) + " at volume fraction " +
                      std::to_string(src.volume_fraction) + " (random addition jams near 0.38)");
  }
  return p;
}

Packing fcc(const Scene& scene) {
  const ParticleSource& src = scene.particles;
  const int n = src.fcc_cells;
  const double cell = std::cbrt(4.0 * mean_volume(src) / src.volume_fraction);
  std::mt19937_64 rng(src.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Packing p;
  p.box.hi = Vec3::Constant(n * cell);
  const Vec3 basis[4] = {Vec3(0.25, 0.25, 0.25), Vec3(0.75, 0.75, 0.25), Vec3(0.75, 0.25, 0.75),
                         Vec3(0.25, 0.75, 0.75)};
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b)
      for (int c = 0; c < n; ++c)
        for (const Vec3& q : basis) {
          const double r = src.radius * (1.0 + src.polydispersity * (2.0 * u(rng) - 1.0));
          const Vec3 v = src.speed * Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
          p.particles.add(cell * (Vec3(a, b, c) + q), r, scene.material.density, v);
        }
  return p;
}

void validate_listed(const Scene& s) {
  const ParticleSource& src = s.particles;
  if (src.grains.empty()) fail(s, "particles.grains: a listed source needs at least one grain");
  try {
    src.box.validate();
  } catch (const std::invalid_argument& e) {
    fail(s, std::string("particles.box: ") + e.what());
  }
  std::vector<std::int64_t> ids;
  for (std::size_t n = 0; n < src.grains.size(); ++n) {
    const ListedGrain& g = src.grains[n];
    const std::string where = "particles.grains[" + std::to_string(n) + "]: ";
    if (g.id == 0) fail(s, where + "id must be >= 1 (negative: its place in the list, from 1)");
    if (!(g.radius > 0.0) || !std::isfinite(g.radius)) fail(s, where + "radius must be > 0 and finite");
    if (!g.position.allFinite() || !g.velocity.allFinite() || !g.angular_velocity.allFinite())
      fail(s, where + "position, velocity and angular_velocity must be finite");
    for (int k = 0; k < 3; ++k)
      if (g.position[k] < src.box.lo[k] || g.position[k] >= src.box.hi[k])
        fail(s, where + "centre lies outside particles.box on axis " + std::to_string(k));
    ids.push_back(g.id_at(n));
  }
  std::sort(ids.begin(), ids.end());
  if (const auto twice = std::adjacent_find(ids.begin(), ids.end()); twice != ids.end())
    fail(s, "particles.grains: grain id " + std::to_string(*twice) + " is used twice");
}

Packing listed(const Scene& scene) {
  Packing p;
  p.box = scene.particles.box;
  const auto& grains = scene.particles.grains;
  for (std::size_t n = 0; n < grains.size(); ++n) {
    const ListedGrain& g = grains[n];
    p.particles.add(g.position, g.radius, scene.material.density, g.velocity, g.angular_velocity, g.id_at(n));
  }
  return p;
}

// The periodic axes of the box the scene's grains will have: a plain table's box is never periodic.
std::array<bool, 3> effective_periodic(const Scene& s) {
  return s.particles.kind == ParticleSource::Kind::xyzr ? std::array<bool, 3>{false, false, false}
                                                        : s.periodic;
}

// The walls a packing runs against: a continued run's are its state's.
const std::vector<Wall>& packing_walls(const Scene& s, const Packing& packing) {
  return packing.continued ? packing.continued->walls : s.walls;
}

// Messages name walls, so a name must say which.
void validate_wall_names(const Scene& s, const std::vector<Wall>& walls) {
  std::vector<std::string> names;
  for (const Wall& w : walls) names.push_back(w.name);
  std::sort(names.begin(), names.end());
  if (const auto twice = std::adjacent_find(names.begin(), names.end()); twice != names.end())
    fail(s, "walls: the name " + *twice + " is used twice");
}

// A plane on a periodic axis has grains wrap from its side to behind it; a cylinder's axis may lie along one.
void validate_wall_axes(const Scene& s, const std::vector<Wall>& walls, const std::array<bool, 3>& periodic) {
  for (const Wall& w : walls)
    for (int k = 0; k < 3; ++k)
      if (w.shape == WallShape::plane && periodic[static_cast<std::size_t>(k)] && w.normal[k] != 0.0)
        fail(s, "wall " + w.name + ": its normal has a component along periodic axis " +
                    axis_name(static_cast<std::size_t>(k)) +
                    " (a grain crossing that axis would land behind the wall); make the axis bounded");
}

std::string percent(double fraction) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g %%", 100.0 * fraction);
  return text;
}

// The monitor would take a start beyond its overlap limit for a blow-up at step 0 and blame the loading.
std::string beyond_the_limit(const Scene& s) {
  return ", beyond the stability limit of " + percent(s.stability.max_overlap_fraction) +
         " (stability.max_overlap_fraction)";
}

// Why grain i cannot start where it is against `w` (its centre on the wrong side, or an overlap beyond the
// limit), or "" when it can.
std::string wall_problem(const Scene& s, const Wall& w, const ParticleSystem& g, std::size_t i) {
  Vec3 towards_grain;
  const double distance = w.surface_distance(g.position[i], towards_grain);
  const double overlap = (g.radius[i] - distance) / g.radius[i];
  if (distance >= 0.0 && !(overlap > s.stability.max_overlap_fraction)) return "";
  const std::string grain = "grain " + std::to_string(g.id[i]) + " (r = " + metres(g.radius[i]) + ")";
  if (distance >= 0.0)
    return grain + " overlaps wall " + w.name + " by " + percent(overlap) + " of its radius at the start" +
           beyond_the_limit(s);
  if (w.shape == WallShape::plane)
    return grain + " lies behind wall " + w.name + ": its centre is " + metres(-distance) +
           " on the side the wall's normal points away from (grains start on the side it points to)";
  return grain + " lies outside wall " + w.name + ": its centre is " + metres(w.radius - distance) +
         " from the cylinder's axis, whose radius is " + metres(w.radius) + " (grains start inside it)";
}

ThermoRow thermo_row(const DemSystem& sys, int rattler_contacts) {
  const Stress st = stress(sys);
  const ContactStatistics cs = contact_statistics(sys, rattler_contacts);
  const Mat3 total = st.total();
  return {sys.step_count(),
          sys.time(),
          kinetic_energy(sys.particles()).total(),
          contact_elastic_energy(sys),
          st.pressure(),
          st.contact_pressure(),
          Vec3(total(0, 0), total(1, 1), total(2, 2)),
          cs.coordination,
          cs.coordination_without_rattlers,
          cs.sliding_fraction,
          sys.box().length()};
}

}  // namespace

void validate_scene(const Scene& s) {
  const ParticleSource& src = s.particles;
  using Kind = ParticleSource::Kind;
  if ((src.kind == Kind::lammps_data || src.kind == Kind::xyzr) && src.path.empty())
    fail(s, "particles.path is required for a file source");
  if (src.kind == Kind::random_gas || src.kind == Kind::fcc) {
    if (!(src.radius > 0.0)) fail(s, "particles.radius must be > 0");
    if (!(src.polydispersity >= 0.0 && src.polydispersity < 1.0))
      fail(s, "particles.polydispersity must be in [0, 1)");
    if (!(src.volume_fraction > 0.0 && src.volume_fraction < 0.74))
      fail(s, "particles.volume_fraction must be in (0, 0.74)");
    if (src.kind == Kind::random_gas && src.count == 0) fail(s, "particles.count must be > 0");
    if (src.kind == Kind::fcc && src.fcc_cells < 1) fail(s, "particles.fcc_cells must be >= 1");
    if (!std::isfinite(src.speed) || src.speed < 0.0) fail(s, "particles.speed must be finite and >= 0");
  }
  if (src.kind == Kind::listed) validate_listed(s);
  if (src.kind == Kind::state) {
    if (src.path.empty()) fail(s, "particles.path is required for a state source");
    if (!s.walls.empty())
      fail(s,
           "a continued scene's walls are its state's: give their new velocities by name "
           "(particles.wall_velocities), not walls");
  }
  if (s.time_step < 0.0 || !std::isfinite(s.time_step))
    fail(s, "time_step must be >= 0 (0: from time_step_rayleigh)");
  if (s.time_step == 0.0 && !(s.time_step_rayleigh > 0.0 && s.time_step_rayleigh <= 1.0))
    fail(s, "time_step_rayleigh must be in (0, 1]");
  if (!(s.skin_radii > 0.0)) fail(s, "skin_radii must be > 0");
  if (s.thermo_every == 0) fail(s, "thermo_every must be >= 1");
  if (s.check_every == 0 || s.box_control_every == 0)
    fail(s, "check_every and box_control_every must be >= 1");
  if (s.threads < 1) fail(s, "threads must be >= 1");
  try {
    s.material.validate("scene " + s.name + " material");
    s.wall_material.validate("scene " + s.name + " wall material");
    make_contact_law(s.material, s.material, s.contact, "scene " + s.name + " contact");
    make_contact_law(s.material, s.wall_material, s.wall_contact, "scene " + s.name + " wall contact");
    s.drag.validate();
    s.box_control.validate();
    for (const auto& w : s.walls) w.validate();
  } catch (const std::invalid_argument& e) {
    fail(s, e.what());
  }
  validate_wall_names(s, s.walls);
  validate_wall_axes(s, s.walls, effective_periodic(s));
  for (int k = 0; k < 3; ++k)
    if (s.box_control.axes[static_cast<std::size_t>(k)].mode != AxisMode::fixed &&
        !s.periodic[static_cast<std::size_t>(k)])
      fail(s, "box control on axis " + std::to_string(k) + " needs a periodic axis");
}

Packing build_packing(const Scene& s) {
  Packing p;
  switch (s.particles.kind) {
    case ParticleSource::Kind::lammps_data: p = read_lammps_data_file(s.particles.path); break;
    case ParticleSource::Kind::xyzr: p = read_xyzr_file(s.particles.path, s.material.density); break;
    case ParticleSource::Kind::random_gas: p = random_gas(s); break;
    case ParticleSource::Kind::fcc: p = fcc(s); break;
    case ParticleSource::Kind::listed: p = listed(s); break;
    case ParticleSource::Kind::state:
      fail(s,
           "particles from a state file come with the rest of the saved system: the caller loads it into "
           "Packing::continued (pressrig dem does) and calls run_scene(scene, packing)");
  }
  if (s.particles.kind != ParticleSource::Kind::xyzr) p.box.periodic = s.periodic;
  return p;
}

DemSettings scene_settings(const Scene& s, const Packing& packing) {
  const auto& radii = packing.particles.radius;
  double r_mean = 0.0;
  for (double r : radii) r_mean += r / static_cast<double>(radii.size());
  DemSettings settings;
  settings.time_step =
      s.time_step > 0.0 ? s.time_step
                        : s.time_step_rayleigh * shortest_rayleigh_time(s.material, packing.particles).time;
  settings.skin = s.skin_radii * r_mean;
  settings.threads = s.threads;
  settings.sort_grains = s.sort_grains;
  return settings;
}

void validate_packing(const Scene& s, const Packing& packing) {
  const ParticleSystem& g = packing.particles;
  if (g.size() == 0) fail(s, "no grains");
  try {
    packing.box.validate();
    packing.box.check_periodic_room(*std::max_element(g.radius.begin(), g.radius.end()),
                                    scene_settings(s, packing).skin);
  } catch (const std::invalid_argument& e) {
    fail(s, std::string("the packing's ") + e.what());
  }
  for (std::size_t i = 0; i < g.size(); ++i)
    if (!(std::isfinite(g.inv_mass[i]) && g.inv_mass[i] > 0.0 && std::isfinite(g.inv_inertia[i]) &&
          g.inv_inertia[i] > 0.0))
      fail(s, "grain " + std::to_string(g.id[i]) + " (r = " + metres(g.radius[i]) +
                  "): its mass or moment of inertia is not a positive finite number in double precision");
}

void validate_tracked_ids(const Scene& s, const Packing& packing) {
  if (s.tracked_ids.empty()) return;
  for (std::int64_t id : s.tracked_ids)
    if (id < 1) fail(s, "record.tracked_ids: grain ids start at 1, got " + std::to_string(id));
  std::vector<std::int64_t> ids(packing.particles.id.begin(), packing.particles.id.end());
  std::sort(ids.begin(), ids.end());
  for (std::int64_t id : s.tracked_ids)
    if (!std::binary_search(ids.begin(), ids.end(), id))
      fail(s, "record.tracked_ids: no grain has id " + std::to_string(id));
}

void validate_walls(const Scene& s, const Packing& packing) {
  const ParticleSystem& g = packing.particles;
  for (const Wall& w : packing_walls(s, packing))
    for (std::size_t i = 0; i < g.size(); ++i)
      if (const std::string problem = wall_problem(s, w, g, i); !problem.empty()) fail(s, problem);
}

void validate_overlaps(const Scene& s, const Packing& packing) {
  const ParticleSystem& g = packing.particles;
  const PairOverlap deepest = deepest_overlap(g, packing.box);
  if (!deepest.same_centre && !(deepest.fraction > s.stability.max_overlap_fraction)) return;
  const std::string pair =
      "grains " + std::to_string(g.id[deepest.i]) + " and " + std::to_string(g.id[deepest.j]);
  if (deepest.same_centre) {
    const Vec3& x = g.position[deepest.i];
    fail(s, pair + " have the same centre (" + metres(x.x()) + ", " + metres(x.y()) + ", " + metres(x.z()) +
                "): no contact between them has a direction");
  }
  fail(s, pair + " overlap by " + percent(deepest.fraction) + " of the smaller radius at the start" +
              beyond_the_limit(s));
}

// A wall that closes on the grains by more than the overlap limit in one step drives a grain past the limit
// before any force can answer, and between two checks it can carry a grain through itself. (A plane that
// recedes, or slides in its own plane, and a cylinder that slides along its axis, cannot.)
void validate_wall_speeds(const Scene& s, const Packing& packing) {
  const auto& radii = packing.particles.radius;
  if (radii.empty()) return;  // validate_packing's to refuse
  const double time_step = scene_settings(s, packing).time_step;
  const double r_min = *std::min_element(radii.begin(), radii.end());
  const double most = s.stability.max_overlap_fraction * r_min;
  for (const Wall& w : packing_walls(s, packing)) {
    Vec3 velocity = w.velocity;
    if (packing.continued)
      for (const WallVelocity& given : s.particles.wall_velocities)
        if (given.wall == w.name) velocity = given.velocity;
    const double along = velocity.dot(w.normal);
    const double closing = w.shape == WallShape::plane ? along : (velocity - along * w.normal).norm();
    if (!(closing * time_step > most)) continue;
    char speed[96];
    std::snprintf(speed, sizeof speed, "%.4g m/s x %.4g s", closing, time_step);
    fail(s,
         "wall " + w.name + " closes on the grains by " + metres(closing * time_step) + " per time step (" +
             speed + "), more than the " + percent(s.stability.max_overlap_fraction) +
             " of the smallest grain radius (" + metres(r_min) +
             ") that a contact's overlap may reach (stability.max_overlap_fraction): it would drive grains "
             "into it, or through it between checks. Slow the wall, or shorten the time step");
  }
}

void validate_continued_walls(const Scene& s, const Packing& packing) {
  if (!packing.continued) return;
  const std::vector<Wall>& walls = packing.continued->walls;
  try {  // a state file's walls, as a scene's are checked
    for (const Wall& w : walls) w.validate();
  } catch (const std::invalid_argument& e) {
    fail(s, std::string("the state's ") + e.what());
  }
  validate_wall_names(s, walls);
  validate_wall_axes(s, walls, packing.box.periodic);
  for (std::size_t k = 0; k < s.particles.wall_velocities.size(); ++k)
    for (std::size_t before = 0; before < k; ++before)
      if (s.particles.wall_velocities[before].wall == s.particles.wall_velocities[k].wall)
        fail(s, "walls: wall " + s.particles.wall_velocities[k].wall + " is given a new velocity twice");
  for (const WallVelocity& given : s.particles.wall_velocities)
    if (std::none_of(walls.begin(), walls.end(), [&](const Wall& w) { return w.name == given.wall; })) {
      std::string names;
      for (const Wall& w : walls) names += (names.empty() ? "" : ", ") + w.name;
      fail(s, "the state has no wall " + given.wall +
                  " to give a new velocity (its walls: " + (names.empty() ? "none" : names) + ")");
    }
}

void validate_step_count(const Scene& s, const Packing& packing) {
  constexpr std::uint64_t most = std::numeric_limits<std::int64_t>::max();
  const std::uint64_t first = packing.continued ? packing.continued->steps : 0;
  if (first > most || s.steps > most - first)
    fail(s, "steps: " + std::to_string(s.steps) + " steps after step " + std::to_string(first) +
                " would count past step " + std::to_string(most));
}

void validate_continued_box(const Scene& s, const Packing& packing) {
  if (!packing.continued) return;
  for (std::size_t k = 0; k < 3; ++k)
    if (s.box_control.axes[k].mode != AxisMode::fixed && !packing.box.periodic[k])
      fail(s, std::string("box control on axis ") + axis_name(k) +
                  " needs a periodic axis, and the state's box is bounded there");
}

SceneResult run_scene(const Scene& s, const SceneCallbacks& cb) {
  validate_scene(s);
  return run_scene(s, build_packing(s), cb);
}

SceneResult run_scene(const Scene& s, Packing packing, const SceneCallbacks& cb) {
  const auto start = std::chrono::steady_clock::now();
  validate_scene(s);
  validate_packing(s, packing);
  validate_tracked_ids(s, packing);
  validate_walls(s, packing);
  validate_overlaps(s, packing);
  validate_continued_walls(s, packing);
  validate_continued_box(s, packing);
  validate_step_count(s, packing);
  validate_wall_speeds(s, packing);
  if (packing.continued)
    for (const WallVelocity& given : s.particles.wall_velocities)
      for (Wall& w : packing.continued->walls)
        if (w.name == given.wall) w.velocity = given.velocity;
  const auto& radii = packing.particles.radius;
  const double r_max = *std::max_element(radii.begin(), radii.end());
  const DemSettings settings = scene_settings(s, packing);
  const double rayleigh = shortest_rayleigh_time(s.material, packing.particles).time;
  SceneResult result;
  result.time_step = settings.time_step;
  result.grains = packing.particles.size();
  DemSystem sys = [&] {
    try {
      ContactLaw grain_law = make_contact_law(s.material, s.material, s.contact, "scene " + s.name);
      ContactLaw wall_law =
          make_contact_law(s.material, s.wall_material, s.wall_contact, "scene " + s.name + " walls");
      if (!packing.continued)
        return DemSystem(std::move(packing.particles), packing.box, s.walls, grain_law, wall_law, s.drag,
                         settings);
      DemState state = std::move(*packing.continued);
      state.particles = std::move(packing.particles);
      state.box = packing.box;
      return DemSystem(std::move(state), grain_law, wall_law, s.drag, settings);
    } catch (const std::invalid_argument& e) {
      fail(s, e.what());
    }
  }();
  StabilityLimits limits = s.stability;
  if (s.box_control.active()) limits.check_energy = false;  // the box does work the monitor cannot book
  StabilityMonitor monitor(limits, rayleigh);
  std::vector<std::int64_t> tracked = s.tracked_ids;  // sorted: a million grains each look their id up
  std::sort(tracked.begin(), tracked.end());
  // Steps are the system's (a continued scene's go on from its state's), and so are the event boundaries: a
  // scene continued from a state saved at any step records, controls and checks at the steps the run that
  // never stopped would have. Its first step records every table, whichever are due.
  const std::uint64_t first = sys.step_count(), last = first + s.steps;
  auto report = [&](std::uint64_t step, bool every_table = false) {
    auto due = [&](std::uint64_t every) { return every && (every_table || step % every == 0); };
    if (due(s.thermo_every)) {
      result.last = thermo_row(sys, rattler_min_contacts(s.contact.friction));
      if (cb.thermo) cb.thermo(result.last);
    }
    if (due(s.trajectory_every) && cb.trajectory) {
      std::vector<TrajectoryRow> rows;
      const auto& g = sys.particles();
      for (std::size_t i = 0; i < g.size(); ++i)
        if (std::binary_search(tracked.begin(), tracked.end(), g.id[i]))
          rows.push_back({sys.step_count(), sys.time(), g.id[i], g.unwrapped(i, sys.box().length()),
                          g.velocity[i], g.angular_velocity[i]});
      cb.trajectory(rows);
    }
    if (due(s.contacts_every) && cb.contacts) {
      std::vector<ContactRow> rows;
      const auto& ids = sys.particles().id;
      sys.for_each_contact([&](const ContactView& c) {
        rows.push_back({ids[c.i], c.j >= 0 ? ids[static_cast<std::size_t>(c.j)] : c.j, c.force_on_i, c.normal,
                        c.overlap, c.sliding});
      });
      cb.contacts(sys.step_count(), sys.time(), rows);
    }
    if (cb.records_done) cb.records_done(sys.step_count());
  };
  report(first, true);
  result.stability = monitor.check(sys);
  result.setup_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // advance in chunks that end on every event boundary
  std::uint64_t step = first;
  auto next_multiple = [&](std::uint64_t every) { return every ? (step / every + 1) * every : last; };
  while (step < last && result.stability.ok()) {
    if (cb.stop_requested && cb.stop_requested()) {
      result.stopped = true;
      break;
    }
    // The box changes at the start of a step, from the stress of the forces the last step ended with, so that
    // the forces this step ends with, its rows and a state saved after it, are those of the new box. (Changed
    // after the step instead, a row's stress was of the box before: a one-step strain's row, and the first
    // row of a hold continued from its state, showed the unstrained stress to the bit.)
    if (s.box_control.active() && step % s.box_control_every == 0) {
      const BoxChange change =
          s.box_control.apply(sys, static_cast<double>(s.box_control_every) * settings.time_step);
      if (!change.ok()) {  // the box is as it was, and so are this step's rows (written at its end)
        const std::string axis = axis_name(static_cast<std::size_t>(change.short_axis));
        std::ostringstream what;
        what << "DEM blow-up at step " << step << " (t = " << sys.time() << " s): ";
        if (change.impossible) {
          what << "the box servo asked for an impossible box (axis " << axis << " " << change.length
               << " m long); its strain rate, or its stress gain, is far too large for this time step";
        } else {
          what << "the box control would shrink periodic axis " << axis << " to " << metres(change.length)
               << ", and its neighbour list needs more than " << metres(change.minimum)
               << " (2 (2 r + skin), with its largest grain's r = " << metres(r_max) << " and the skin, "
               << metres(settings.skin) << "); the box is kept at "
               << metres(sys.box().length()[change.short_axis])
               << ". Its strain rate or stress target compresses it more than its grains allow";
        }
        result.stability = {StabilityStatus::runaway_box, step, what.str()};
        break;
      }
    }
    std::uint64_t target = last;
    for (std::uint64_t every : {s.thermo_every, s.trajectory_every, s.contacts_every, s.check_every,
                                s.box_control.active() ? s.box_control_every : 0})
      target = std::min(target, next_multiple(every));
    // and often enough for a stop request to be heard, however far apart the scene's events are: at most
    // 1e7 particle-steps (about half a second on one core), or 10 steps, so that a huge system does not pay
    // a run's own first and last passes at every step
    target = std::min(target, step + std::max<std::uint64_t>(
                                         10, 10'000'000 / std::max<std::size_t>(1, sys.particles().size())));
    sys.run(target - step);
    step = target;
    if (step % s.check_every == 0 || step == last) result.stability = monitor.check(sys);
    report(step);
  }
  result.steps_done = step - first;
  result.checks = monitor.cost();
  if (step % s.thermo_every != 0 && step != first) {  // (the first step's row is there already)
    result.last = thermo_row(sys, rattler_min_contacts(s.contact.friction));
    // The state a run ends on belongs in the file even when thermo_every does not divide the steps (or an
    // interrupt came between two rows); not a blown-up one, whose last good row is already there.
    if (result.stability.ok() && cb.thermo) {
      cb.thermo(result.last);
      if (cb.records_done) cb.records_done(sys.step_count());
    }
  }
  if (result.stability.ok() && cb.ended) cb.ended(sys);
  return result;
}

}  // namespace pressrig::dem
