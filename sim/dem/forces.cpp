// The force loop, one sweep over the grains per step.
//
// The grains are split into one contiguous chunk per thread. Each thread walks its chunk's rows of the half
// list, stages every touching contact into a ContactBatch and evaluates it batch by batch (SIMD). Each grain
// has one force and one torque sum, which starts the step at zero. The reaction on the partner j is added to
// j's sum at once when j belongs to the same chunk and no other chunk names it; since rows only name partners
// j > i, all of j's partners have been added by the time j's own row adds its contacts. Then the thread
// finishes its grains (walls, drag, velocity-Verlet): once the chunk's rows are evaluated nothing else adds
// to such a grain.
//
// A grain named by a row of an earlier chunk (another thread) is "deferred": its partners' reactions are
// parked on the entries' slots of a reverse list and its own contacts on per-entry actions. It may only be
// finished once every chunk's sweep has passed the rows that name it, since they read its state. Each chunk
// publishes how far its sweep has got (ChunkProgress); a deferred grain is finished by the thread that
// reaches its naming rows last, so the others are long past theirs and it seldom waits. The step's only
// barrier is the end of the sweep loop. (Finishing the deferred grains after a second barrier, shared evenly
// between the threads, was 0-20 % slower on 2 threads in alternating runs.)
//
// Deferred or not, a grain's force is summed as (partners' contacts, in row order), then (its own row's
// contacts, in entry order), then walls and drag, so forces are bitwise the same for any thread count and any
// chunk bounds. The slots are also written on the last step of every run(), for the measurements
// (for_each_contact). One sum per grain replaced a separate partner sum (own row's sum + partners' sum): 48 B
// less per grain, and 4-9 % faster on one thread at 4000 and 32k grains, 2-3 % at 1M.
//
// The chunk bounds move every 64 steps so that every thread's sweep takes about as long (balance_chunks: the
// two cores of this project's host differ by up to 30 %, and a chunk's border grains cost more).
//
// Finishing each grain as soon as its last contact is evaluated (while its data is in cache) was tried and
// measured slower at every N (4000 to 864k grains): interleaving the two access patterns runs about twenty
// memory streams at once, more than the hardware prefetchers follow.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <thread>
#include <vector>

#include "sim/dem/contact_batch.hpp"
#include "sim/dem/dem_system.hpp"

namespace pressrig::dem {

namespace {

// Beyond about 64k grains the partners a row reaches (up to a plane of cells ahead) no longer fit in L2, and
// the sweep fetches their data a few entries early. Measured on the LAMMPS case replicated: 864k grains
// 117 -> 87 ns per particle-step; at 4000 grains, where everything is cached, they would cost 5 %.
constexpr std::size_t prefetch_above_grains = 65536;
constexpr std::size_t prefetch_distance = 16;  // entries ahead (16 and 32 measured alike)

}  // namespace

void DemSystem::compute_deferred(int chunks) {
  const std::size_t n = particles_.size();
  const auto count = static_cast<std::size_t>(chunks);
  if (chunk_bounds_.size() != count + 1 || chunk_bounds_.back() != n) {  // equal shares to start with
    chunk_bounds_.resize(count + 1);
    for (std::size_t c = 0; c <= count; ++c) chunk_bounds_[c] = n * c / count;
    chunk_seconds_.assign(count, ChunkClock{});
  }
  chunk_progress_ = std::make_unique<ChunkProgress[]>(count);
  const auto& nl = neighbours_;
  std::vector<std::uint32_t> deferred;  // in grain order
  for (std::size_t c = 0; c < count; ++c) {
    const std::size_t begin = chunk_bounds_[c], end = chunk_bounds_[c + 1];
    for (std::size_t g = begin; g < end; ++g)
      if (nl.first_partner_row[g] < begin) deferred.push_back(static_cast<std::uint32_t>(g));
  }
  deferred_flag_.assign(n, 0);
  std::vector<std::uint32_t> index(n, 0);
  for (std::size_t q = 0; q < deferred.size(); ++q) {
    deferred_flag_[deferred[q]] = 1;
    index[deferred[q]] = static_cast<std::uint32_t>(q);
  }
  // For each deferred grain and chunk: the row that chunk's sweep must have passed before the grain can be
  // finished (one past the last row of the chunk that names it, or one past the grain's own row).
  std::vector<std::uint32_t> waits(deferred.size() * count, 0);
  for (std::size_t k = 0; k < count; ++k)
    for (std::size_t i = chunk_bounds_[k]; i < chunk_bounds_[k + 1]; ++i)
      for (std::size_t e = nl.offsets[i]; e < nl.offsets[i + 1]; ++e) {
        const auto j = static_cast<std::size_t>(nl.entries[e].j);
        if (deferred_flag_[j]) waits[index[j] * count + k] = static_cast<std::uint32_t>(i + 1);
      }
  std::vector<std::uint32_t> finisher(deferred.size(), 0);
  for (std::size_t q = 0; q < deferred.size(); ++q) {
    const std::size_t own =
        static_cast<std::size_t>(std::upper_bound(chunk_bounds_.begin(), chunk_bounds_.end(), deferred[q]) -
                                 chunk_bounds_.begin() - 1);
    std::uint32_t* need = &waits[q * count];
    need[own] = std::max(need[own], deferred[q] + 1);
    // The thread that reaches its rows naming the grain last (as a fraction of its sweep) finishes it; it
    // rarely has to wait for the others, which got there earlier.
    double latest = -1.0;
    for (std::size_t k = 0; k < count; ++k) {
      if (need[k] == 0) continue;
      const double span = static_cast<double>(chunk_bounds_[k + 1] - chunk_bounds_[k]);
      const double when = static_cast<double>(need[k] - chunk_bounds_[k]) / span;
      if (when > latest) {
        latest = when;
        finisher[q] = static_cast<std::uint32_t>(k);
      }
    }
    need[finisher[q]] = 0;  // it has finished its own sweep by then
  }
  deferred_.clear();
  deferred_waits_.clear();
  deferred_offsets_.assign(count + 1, 0);
  for (std::size_t c = 0; c < count; ++c) {
    for (std::size_t q = 0; q < deferred.size(); ++q)
      if (finisher[q] == c) {
        deferred_.push_back(deferred[q]);
        deferred_waits_.insert(deferred_waits_.end(), waits.begin() + q * count,
                               waits.begin() + (q + 1) * count);
      }
    deferred_offsets_[c + 1] = deferred_.size();
  }
  // A deferred grain's own contacts are parked too (its partners' sum must come first, and is not known
  // before the other chunks have passed it): one action per entry of its row, from own_action_base_[g] on,
  // zero while its contact does not touch.
  own_action_base_.assign(n, 0);
  std::size_t actions = 0;
  for (const std::uint32_t g : deferred) {
    own_action_base_[g] = static_cast<std::uint32_t>(actions);
    actions += nl.offsets[g + 1] - nl.offsets[g];
  }
  own_actions_.assign(actions, Reaction{});
}

void DemSystem::publish_progress(std::size_t chunk, std::uint64_t sequence, std::size_t rows_done) {
  chunk_progress_[chunk].value.store((sequence << 32) | rows_done, std::memory_order_release);
}

namespace {

// Whether a published progress says sweep `sequence` has passed row `need`. Only the low 32 bits of the
// sequence are kept, so the tag is compared for equality: after 2^32 sweeps it wraps, and a stale value from
// the previous sweep must still read as not ready.
bool passed(std::uint64_t progress, std::uint64_t sequence, std::uint32_t need) {
  return (progress >> 32) == (sequence & 0xffffffffu) && (progress & 0xffffffffu) >= need;
}

}  // namespace

void DemSystem::match_chunks_to_team() {
#pragma omp single
  if (chunk_count() != omp_get_num_threads()) compute_deferred(omp_get_num_threads());
}

void DemSystem::balance_chunks() {
  const auto count = static_cast<std::size_t>(chunk_count());
  const std::size_t n = particles_.size();
  if (count < 2 || n < 2 * count) return;  // nothing to share out
  std::vector<double> rate(count);
  double total = 0.0;
  for (std::size_t c = 0; c < count; ++c) {
    const double seconds = chunk_seconds_[c].seconds;
    const double grains = static_cast<double>(chunk_bounds_[c + 1] - chunk_bounds_[c]);
    if (!(seconds > 0.0) || grains < 1.0) return;  // nothing measured yet
    rate[c] = grains / seconds;
    total += rate[c];
  }
  // Each chunk's new share is proportional to the rate its thread achieved; half of the correction is
  // applied, so that one noisy interval cannot swing the bounds.
  std::vector<std::size_t> bounds(count + 1, 0);
  double cumulative = 0.0;
  std::size_t largest_move = 0;
  for (std::size_t c = 0; c < count; ++c) {
    cumulative += rate[c] / total;
    const double target = c + 1 == count ? static_cast<double>(n) : cumulative * static_cast<double>(n);
    const double blended = 0.5 * (target + static_cast<double>(chunk_bounds_[c + 1]));
    bounds[c + 1] = std::clamp(static_cast<std::size_t>(blended), bounds[c] + 1, n - (count - c - 1));
    if (c + 1 == count) bounds[c + 1] = n;
    const std::size_t moved = bounds[c + 1] > chunk_bounds_[c + 1] ? bounds[c + 1] - chunk_bounds_[c + 1]
                                                                   : chunk_bounds_[c + 1] - bounds[c + 1];
    largest_move = std::max(largest_move, moved);
  }
  for (auto& clock : chunk_seconds_) clock.seconds = 0.0;
  if (largest_move * 200 < n) return;  // within 0.5 %: not worth new deferred lists
  chunk_bounds_ = bounds;
  compute_deferred(static_cast<int>(count));
}

void DemSystem::flush_batch(ContactBatch& batch, const StepContext& step) {
  evaluate_batch(grain_law_, step.history_dt, batch);
  auto& p = particles_;
  auto& nl = neighbours_;
  const std::uint8_t* const deferred = deferred_flag_.data();
  Vec3* const force = p.force.data();
  Vec3* const torque = p.torque.data();
  // Consecutive contacts mostly share grain i: keep its sums in registers while they do. The sums continue
  // from the grain's stored value (its partners' sum, then its own contacts so far), so a row split across
  // batches adds in the same order as one that is not.
  // A deferred grain's sums are never touched here: another thread may be finishing it as soon as this
  // chunk's progress passes its row.
  Vec3 force_sum = Vec3::Zero(), torque_sum = Vec3::Zero();
  const auto take = [&](std::uint32_t g) {
    if (deferred[g]) return;
    force_sum = force[g];
    torque_sum = torque[g];
  };
  const auto put_back = [&](std::uint32_t g) {
    if (deferred[g]) return;
    force[g] = force_sum;
    torque[g] = torque_sum;
  };
  std::uint32_t current = batch.size ? batch.grain[0] : 0;
  if (batch.size) take(current);
  for (std::size_t c = 0; c < batch.size; ++c) {
    const std::uint32_t k = batch.entry[c];
    const std::uint32_t i = batch.grain[c];
    if (i != current) {
      put_back(current);
      current = i;
      take(current);
    }
    const Vec3 f(batch.force_x[c], batch.force_y[c], batch.force_z[c]);
    const Vec3 torque_i(batch.torque_i_x[c], batch.torque_i_y[c], batch.torque_i_z[c]);
    if (deferred[i]) {  // its partners' sum is not complete yet: park the contact, in entry order
      Reaction& action = own_action(i, k);
      action.force = f;
      action.torque = torque_i;
    } else {
      force_sum += f;
      torque_sum += torque_i;
    }
    const Vec3 torque_j(batch.torque_j_x[c], batch.torque_j_y[c], batch.torque_j_z[c]);
    NeighbourEntry& e = nl.entries[k];
    const auto j = static_cast<std::size_t>(e.j);
    // A partner in this chunk takes the reaction at once (its row comes later, so its sum starts with its
    // partners); a deferred one reads it from the entry's slot, which is also written on a run's last step
    // for the measurements (for_each_contact).
    if (!deferred[j]) {
      force[j] += -f;
      torque[j] += torque_j;
    }
    if (deferred[j] || step.record_contacts) {
      Reaction& reaction = nl.reactions[nl.reaction_slot[k]];
      reaction.force = -f;
      reaction.torque = torque_j;
    }
    e.history.elastic_force = Vec3(batch.spring_x[c], batch.spring_y[c], batch.spring_z[c]);
    e.sliding = batch.sliding[c];
    e.touching = 1;
  }
  if (batch.size) put_back(current);
  batch.size = 0;
}

// Used by the large-N sweep only: compiled into the small-N one, even skipped, it cost that sweep 5 %.
[[gnu::always_inline]] inline void DemSystem::prefetch_partner(std::int32_t j) const {
  __builtin_prefetch(particles_.position.data() + j);
  __builtin_prefetch(particles_.velocity.data() + j);
  __builtin_prefetch(particles_.angular_velocity.data() + j);
  __builtin_prefetch(particles_.force.data() + j, 1);
  __builtin_prefetch(particles_.torque.data() + j, 1);
  // radius and mass too: without them these two loads were the sweep's hottest stalls at 1M grains (perf)
  __builtin_prefetch(particles_.radius.data() + j);
  __builtin_prefetch(particles_.mass.data() + j);
}

template <bool prefetch>
void DemSystem::sweep_chunk(std::size_t chunk, const StepContext& step, double& max_displacement_sq) {
  auto& p = particles_;
  auto& nl = neighbours_;
  const std::size_t begin = chunk_bounds_[chunk], end = chunk_bounds_[chunk + 1];
  const Vec3* const position = p.position.data();
  const Vec3* const velocity = p.velocity.data();
  const Vec3* const spin = p.angular_velocity.data();
  const double* const radius = p.radius.data();
  NeighbourEntry* const entries = nl.entries.data();
  const double* const mass = p.mass.data();
  const std::size_t* const offsets = nl.offsets.data();
  const std::uint32_t* const first_partner_row = nl.first_partner_row.data();

  ContactBatch batch;
  const std::size_t entry_count = nl.entries.size();

  for (std::size_t i = begin; i < end; ++i) {
    const Vec3 xi = position[i];
    const Vec3 vi = velocity[i];
    const Vec3 wi = spin[i];
    const double ri = radius[i];
    const double mi = mass[i];
    const bool row_deferred = deferred_flag_[i] != 0;
    for (std::size_t k = offsets[i]; k < offsets[i + 1]; ++k) {
      if constexpr (prefetch) {
        if (k + prefetch_distance < entry_count) prefetch_partner(entries[k + prefetch_distance].j);
      }
      NeighbourEntry& e = entries[k];
      const std::int32_t j = e.j;
      const Vec3 branch = xi - position[j] - nl.shift(e.shift_code);
      const double rj = radius[j];
      const double reach = ri + rj;
      const double distance_sq = branch.squaredNorm();
      if (distance_sq >= reach * reach) {
        if (e.touching) {  // the contact just opened: forget it
          e.touching = 0;
          e.sliding = 0;
          e.history = TangentialHistory{};
          nl.reactions[nl.reaction_slot[k]] = Reaction{};
          if (row_deferred) own_action(i, k) = Reaction{};
        }
        continue;
      }
      const std::size_t c = batch.size++;
      batch.entry[c] = static_cast<std::uint32_t>(k);
      batch.grain[c] = static_cast<std::uint32_t>(i);
      batch.branch_x[c] = branch.x();
      batch.branch_y[c] = branch.y();
      batch.branch_z[c] = branch.z();
      batch.distance_sq[c] = distance_sq;
      batch.radius_i[c] = ri;
      batch.radius_j[c] = rj;
      batch.mass_i[c] = mi;
      batch.mass_j[c] = mass[j];
      const Vec3 relative = vi - velocity[j];
      batch.velocity_x[c] = relative.x();
      batch.velocity_y[c] = relative.y();
      batch.velocity_z[c] = relative.z();
      const Vec3 spins = ri * wi + rj * spin[j];
      batch.spin_x[c] = spins.x();
      batch.spin_y[c] = spins.y();
      batch.spin_z[c] = spins.z();
      batch.spring_x[c] = e.history.elastic_force.x();
      batch.spring_y[c] = e.history.elastic_force.y();
      batch.spring_z[c] = e.history.elastic_force.z();
      if (batch.full()) {
        flush_batch(batch, step);
        publish_progress(chunk, step.sequence, i);  // rows before i are evaluated
      }
    }
  }
  flush_batch(batch, step);
  publish_progress(chunk, step.sequence, end);
  finish_grains<false>(
      [&](auto&& finish) __attribute__((always_inline)) {
        for (std::size_t g = begin; g < end; ++g)
          if (first_partner_row[g] >= begin) finish(g);
      },
      step, max_displacement_sq);
}

Vec3 DemSystem::wall_force(std::size_t w, const Vec3& wall_point, std::size_t i, double history_dt,
                           Vec3& torque) {
  const Wall& wall = walls_[w];
  WallContacts& wc = wall_contacts_[w];
  const auto& p = particles_;
  Vec3 towards_grain;
  const double distance = wall.surface_distance(p.position[i], wall_point, towards_grain);
  const double overlap = p.radius[i] - distance;
  if (overlap <= 0.0) {
    if (wc.touching[i]) {
      wc.touching[i] = 0;
      wc.sliding[i] = 0;
      wc.history[i] = TangentialHistory{};
      wc.force[i].setZero();
    }
    return Vec3::Zero();
  }
  ContactGeometry g;
  g.normal = towards_grain;
  g.overlap = overlap;
  g.effective_radius = p.radius[i];
  g.effective_mass = p.mass[i];
  g.contact_radius = std::sqrt(g.effective_radius * overlap);
  const Vec3 relative = p.velocity[i] - wall.velocity;
  g.normal_velocity = relative.dot(g.normal);
  g.tangential_velocity =
      relative - g.normal_velocity * g.normal + g.normal.cross(p.radius[i] * p.angular_velocity[i]);
  const ContactLaw::Result r = wall_law_.evaluate(g, history_dt, wc.history[i], wc.sliding[i]);
  const Vec3 f = r.normal_force * g.normal + r.tangential_force;
  torque -= distance * g.normal.cross(r.tangential_force);
  wc.touching[i] = 1;
  wc.force[i] = f;
  return f;
}

// Finishes grains: takes their force sums (or sums what was parked for deferred ones), adds walls and drag,
// and completes the velocity-Verlet step. `Grains` yields the indices (a chunk minus its deferred grains, or
// the deferred grains assigned to one thread); the per-step constants are read once here, not once per grain.
// Inlined with its lambdas: one call per grain cost the sweep 15 %.
template <bool from_slots, class Grains>
[[gnu::always_inline]] inline void DemSystem::finish_grains(const Grains& grains, const StepContext& step,
                                                            double& max_displacement_sq) {
  auto& p = particles_;
  const auto& nl = neighbours_;
  const Reaction* const reactions = nl.reactions.data();
  const Reaction* const own_actions = own_actions_.data();
  const std::uint32_t* const own_action_base = own_action_base_.data();
  const std::size_t* const offsets = nl.offsets.data();
  const std::size_t* const reverse_offsets = nl.reverse_offsets.data();
  const Vec3* const reference = nl.reference_positions().data();
  Vec3* const force = p.force.data();
  Vec3* const torque = p.torque.data();
  Vec3* const velocity = p.velocity.data();
  Vec3* const spin = p.angular_velocity.data();
  Vec3* const position = p.position.data();
  const double* const radius = p.radius.data();
  const double* const inv_mass = p.inv_mass.data();
  const double* const inv_inertia = p.inv_inertia.data();
  const std::size_t wall_count = walls_.size();
  const bool fixed_drag = drag_.fixed_coefficient >= 0.0;
  const double fixed_coefficient = drag_.fixed_coefficient;
  const double stokes = 6.0 * std::numbers::pi * drag_.viscosity;
  const double rotational =
      drag_.rotational && drag_.viscosity > 0.0 ? 8.0 * std::numbers::pi * drag_.viscosity : 0.0;
  const double dt = settings_.time_step;
  const double half = 0.5 * dt;
  double max_sq = max_displacement_sq;
  grains([&](std::size_t i) __attribute__((always_inline)) {
    // the partners' contacts in row order, then the grain's own in entry order (the same bits by either
    // route: a parked slot is zero, or skipped, unless its contact touches, and adding +0 changes nothing)
    Vec3 f, t;
    if constexpr (from_slots) {
      f.setZero();
      t.setZero();
      for (std::size_t q = reverse_offsets[i]; q < reverse_offsets[i + 1]; ++q) {
        f += reactions[q].force;  // zero unless touching
        t += reactions[q].torque;
      }
      // zero unless touching, like the slots: the finishing thread need not read the row's entries, which
      // the grain's own thread writes
      const Reaction* const own = own_actions + own_action_base[i];
      for (std::size_t a = 0; a < offsets[i + 1] - offsets[i]; ++a) {
        f += own[a].force;
        t += own[a].torque;
      }
    } else {
      f = force[i];
      t = torque[i];
    }
    for (std::size_t w = 0; w < wall_count; ++w)
      f += wall_force(w, step.wall_points[w], i, step.history_dt, t);
    const double r = radius[i];
    f -= (fixed_drag ? fixed_coefficient : stokes * r) * velocity[i];
    if (rotational > 0.0) t -= (rotational * r * r * r) * spin[i];
    // Within a run the sums restart from zero for the next step; the last step leaves the total force for
    // the measurements and the next run's first kick (drift_pass), which clears it.
    if (step.drift_next) {
      force[i].setZero();
      torque[i].setZero();
    } else {
      force[i] = f;
      torque[i] = t;
    }
    if (step.final_kick) {
      velocity[i] += (half * inv_mass[i]) * f;
      spin[i] += (half * inv_inertia[i]) * t;
    }
    if (step.drift_next) {  // the next step's first half kick and drift, fused here to save a sweep
      velocity[i] += (half * inv_mass[i]) * f;
      spin[i] += (half * inv_inertia[i]) * t;
      position[i] += dt * velocity[i];
      max_sq = std::max(max_sq, (position[i] - reference[i]).squaredNorm());
    }
  });
  max_displacement_sq = max_sq;
}

double DemSystem::wait_for_progress(std::size_t chunk, std::uint64_t sequence, std::uint32_t rows) const {
  const auto& progress = chunk_progress_[chunk].value;
  if (passed(progress.load(std::memory_order_acquire), sequence, rows)) return 0.0;  // the usual case
  const double start = omp_get_wtime();
  for (unsigned spins = 0; !passed(progress.load(std::memory_order_acquire), sequence, rows); ++spins) {
    if (spins > 4096) std::this_thread::yield();  // the other thread may have lost its core
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }
  return omp_get_wtime() - start;
}

double DemSystem::finish_deferred(std::size_t chunk, const StepContext& step, double& max_displacement_sq) {
  const auto count = static_cast<std::size_t>(chunk_count());
  double waited = 0.0;
  finish_grains<true>(
      [&](auto&& finish) {
        for (std::size_t q = deferred_offsets_[chunk]; q < deferred_offsets_[chunk + 1]; ++q) {
          const std::uint32_t* need = &deferred_waits_[q * count];
          for (std::size_t k = 0; k < count; ++k)
            if (need[k] != 0) waited += wait_for_progress(k, step.sequence, need[k]);
          finish(deferred_[q]);
        }
      },
      step, max_displacement_sq);
  return waited;
}

void DemSystem::force_sweep(const StepContext& step, double& max_displacement_sq) {
  const auto chunks = static_cast<std::ptrdiff_t>(chunk_count());
  // One iteration per thread (the team has chunk_count() threads), so chunk c is the c-th contiguous range
  // and all chunks run at once. The loop's end is the step's only barrier.
#pragma omp for schedule(static, 1) reduction(max : max_displacement_sq)
  for (std::ptrdiff_t c = 0; c < chunks; ++c) {
    const double start = omp_get_wtime();
    if (particles_.size() > prefetch_above_grains)
      sweep_chunk<true>(static_cast<std::size_t>(c), step, max_displacement_sq);
    else
      sweep_chunk<false>(static_cast<std::size_t>(c), step, max_displacement_sq);
    const double waited = finish_deferred(static_cast<std::size_t>(c), step, max_displacement_sq);
    chunk_seconds_[c].seconds += omp_get_wtime() - start - waited;
  }
}

}  // namespace pressrig::dem
