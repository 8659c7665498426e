// A DEM scene as data, and run_scene, the entry point the `pressrig dem` command calls (the CLI parses the
// scene JSON described in docs/dem.md into this struct and writes the HDF5 file from the callbacks).
// Lifecycle: fill a Scene, call run_scene from one thread; it validates (throws std::invalid_argument naming
// the scene and the field), builds the DemSystem, runs it with box control and blow-up checks, and reports
// rows through the callbacks on the calling thread as it goes. A blow-up ends the run with a status, not a
// throw.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "sim/dem/box_control.hpp"
#include "sim/dem/contact_law.hpp"
#include "sim/dem/domain.hpp"
#include "sim/dem/measurements.hpp"
#include "sim/dem/packing_reader.hpp"
#include "sim/dem/stability.hpp"

namespace pressrig::dem {

// One grain of a listed source, as the scene states it (its density is the material's).
struct ListedGrain {
  Vec3 position = Vec3::Zero();          // [m]
  double radius = 0.0;                   // [m]
  Vec3 velocity = Vec3::Zero();          // [m/s]
  Vec3 angular_velocity = Vec3::Zero();  // [rad/s]
  std::int64_t id = -1;                  // negative: its place in the list, from 1

  // The id the grain carries: its own, or its place in the list (`index` from 0) plus one.
  std::int64_t id_at(std::size_t index) const { return id >= 0 ? id : static_cast<std::int64_t>(index + 1); }
};

// A wall of a continued run given a new velocity (the state's walls keep theirs otherwise).
struct WallVelocity {
  std::string wall;              // its name in the state
  Vec3 velocity = Vec3::Zero();  // [m/s]
};

struct ParticleSource {
  // listed: a few grains given one by one, with their velocities (impacts, the verification cases);
  // state: the whole system a run saved (dem_state.hpp), grains, walls and every contact's history, which
  // the caller loads into Packing::continued
  enum class Kind : std::uint8_t { lammps_data, xyzr, random_gas, fcc, listed, state };
  Kind kind = Kind::random_gas;
  std::string path;                           // lammps_data, xyzr, state
  std::vector<WallVelocity> wall_velocities;  // state
  std::size_t count = 1000;                   // random_gas
  int fcc_cells = 5;                          // fcc: N = 4 n^3
  double volume_fraction = 0.3;               // random_gas, fcc (sets the periodic cube)
  double radius = 1e-4;                       // generators: mean radius [m]
  double polydispersity = 0.0;                // generators: radii uniform in r (1 +- p)
  double speed = 0.0;                         // generators: velocity components uniform in +- speed/2 [m/s]
  std::uint64_t seed = 1;
  std::vector<ListedGrain> grains;  // listed
  Box box;                          // listed: the domain (periodic flags come from Scene::periodic)
};

struct Scene {
  std::string name = "scene";
  ParticleSource particles;
  Material material;
  ContactParameters contact;
  GlobalDrag drag;
  std::vector<Wall> walls;
  Material wall_material;
  ContactParameters wall_contact;
  std::array<bool, 3> periodic{true, true, true};  // applied to the box of files and generators
  double time_step = 0.0;                          // [s]; if 0, time_step_rayleigh * the shortest t_R
  double time_step_rayleigh = 0.1;
  double skin_radii = 0.2;  // Verlet skin in mean radii
  std::uint64_t steps = 1000;
  std::uint64_t thermo_every = 100;
  std::vector<std::int64_t> tracked_ids;  // grains whose trajectories are reported
  std::uint64_t trajectory_every = 0;     // 0: never
  std::uint64_t contacts_every = 0;       // contact snapshots; 0: never
  BoxControl box_control;
  std::uint64_t box_control_every = 10;
  StabilityLimits stability;
  std::uint64_t check_every = 100;
  int threads = 1;
  bool sort_grains = false;
};

struct ThermoRow {
  std::uint64_t step;
  double time;              // [s]
  double kinetic_energy;    // [J]
  double elastic_energy;    // [J]
  double pressure;          // contact + kinetic [Pa]
  double contact_pressure;  // virial only (LAMMPS compute pressure NULL virial) [Pa]
  Vec3 normal_stress;       // sigma_xx, yy, zz [Pa]
  double coordination;
  double coordination_without_rattlers;
  double sliding_fraction;
  Vec3 box_length;  // [m]
};

struct TrajectoryRow {
  std::uint64_t step;
  double time;
  std::int64_t id;
  Vec3 position;  // unwrapped [m]
  Vec3 velocity;
  Vec3 angular_velocity;
};

struct ContactRow {
  std::int64_t id_i, id_j;  // id_j < 0: wall -(index + 1)
  Vec3 force_on_i;
  Vec3 normal;  // unit, from j (or the wall) to i
  double overlap;
  bool sliding;
};

// Called on the thread that runs the scene. `stop_requested` is polled before each stretch of steps
// (stretches end at every recording, check and box-control step: at most check_every steps apart); when it
// returns true the run ends there, as stopped, with everything recorded so far.
struct SceneCallbacks {
  std::function<bool()> stop_requested;
  std::function<void(const ThermoRow&)> thermo;
  std::function<void(const std::vector<TrajectoryRow>&)> trajectory;
  std::function<void(std::uint64_t step, double time, const std::vector<ContactRow>&)> contacts;
  // After the records of a step (thermo, trajectories, contacts: whichever were due, perhaps none), before
  // the next steps run: where a recorder can make them durable together.
  std::function<void(std::uint64_t step)> records_done;
  // Once, when the run has ended completed or stopped (not blown up), with the system as it ended: where a
  // caller saves its state (DemSystem::state) for a scene to continue from. What it throws leaves run_scene.
  std::function<void(const DemSystem&)> ended;
};

struct SceneResult {
  StabilityReport stability;  // ok() unless the run blew up
  bool stopped = false;       // ended early because stop_requested returned true
  std::uint64_t steps_done = 0;
  double time_step = 0.0;
  std::size_t grains = 0;
  ThermoRow last{};
  // Wall time before the first step: building the system (neighbour list, first forces) and the step-0
  // records. The rest of a run's time is its steps and their records.
  double setup_seconds = 0.0;
  StabilityCost checks;  // the stability monitor's, part of the run's time
};

// Throws std::invalid_argument("Scene <name>: ...") when the scene is malformed or unphysical.
void validate_scene(const Scene& scene);
SceneResult run_scene(const Scene& scene, const SceneCallbacks& callbacks = {});
// The same, from a packing the caller has already built with build_packing(scene) (and perhaps checked),
// so that a large particle file is read once. It is checked again here: the checks cost little.
// A continued scene (source "state") runs from the packing's `continued` state, with the bits the saved run
// would have gone on with: its walls are the state's (scene.walls must be empty), each named in
// particles.wall_velocities taking its new velocity; the box is the state's; steps and times in the rows go
// on from the state's. The laws, drag, time step, skin, box control and records are the scene's.
SceneResult run_scene(const Scene& scene, Packing packing, const SceneCallbacks& callbacks = {});

// The grains and box a scene starts from (files read, generators run); exposed for tests and tools. A state
// source is loaded by the caller (sim/dem reads no HDF5): it throws for one.
Packing build_packing(const Scene& scene);
// What the scene's integrator runs with on this packing: dt from time_step or time_step_rayleigh and the
// grains' shortest Rayleigh time (shortest_rayleigh_time: each grain's own density, as a LAMMPS file gives
// it), the skin from skin_radii and the mean radius. The packing must have grains.
DemSettings scene_settings(const Scene& scene, const Packing& packing);
// Throw std::invalid_argument("Scene <name>: ...") when the packing cannot be run as the scene says: no
// grains, a box that is empty or too short on a periodic axis for its largest grain and the skin, or a grain
// whose mass or moment of inertia is not a positive finite number; or when a tracked id is no grain's.
// run_scene checks both; a caller checks them first to report a bad packing before it creates any output.
void validate_packing(const Scene& scene, const Packing& packing);
void validate_tracked_ids(const Scene& scene, const Packing& packing);
// Throws std::invalid_argument("Scene <name>: ...") naming the grain and the wall when a grain's centre lies
// behind a plane (on the side its normal points away from) or outside a cylinder, or when it overlaps a wall
// by more than stability.max_overlap_fraction of its radius. run_scene checks it too.
void validate_walls(const Scene& scene, const Packing& packing);
// Throws std::invalid_argument("Scene <name>: ...") naming the two grains when two grains have the same
// centre or overlap by more than stability.max_overlap_fraction of the smaller radius: the deepest such pair,
// found on a cell grid (overlaps.hpp). Smaller overlaps, as packings from files have, are fine. Call it after
// validate_packing (it needs the periodic box's room); run_scene checks it too.
void validate_overlaps(const Scene& scene, const Packing& packing);
// For a continued packing (Packing::continued; nothing to check otherwise), throw
// std::invalid_argument("Scene <name>: ...") when the state's walls break a scene's rules for walls (a bad
// direction or radius, a name used twice, a plane across a periodic axis) or the scene gives a new velocity
// to a wall the state does not have (naming the state's walls); and when it controls an axis on which the
// state's box is bounded.
void validate_continued_walls(const Scene& scene, const Packing& packing);
void validate_continued_box(const Scene& scene, const Packing& packing);
// A scene's steps, counted on from a continued state's, stay within a signed 64-bit step count (the rows'
// step column): throws std::invalid_argument naming both.
void validate_step_count(const Scene& scene, const Packing& packing);
// Throws std::invalid_argument("Scene <name>: ...") naming the wall when a wall closes on the grains by more
// than stability.max_overlap_fraction of the smallest radius in one time step (scene_settings' dt), with the
// new velocities a continued scene gives its state's walls. Call it after validate_continued_walls.
void validate_wall_speeds(const Scene& scene, const Packing& packing);

}  // namespace pressrig::dem
