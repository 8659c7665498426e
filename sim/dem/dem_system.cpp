#include "sim/dem/dem_system.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "sim/dem/dem_state.hpp"

namespace pressrig::dem {

namespace {

constexpr std::uint64_t balance_interval = 64;  // steps between two adjustments of the chunk bounds

void validate_settings(const DemSettings& s) {
  if (!(s.time_step > 0.0) || !std::isfinite(s.time_step))
    throw std::invalid_argument("DemSystem: time step must be positive and finite");
  if (!(s.skin > 0.0) || !std::isfinite(s.skin))
    throw std::invalid_argument("DemSystem: skin must be positive");
  if (s.threads < 1) throw std::invalid_argument("DemSystem: threads must be >= 1");
}

// The parts of a state that the force loop trusts without looking: one value per grain in every array, and
// contact flags that are 0 or 1.
void check_state(const DemState& state) {
  auto fail = [](const std::string& what) { throw std::invalid_argument("DemSystem: state " + what); };
  const ParticleSystem& p = state.particles;
  const std::size_t n = p.size();
  if (p.position.size() != n || p.velocity.size() != n || p.angular_velocity.size() != n ||
      p.force.size() != n || p.torque.size() != n || p.mass.size() != n || p.inv_mass.size() != n ||
      p.inv_inertia.size() != n || p.image.size() != n || p.id.size() != n)
    fail("has grain arrays of different lengths (" + std::to_string(n) + " radii)");
  for (std::size_t i = 0; i < n; ++i) {
    const std::string grain = "grain " + std::to_string(p.id[i]);
    if (!(p.radius[i] > 0.0 && std::isfinite(p.radius[i])) ||
        !(p.mass[i] > 0.0 && std::isfinite(p.mass[i])) ||
        !(p.inv_mass[i] > 0.0 && std::isfinite(p.inv_mass[i])) ||
        !(p.inv_inertia[i] > 0.0 && std::isfinite(p.inv_inertia[i])))
      fail(grain + ": its radius, mass or inertia is not a positive finite number");
    if (!p.position[i].allFinite() || !p.velocity[i].allFinite() || !p.angular_velocity[i].allFinite() ||
        !p.force[i].allFinite() || !p.torque[i].allFinite())
      fail(grain + ": its position, velocity, spin, force or torque is not finite");
    // the reciprocals are kept for the bits; they must still be the mass's and the sphere's
    const double inertia = 0.4 * p.mass[i] * p.radius[i] * p.radius[i];
    if (std::abs(p.inv_mass[i] * p.mass[i] - 1.0) > 1e-12 ||
        std::abs(p.inv_inertia[i] * inertia - 1.0) > 1e-12)
      fail(grain + ": its inverse mass or inverse moment of inertia is not that of its mass and radius");
  }
  if (n > 0) {  // ids name grains in records and tracked lists: each once, from 1
    std::vector<std::int64_t> ids(p.id.begin(), p.id.end());
    std::sort(ids.begin(), ids.end());
    if (ids.front() < 1) fail("has a grain id of " + std::to_string(ids.front()) + " (ids start at 1)");
    if (const auto twice = std::adjacent_find(ids.begin(), ids.end()); twice != ids.end())
      fail("has two grains with id " + std::to_string(*twice));
  }
  for (const Wall& w : state.walls)
    if (w.name.empty()) fail("has a wall without a name");
  if (state.wall_contacts.size() != state.walls.size())
    fail("has contact state for " + std::to_string(state.wall_contacts.size()) + " walls and " +
         std::to_string(state.walls.size()) + " walls");
  for (std::size_t w = 0; w < state.walls.size(); ++w) {
    const WallContacts& wc = state.wall_contacts[w];
    const std::string wall = "wall " + state.walls[w].name;
    if (wc.touching.size() != n || wc.sliding.size() != n || wc.history.size() != n || wc.force.size() != n ||
        wc.work.size() != n)
      fail(wall + ": its contact state is not one per grain");
    for (std::size_t i = 0; i < n; ++i)
      if (wc.touching[i] > 1 || wc.sliding[i] > 1 || (wc.sliding[i] && !wc.touching[i]) ||
          !wc.history[i].elastic_force.allFinite() || !wc.force[i].allFinite() || !std::isfinite(wc.work[i]))
        fail(wall + ": grain " + std::to_string(p.id[i]) +
             "'s contact has flags other than 0 and 1, or a force or work that is not finite");
  }
  if (!state.wall_tracks.empty() && state.wall_tracks.size() != state.walls.size())
    fail("has the reckoning of " + std::to_string(state.wall_tracks.size()) + " walls' positions and " +
         std::to_string(state.walls.size()) + " walls");
  for (const WallTrack& t : state.wall_tracks)
    if (!t.origin.allFinite() || !t.velocity.allFinite() || !std::isfinite(t.time_step))
      fail("has a wall whose position is reckoned from values that are not finite");
  if (!std::isfinite(state.clock.origin) || !std::isfinite(state.clock.time_step))
    fail("has its time reckoned from values that are not finite");
  if (!std::isfinite(state.time) || state.time < 0.0)
    fail("has a time that is not a finite time since the start");
  // time = origin + steps at the present dt x dt, bit for bit as the system reckons it
  const TimeTrack& clock = state.clock;
  if (clock.steps > state.steps || clock.time_step < 0.0 ||
      (clock.time_step > 0.0 && std::abs(clock.origin + static_cast<double>(clock.steps) * clock.time_step -
                                         state.time) > 1e-9 * std::max(state.time, clock.time_step)))
    fail("has its time (" + std::to_string(state.time) + " s after " + std::to_string(state.steps) +
         " steps) not reckoned from its origin, time step and steps at that time step");
}

}  // namespace

void validate_state(const DemState& state) {
  check_state(state);
  state.box.validate();
  for (const auto& w : state.walls) w.validate();
  const std::size_t n = state.particles.size();
  if (n > 0 && state.neighbours.skin > 0.0)
    state.box.check_periodic_room(
        *std::max_element(state.particles.radius.begin(), state.particles.radius.end()),
        state.neighbours.skin);
  try {
    NeighbourList::check(state.neighbours, state.particles, state.box);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("DemSystem: state's ") + e.what());
  }
}

DemSystem::DemSystem(DemState state, ContactLaw grain_law, ContactLaw wall_law, GlobalDrag drag,
                     DemSettings settings)
    : grain_law_(grain_law), wall_law_(wall_law), drag_(drag), settings_(settings) {
  validate_state(state);
  drag_.validate();
  validate_settings(settings_);
  const std::size_t n = state.particles.size();
  if (n > 0) {
    // the list keeps the skin it was built with until its next rebuild, which takes settings.skin (so a new
    // skin changes no bits before then): the box must have room for both
    const double r_max = *std::max_element(state.particles.radius.begin(), state.particles.radius.end());
    state.box.check_periodic_room(r_max, settings_.skin);
  }
  neighbours_.restore(std::move(state.neighbours), state.box);  // checked by validate_state above
  particles_ = std::move(state.particles);
  box_ = state.box;
  walls_ = std::move(state.walls);
  wall_contacts_ = std::move(state.wall_contacts);
  wall_tracks_ = std::move(state.wall_tracks);
  time_ = state.time;
  clock_ = state.clock;
  steps_ = state.steps;
  compute_borders(settings_.threads);
}

DemState DemSystem::state() const {
  return {particles_, box_, walls_, wall_contacts_, wall_tracks_, neighbours_.state(), time_, clock_, steps_};
}

DemSystem::DemSystem(ParticleSystem particles, Box box, std::vector<Wall> walls, ContactLaw grain_law,
                     ContactLaw wall_law, GlobalDrag drag, DemSettings settings)
    : particles_(std::move(particles)),
      box_(box),
      walls_(std::move(walls)),
      grain_law_(grain_law),
      wall_law_(wall_law),
      drag_(drag),
      settings_(settings) {
  box_.validate();
  drag_.validate();
  validate_settings(settings_);
  for (const auto& w : walls_) w.validate();
  if (particles_.size() > 0)
    box_.check_periodic_room(*std::max_element(particles_.radius.begin(), particles_.radius.end()),
                             settings_.skin);
  refresh();
}

void DemSystem::sync_wall_state() {
  // Walls may be added, and grains added followed by refresh(), between steps: keep one state per pair.
  const std::size_t n = particles_.size();
  wall_contacts_.resize(walls_.size());
  for (auto& wc : wall_contacts_) {
    wc.touching.resize(n, 0);
    wc.sliding.resize(n, 0);
    wc.history.resize(n, TangentialHistory{});
    wc.force.resize(n, Vec3::Zero());
    wc.work.resize(n, 0.0);
  }
}

void DemSystem::rebuild_neighbours() {
  copy_mirror_state_to_entries();  // the rebuild carries the entries' state over
  const std::vector<std::uint32_t> order =
      neighbours_.rebuild(particles_, box_, settings_.skin, settings_.sort_grains);
  compute_borders(chunk_count() > 0 ? chunk_count() : settings_.threads);
  if (order.empty()) return;
  for (auto& wc : wall_contacts_) {  // wall contact state follows its grain
    WallContacts sorted = wc;
    for (std::size_t i = 0; i < order.size(); ++i) {
      sorted.touching[i] = wc.touching[order[i]];
      sorted.sliding[i] = wc.sliding[order[i]];
      sorted.history[i] = wc.history[order[i]];
      sorted.force[i] = wc.force[order[i]];
      sorted.work[i] = wc.work[order[i]];
    }
    wc = std::move(sorted);
  }
}

void DemSystem::refresh() {
  sync_wall_state();
  rebuild_neighbours();
  compute_forces(0.0, false);
}

void DemSystem::set_threads(int threads) {
  if (threads < 1) throw std::invalid_argument("DemSystem::set_threads: threads must be >= 1");
  settings_.threads = threads;
}

void DemSystem::set_time_step(double dt) {
  if (!(dt > 0.0) || !std::isfinite(dt))
    throw std::invalid_argument("DemSystem::set_time_step: dt must be > 0");
  settings_.time_step = dt;
}

void DemSystem::set_box(const Box& box, bool remap) {
  box.validate();
  // As at construction: a periodic axis no longer than 2 (2 r_max + skin) lets the list hold two images of
  // one partner, and the contact would be counted twice. (BoxControl::apply checks this before it calls.)
  const auto& radii = particles_.radius;
  if (!radii.empty()) box.check_periodic_room(*std::max_element(radii.begin(), radii.end()), settings_.skin);
  if (remap) {
    const Vec3 old_lo = box_.lo;
    const Vec3 scale = box.length().cwiseQuotient(box_.length());
    for (auto& x : particles_.position) x = box.lo + (x - old_lo).cwiseProduct(scale);
  }
  box_ = box;
  neighbours_.update_shifts(box_);
}

void DemSystem::run(std::uint64_t steps) {
  if (steps == 0) return;
  sync_wall_state();
  const double dt = settings_.time_step;
  const std::size_t wall_count = walls_.size();
  wall_tracks_.resize(wall_count);
  for (std::size_t w = 0; w < wall_count; ++w) {
    WallTrack& track = wall_tracks_[w];
    const Wall& wall = walls_[w];
    if (!(wall.point == track.position() && wall.velocity == track.velocity && dt == track.time_step))
      track = {wall.point, wall.velocity, dt, 0};  // moved or re-speeded: reckon from here
  }
  const std::vector<WallTrack> tracks = wall_tracks_;  // read by every thread
  // One parallel region for the whole run and one barrier per step, at the end of the force sweep (which also
  // performs the next step's first kick and drift; see forces.cpp). The rebuild decision is taken by every
  // thread from the same reduced displacement and the same list; only an actual rebuild adds barriers. Three
  // displacement slots rotate: step s reduces into slot s % 3 while every thread reads slot (s - 1) % 3, and
  // the master clears slot (s + 1) % 3, which nobody touches during step s.
  double max_displacement_sq[3] = {0.0, 0.0, 0.0};
  // Each thread's copy of the wall positions (walls move without a barrier), allocated here: nothing inside
  // the region allocates but the rebuilds and border changes, whose failures team_failure_ carries out. The
  // copies are 3 positions (72 bytes) apart, so that no cache line is written by two threads.
  const std::size_t wall_stride = wall_count + 3;
  std::vector<Vec3> wall_points_of_threads(wall_stride * static_cast<std::size_t>(settings_.threads));
#pragma omp parallel num_threads(settings_.threads)
  {
    Vec3* const wall_points = wall_points_of_threads.data() + wall_stride * omp_get_thread_num();
    bool ready = match_chunks_to_team();
    if (ready) {
      drift_pass(max_displacement_sq[2]);
      // after the drift (and whatever the caller edited since the last run)
#pragma omp single
      keep_team_failure([this] { fill_ghosts(); });
      ready = !team_failure_;
    }
    // team_failure_ is read only after the barrier of the single that may have set it.
    for (std::uint64_t s = 0; ready && s < steps; ++s) {
      const double current = max_displacement_sq[(s + 2) % 3];
      if (rebuild_every_step_ || neighbours_.needs_rebuild(current, box_)) {
        // The rebuild replaces the reference positions the decision reads. Until every thread has decided, a
        // thread still on its way out of the last barrier (woken late: a busy host, OMP_WAIT_POLICY=passive)
        // would find the new list, decide against the rebuild and sweep, while the rebuilding thread waited
        // at the single's barrier for it and it waited for that thread's mirrors: the team hung.
#pragma omp barrier
#pragma omp single
        keep_team_failure([this] { rebuild_neighbours(); });
        if (team_failure_) break;
      } else if (s % balance_interval == balance_interval - 1) {
#pragma omp single
        keep_team_failure([this] { balance_chunks(); });
        if (team_failure_) break;
      }
#pragma omp master
      max_displacement_sq[(s + 1) % 3] = 0.0;
      // Every thread computes the same wall positions (origin + n dt v), so they agree bit for bit.
      for (std::size_t w = 0; w < wall_count; ++w)
        wall_points[w] =
            tracks[w].origin + (static_cast<double>(tracks[w].steps + s + 1) * dt) * tracks[w].velocity;
      force_sweep({dt, true, s + 1 < steps, wall_points, s + 1 == steps, sweeps_ + s + 1},
                  max_displacement_sq[s % 3]);
    }
  }
  rethrow_team_failure();
  copy_mirror_state_to_entries();
  sweeps_ += steps;
  for (std::size_t w = 0; w < wall_count; ++w) {
    WallTrack& track = wall_tracks_[w];
    track.steps += steps;
    walls_[w].point = track.position();
  }
  if (dt != clock_.time_step) clock_ = {time_, dt, 0};
  clock_.steps += steps;
  time_ = clock_.origin + static_cast<double>(clock_.steps) * dt;
  steps_ += steps;
}

void DemSystem::drift_pass(double& max_displacement_sq) {
  const double dt = settings_.time_step;
  const double half = 0.5 * dt;
  auto& p = particles_;
  const Vec3* const reference = neighbours_.reference_positions().data();
  const auto n = static_cast<std::ptrdiff_t>(p.size());
#pragma omp for schedule(static) reduction(max : max_displacement_sq)
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    p.velocity[i] += (half * p.inv_mass[i]) * p.force[i];
    p.angular_velocity[i] += (half * p.inv_inertia[i]) * p.torque[i];
    p.position[i] += dt * p.velocity[i];
    max_displacement_sq = std::max(max_displacement_sq, (p.position[i] - reference[i]).squaredNorm());
    p.force[i].setZero();  // the force sweep accumulates into them
    p.torque[i].setZero();
  }
}

void DemSystem::compute_forces(double history_dt, bool final_kick) {
  std::vector<Vec3> wall_points;
  for (const auto& w : walls_) wall_points.push_back(w.point);
  std::fill(particles_.force.begin(), particles_.force.end(), Vec3::Zero());  // the sweep accumulates
  std::fill(particles_.torque.begin(), particles_.torque.end(), Vec3::Zero());
  double unused = 0.0;
  const std::uint64_t sequence = ++sweeps_;
#pragma omp parallel num_threads(settings_.threads)
  {
    if (match_chunks_to_team())
      force_sweep({history_dt, final_kick, false, wall_points.data(), true, sequence}, unused);
  }
  rethrow_team_failure();
  copy_mirror_state_to_entries();
}

void DemSystem::rethrow_team_failure() {
  if (team_failure_) std::rethrow_exception(std::exchange(team_failure_, nullptr));
}

}  // namespace pressrig::dem
