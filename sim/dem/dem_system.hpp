// The DEM integrator: spheres in a periodic/bounded box with flat walls, Hertz-Mindlin-Coulomb contacts with
// contact damping, global drag, velocity-Verlet with rotations.
//
// Lifecycle: construct (validates the configuration and throws std::invalid_argument with context; computes
// the initial forces without advancing contact history, as LAMMPS's setup does), then call step()/run() from
// one driving thread. step() spreads its loops over `threads` OpenMP threads internally; the public methods
// themselves are not re-entrant. Between steps the driving thread may read everything, move walls, change the
// box or edit velocities. Nothing inside run() throws. It allocates a few small buffers when it starts, and
// otherwise only at neighbour-list rebuilds and when the thread chunks are rebalanced (every 64 steps at
// most).
//
// Forces are bitwise independent of the thread count: each grain's force is summed in a fixed order (the
// contacts where it is the partner, in row order of the half list, then those of its own row in ascending
// partner order, then walls, then drag). The force loop is described in forces.cpp.
#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <exception>
#include <memory>
#include <vector>

#include "sim/dem/contact_batch.hpp"
#include "sim/dem/contact_law.hpp"
#include "sim/dem/domain.hpp"
#include "sim/dem/neighbour_list.hpp"
#include "sim/dem/particles.hpp"

namespace pressrig::dem {

struct DemSettings {
  double time_step = 1e-8;  // [s]
  double skin = 2e-5;       // Verlet skin [m]
  int threads = 1;          // OpenMP threads for the force and integration loops
  // Reorder grains by cell at every neighbour-list rebuild (memory locality for large N). Grain indices then
  // change between steps; identify grains by ParticleSystem::id.
  bool sort_grains = false;
};

// Contact state of every grain against one wall (indexed by grain).
struct WallContacts {
  std::vector<std::uint8_t> touching;
  std::vector<std::uint8_t> sliding;
  std::vector<TangentialHistory> history;
  std::vector<Vec3> force;  // force of the wall on the grain at the last evaluation [N]
  // Work the wall has done on the grain since the system was built [J]: force times wall velocity times dt,
  // booked at every step's evaluation (a contact can open and close between two stability checks).
  std::vector<double> work;
};

// How a moving wall's position is reckoned: after n steps of one velocity and time step it is
// origin + (n dt) v, however the steps are split into runs (and into a saved state and its continuation),
// so that splitting a run changes no bits. A caller that moves the wall or changes its velocity, or a new
// time step, starts a new reckoning from where the wall is.
struct WallTrack {
  Vec3 origin = Vec3::Zero();    // [m]
  Vec3 velocity = Vec3::Zero();  // [m/s]
  double time_step = 0.0;        // [s]
  std::uint64_t steps = 0;       // since `origin`

  // Where the reckoning has the wall now [m]: a wall elsewhere was moved by the caller.
  Vec3 position() const { return origin + (static_cast<double>(steps) * time_step) * velocity; }
};

// The system's time reckoned the same way: origin + (steps dt) since the time step last changed.
struct TimeTrack {
  double origin = 0.0;     // [s]
  double time_step = 0.0;  // [s]
  std::uint64_t steps = 0;
};

// One contact as measurements see it.
struct ContactView {
  std::size_t i;
  std::int64_t j;         // partner grain, or -(wall index + 1) for a wall
  Vec3 branch;            // x_i - x_j (image-corrected) for grains; x_i - contact point for walls [m]
  Vec3 force_on_i;        // [N]
  Vec3 normal;            // unit, from j (or the wall) to i
  double overlap;         // [m]
  double contact_radius;  // a = sqrt(R* d) [m]
  bool sliding;
};

struct DemState;  // dem_state.hpp

// Everything DemSystem(DemState, ...) checks of a state that does not depend on the settings, for a caller
// that wants a bad state refused before it builds anything (std::invalid_argument "DemSystem: state ..."):
// one value per grain in every array, positive finite masses and radii with their own reciprocals, finite
// motion, unique ids from 1, named walls, a clock that reckons the state's time, and a neighbour list in
// order.
void validate_state(const DemState& state);

class DemSystem {
 public:
  DemSystem(ParticleSystem particles, Box box, std::vector<Wall> walls, ContactLaw grain_law,
            ContactLaw wall_law, GlobalDrag drag, DemSettings settings);
  // Continues a system saved by state(), from its bits: no force is evaluated, the forces and torques of its
  // last evaluation start the next step, and every contact keeps its history and sliding flag. The laws,
  // drag and settings are the caller's and may differ from the saved system's (a continued scene may change
  // its damping, friction or time step); the list keeps the skin it was built with until its next rebuild,
  // which takes the new one. Throws std::invalid_argument("DemSystem: state ...") naming what is
  // inconsistent.
  DemSystem(DemState state, ContactLaw grain_law, ContactLaw wall_law, GlobalDrag drag, DemSettings settings);
  // A copy of everything the system carries between steps (dem_state.hpp). Between steps only.
  DemState state() const;

  // Advances `steps` velocity-Verlet steps (one parallel region for all of them). What a neighbour-list
  // rebuild or a change of the thread borders throws inside the region (std::bad_alloc, for a large system on
  // a machine short of memory) is rethrown here once every thread has left it; the system is then part-way
  // through the rebuild and is not to be run or measured again, only destroyed.
  void run(std::uint64_t steps);
  void step() { run(1); }

  const ParticleSystem& particles() const { return particles_; }
  // Editing positions between steps is allowed; call refresh() afterwards to rebuild and re-evaluate forces.
  ParticleSystem& mutable_particles() { return particles_; }
  void refresh();

  const Box& box() const { return box_; }
  // Changes the box; with `remap` grains move affinely with it (strain control, as LAMMPS deform remap x).
  // Throws std::invalid_argument (and keeps the box) when the box is invalid or a periodic axis is too short
  // for the largest grain with the skin (Box::check_periodic_room).
  void set_box(const Box& box, bool remap);
  const std::vector<Wall>& walls() const { return walls_; }
  std::vector<Wall>& mutable_walls() { return walls_; }  // move walls or append new ones between steps
  const std::vector<WallContacts>& wall_contacts() const { return wall_contacts_; }
  const NeighbourList& neighbours() const { return neighbours_; }
  const ContactLaw& grain_law() const { return grain_law_; }
  const ContactLaw& wall_law() const { return wall_law_; }
  const GlobalDrag& drag() const { return drag_; }
  const DemSettings& settings() const { return settings_; }
  void set_threads(int threads);
  void set_time_step(double dt);
  // Forces a neighbour-list rebuild before the next force evaluation (tests use it to check history
  // transfer).
  void force_rebuild_every_step(bool on) { rebuild_every_step_ = on; }

  double time() const { return time_; }
  std::uint64_t step_count() const { return steps_; }

  // Visits every contact that was active at the last force evaluation, in a fixed order: the grain pairs
  // row by row, then the wall contacts wall by wall.
  template <class Visitor>
  void for_each_contact(Visitor&& visit) const;
  // The wall contacts alone, in the same order.
  template <class Visitor>
  void for_each_wall_contact(Visitor&& visit) const;

 private:
  // What the force loop needs to know about the step it evaluates.
  struct StepContext {
    double history_dt;        // advance contact history by this (0 for the set-up evaluation)
    bool final_kick;          // finish this step's velocity-Verlet update
    bool drift_next;          // and start the next one (first half kick and drift)
    const Vec3* wall_points;  // where each wall is during this step
    bool record_contacts;     // store every contact's force on its entry (for for_each_contact)
    std::uint64_t sequence;   // this sweep's number: it reads ghost buffer sequence % 2 (see ghosts_)
  };

  void compute_forces(double history_dt, bool final_kick);
  void drift_pass(double& max_displacement_sq);
  void rebuild_neighbours();
  void sync_wall_state();
  // Inside a parallel region of chunk_count() threads: evaluate every contact and finish every grain.
  void force_sweep(const StepContext& step, double& max_displacement_sq);
  // Returns the seconds it waited for other chunks' mirrors.
  template <bool prefetch>
  double sweep_chunk(std::size_t chunk, const StepContext& step, double& max_displacement_sq);
  // Adds the results of the other chunks' mirrors of `chunk`'s crossing entries to its grains' sums, once
  // those chunks have published them; returns the seconds waited.
  double take_mirror_results(std::size_t chunk, const StepContext& step);
  // Copies each mirror's contact state onto its row's entry (one thread, between sweeps): at the end of
  // every parallel region, and before the borders (compute_borders) or the lists (rebuild) are replaced.
  void copy_mirror_state_to_entries();
  double wait_for_mirrors(std::size_t chunk, std::uint64_t sequence) const;
  // Writes the ghosts of `chunk`'s grains for the next sweep, after the chunk's thread has finished them.
  void write_ghosts(std::size_t chunk, const StepContext& step);
  void prefetch_partner(std::int32_t j) const;  // asks for partner j's data ahead of use (large N)
  void prefetch_ghosts(std::size_t chunk, const StepContext& step) const;  // the ghosts `chunk` reads
  // Evaluates a batch of the rows of the chunk that ends at grain `end` and adds it to the grains' sums.
  void flush_batch(ContactBatch& batch, const StepContext& step, std::size_t end);
  // Evaluates `chunk`'s mirrors and adds them to its grains' sums (see forces.cpp).
  void sweep_mirrors(std::size_t chunk, const StepContext& step);
  void flush_mirrors(ContactBatch& batch, const StepContext& step);
  // Walls, drag and the velocity-Verlet update of grains [begin, end), whose force sums are complete.
  void finish_grains(std::size_t begin, std::size_t end, const StepContext& step,
                     double& max_displacement_sq);
  Vec3 wall_force(std::size_t w, const Vec3& wall_point, std::size_t i, double history_dt, Vec3& torque);
  // For `chunks` chunks: each chunk's mirrors (copies of the earlier chunks' contacts with its grains), its
  // ghosts (copies of the grains its mirrors read) and its crossing entries, with the mirror that evaluates
  // each (see forces.cpp).
  void compute_borders(int chunks);
  int chunk_count() const { return chunk_bounds_.empty() ? 0 : static_cast<int>(chunk_bounds_.size() - 1); }
  // Inside a parallel region, by every thread: splits the grains into one chunk per thread of the team if
  // they are split otherwise (one `omp single`). False if that failed (team_failure_): every thread then
  // leaves the region.
  bool match_chunks_to_team();
  // Moves the chunk bounds so that every thread's sweep takes about as long (the cores of a shared host are
  // not equally fast, and a chunk's mirrors cost more). Forces do not depend on the bounds.
  void balance_chunks();

  ParticleSystem particles_;
  Box box_;
  std::vector<Wall> walls_;
  std::vector<WallContacts> wall_contacts_;
  std::vector<WallTrack> wall_tracks_;  // one per wall, brought up to date by run()
  ContactLaw grain_law_;
  ContactLaw wall_law_;
  GlobalDrag drag_;
  DemSettings settings_;
  NeighbourList neighbours_;
  std::vector<std::size_t> chunk_bounds_;  // chunk c is grains [bounds[c], bounds[c+1])
  struct alignas(64) ChunkClock {          // one cache line per chunk: written by its thread
    double seconds = 0.0;  // sweep and finishing time, waits excluded, since the last balancing
  };
  std::vector<ChunkClock> chunk_seconds_;
  std::vector<std::uint8_t> crossing_row_;  // per grain: its row names a grain of a later chunk
  std::uint64_t sweeps_ = 0;                // sweeps so far: the next one's sequence is sweeps_ + 1
  // A chunk's copies of the other chunks' contacts with its grains (mirrors_[mirror_offsets_[c] ..
  // mirror_offsets_[c + 1]), in row order), each with its own contact state: written only by chunk c's
  // thread. Within a run the mirror's state is the contact's; the row's entry is brought up to date
  // (copy_mirror_state_to_entries) when the run ends and before the borders or the lists are replaced.
  struct Mirror {
    NeighbourEntry contact;  // a copy of the row's entry (partner j in this chunk, its image, its state)
    std::uint32_t ghost;     // the row's grain's ghost in this chunk (index into either ghost buffer)
  };
  std::vector<Mirror> mirrors_;
  std::vector<std::size_t> mirror_offsets_;
  // What each mirror found, for the row's own thread: the force and torque on the row's grain (zero when
  // the pair does not touch). Written by the mirror's thread (around the caches) before it publishes
  // mirrors_done_, read by the row's thread after its sweep. The contact state stays in the mirror: sending
  // it too (80 bytes a result instead of 48) made the 2-thread step at N = 4000 about 3 % longer (this
  // project's VM; docs/dem.md, Performance, step 5).
  struct alignas(16) MirrorResult {
    Vec3 force, torque;
  };
  std::vector<MirrorResult> mirror_results_;
  // Each chunk's crossing entries (its rows' entries whose partner is in a later chunk), in row order, and
  // the mirror that evaluates each: crossing_[crossing_offsets_[c] .. crossing_offsets_[c + 1]).
  struct Crossing {
    std::uint32_t entry, grain, mirror;
  };
  std::vector<Crossing> crossing_;
  std::vector<std::size_t> crossing_offsets_;
  // The sweep whose mirrors each chunk has finished (their results streamed out). Written by the chunk's
  // thread (release), read by the others (acquire); reallocated between sweeps when the borders change.
  struct alignas(64) ChunkFlag {
    std::atomic<std::uint64_t> sequence{0};
  };
  std::unique_ptr<ChunkFlag[]> mirrors_done_;
  // Copies of the earlier chunks' grains that a chunk's mirrors read, so that no thread reads another's
  // particle arrays during a sweep (see forces.cpp). Chunk c's ghosts are
  // [ghost_offsets_[c], ghost_offsets_[c + 1]) in each buffer, sorted by grain (ghost_grains_). Sweep s
  // reads buffer s % 2, only on chunk c's thread; the grain's own thread writes buffer (s + 1) % 2 after
  // finishing its grains, and fill_ghosts() writes both between sweeps. The part written every step is one
  // 80-byte record, so that the owner's writes to a reader's ghosts, in ghost order, are one contiguous
  // stream of whole 16-byte words (written around the caches: see forces.cpp).
  struct alignas(16) GhostGrain {
    Vec3 position, velocity, spin;
  };
  struct GhostShape {  // written by fill_ghosts() only
    double radius, mass;
  };
  std::vector<GhostGrain> ghosts_[2];
  std::vector<GhostShape> ghost_shapes_;
  std::vector<std::uint32_t> ghost_grains_;
  std::vector<std::size_t> ghost_offsets_;
  // The ghosts of chunk c's grains, in ghost order (ghost_writes_[ghost_write_offsets_[c] ..]).
  std::vector<std::uint32_t> ghost_writes_;
  std::vector<std::size_t> ghost_write_offsets_;
  // Copies every ghost, into both buffers, from the particle arrays: after the borders change and before a
  // run's first sweep (the caller may have edited the grains, and the first drift moved them). One thread,
  // between sweeps.
  void fill_ghosts();
  // An exception cannot leave an OpenMP region (the process would end, its run file left unfinished), so
  // what the one thread doing a rebuild or a border change throws is kept here; every thread reads it after
  // that single's barrier and the team leaves the region together, and the region's caller rethrows it.
  // Written only inside a single, read only after its barrier.
  std::exception_ptr team_failure_;
  template <class Work>
  void keep_team_failure(Work&& work) noexcept {
    try {
      work();
    } catch (...) {
      team_failure_ = std::current_exception();
    }
  }
  void rethrow_team_failure();
  bool rebuild_every_step_ = false;
  double time_ = 0.0;
  TimeTrack clock_;
  std::uint64_t steps_ = 0;
};

template <class Visitor>
void DemSystem::for_each_contact(Visitor&& visit) const {
  const auto& p = particles_;
  const auto& nl = neighbours_;
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t k = nl.offsets[i]; k < nl.offsets[i + 1]; ++k) {
      if (!nl.entries[k].touching) continue;
      const auto j = static_cast<std::size_t>(nl.entries[k].j);
      const Vec3 branch = p.position[i] - p.position[j] - nl.shift(nl.entries[k].shift_code);
      const double r = branch.norm();
      const double overlap = p.radius[i] + p.radius[j] - r;
      const double r_eff = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]);
      visit(ContactView{i, static_cast<std::int64_t>(j), branch, nl.contact_force[k], branch / r, overlap,
                        std::sqrt(r_eff * std::max(overlap, 0.0)),
                        nl.entries[k].sliding != 0 || grain_law_.tangential.friction == 0.0});
    }
  }
  for_each_wall_contact(visit);
}

template <class Visitor>
void DemSystem::for_each_wall_contact(Visitor&& visit) const {
  const auto& p = particles_;
  for (std::size_t w = 0; w < walls_.size(); ++w) {
    const auto& wc = wall_contacts_[w];
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (!wc.touching[i]) continue;
      Vec3 normal;
      const double dist = walls_[w].surface_distance(p.position[i], normal);
      const double overlap = p.radius[i] - dist;
      visit(ContactView{i, -static_cast<std::int64_t>(w) - 1, dist * normal, wc.force[i], normal, overlap,
                        std::sqrt(p.radius[i] * std::max(overlap, 0.0)),
                        wc.sliding[i] != 0 || wall_law_.tangential.friction == 0.0});
    }
  }
}

}  // namespace pressrig::dem
