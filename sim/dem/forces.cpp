// The force loop, one sweep over the grains per step.
//
// The grains are split into one contiguous chunk per thread. Each thread walks its chunk's rows of the half
// list, stages every touching contact into a ContactBatch and evaluates it batch by batch (SIMD). Each grain
// has one force and one torque sum, which starts the step at zero. The reaction on the partner j is added to
// j's sum at once when j belongs to the same chunk; since rows only name partners j > i, all of j's partners
// have been added by the time j's own row adds its contacts. Then the thread finishes its grains (walls,
// drag, velocity-Verlet).
//
// A contact whose row is in an earlier chunk than its partner crosses the border. The partner's thread
// evaluates it, from its own copy of the contact (a "mirror", copied from the entry whenever the lists are
// rebuilt or the bounds move), before its own rows: it comes first in the partner's sum, as in one thread's
// row order. The mirror keeps the contact's state, streams out what the row's side needs (the force and
// torque on the row's grain), and the chunk publishes that its mirrors are done. Rows are in ascending
// partner order, so a row's crossing entries are its last: the row's thread skips them in its sweep and,
// after it, adds the mirrors' results to its grains' sums in entry order, which is where they come on one
// thread. The entries get the mirrors' state back when a run ends and before the borders or the lists are
// replaced. So every grain's sum is complete on its own thread, no thread writes another's grains, and each
// contact is evaluated once.
//
// Nor does a thread read another's particle arrays. The grains of earlier chunks that a chunk's mirrors read
// come from its own copies of them, its ghosts, in two buffers: sweep s reads buffer s % 2, and each grain's
// thread, having finished its grains, writes their ghosts for the next sweep into the other buffer. The only
// wait within a step is for the mirrors' results, which are ready long before a chunk has swept its rows;
// the step's only barrier is the end of the sweep loop.
//
// Until 2026-12-15 the chunks read each other's arrays, and a grain that another chunk read was finished
// only once that chunk had passed the rows that read it (each chunk published its progress). The owner's
// writes to lines the other core had read then had to take each line back from that core: on this project's
// VM the finishing pass over a chunk's own grains took 23-25 ns per grain against 7.5 on one thread (8000
// grains, 2 threads). Paired 2-thread speed-ups at N = 4000, each run alternating with the step before it:
// 1.38-1.40 reading the arrays; 1.52-1.54 with ghosts read after the same waits; 1.59 (the arrays: 1.37)
// with the ghosts written around the caches; 1.70-1.72 (the step before: 1.61-1.70) with two buffers and
// no waits. Until then, too, each crossing contact was evaluated twice, by the row and by the mirror; the
// rows taking the mirrors' results made the 2-thread step 5-7 % shorter (frozen runs, four alternations).
//
// Before the mirrors, the partner's reactions were parked on per-entry slots and the grain was finished by
// whichever thread reached its rows last. The mirrors (then evaluated on both sides) cost about 1074 extra
// contact evaluations per step at N = 4000 (7 % of the entries), and saved the parking and the gathering. On
// 2 threads that measured the same, within noise (paired speed-ups 1.39-1.46 against 1.41-1.45, five
// alternating runs); on one thread, where the border checks went from the batch flush, 2-7 % faster at 4000,
// 32k and 864k grains. Forces are bitwise the same for any thread count and any chunk bounds: a grain's force
// is summed as (partners' contacts, in row order), then (its own row's contacts, in entry order: ascending
// partner), then walls and drag. Each contact's force is also stored on its entry on the last step of every
// run(), for the measurements (for_each_contact).
//
// The chunk bounds move every 64 steps so that every thread's sweep takes about as long (balance_chunks: the
// two cores of this project's host differ by up to 40 %, and a chunk's mirrors cost more).
//
// Finishing each grain as soon as its last contact is evaluated (while its data is in cache) was tried and
// measured slower at every N (4000 to 864k grains): interleaving the two access patterns runs about twenty
// memory streams at once, more than the hardware prefetchers follow.
#include <omp.h>
#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <cassert>
#include <cmath>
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

// Copies a record that another core reads next (a ghost, a mirror's result) with non-temporal stores. The
// reader holds the record's lines from the last sweep, so an ordinary store must first take each line back
// from the reader's core: 12-17 us of a 130 us step at N = 4000 on 2 threads (this project's VM), for the
// ghosts alone. Consecutive records fill whole lines, which go to memory without being read first, and the
// reader streams them in.
template <class Record>
[[gnu::always_inline]] inline void stream_record(Record* to, const Record* from) {
  static_assert(sizeof(Record) % 16 == 0 && alignof(Record) >= 16);
#if defined(__x86_64__)
  auto* words_to = reinterpret_cast<__m128i*>(to);
  const auto* words_from = reinterpret_cast<const __m128i*>(from);
  for (std::size_t w = 0; w < sizeof(Record) / 16; ++w)
    _mm_stream_si128(words_to + w, _mm_load_si128(words_from + w));
#else
  *to = *from;
#endif
}

// Orders the streamed records before what follows (the step's barrier, or a published flag): non-temporal
// stores are not ordered by ordinary atomics.
inline void finish_streamed_writes() {
#if defined(__x86_64__)
  _mm_sfence();
#endif
}

}  // namespace

void DemSystem::compute_borders(int chunks) {
  const std::size_t n = particles_.size();
  const auto count = static_cast<std::size_t>(chunks);
  if (chunk_bounds_.size() != count + 1 || chunk_bounds_.back() != n) {  // equal shares to start with
    chunk_bounds_.resize(count + 1);
    for (std::size_t c = 0; c <= count; ++c) chunk_bounds_[c] = n * c / count;
    chunk_seconds_.assign(count, ChunkClock{});
  }
  const auto& nl = neighbours_;
  std::vector<std::uint32_t> chunk_of(n, 0);
  for (std::size_t c = 0; c < count; ++c)
    for (std::size_t g = chunk_bounds_[c]; g < chunk_bounds_[c + 1]; ++g)
      chunk_of[g] = static_cast<std::uint32_t>(c);
  // One pass over the entries that cross a border (row and partner in different chunks; the partner's chunk
  // is the later one, as j > i):
  // - each chunk's mirrors: the crossing entries that name its grains, in row order, with a copy of their
  //   contact state (the two copies then evolve to the same bits);
  // - the grains each chunk reads from other chunks (its ghosts: its mirrors' row grains);
  // - each chunk's crossing entries, in row order, with the mirror that evaluates each;
  // - the rows that cross.
  struct MirrorOf {
    std::uint32_t entry, grain, chunk, index;  // the mirror is mirrors_of[chunk][index]
  };
  std::vector<std::vector<Mirror>> mirrors_of(count);
  std::vector<std::vector<std::uint32_t>> reads(count);
  std::vector<std::vector<MirrorOf>> crossing_of(count);
  crossing_row_.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = nl.offsets[i]; k < nl.offsets[i + 1]; ++k) {
      const NeighbourEntry& e = nl.entries[k];
      const auto j = static_cast<std::size_t>(e.j);
      // the sweep stops a crossing row at its first entry in a later chunk (NeighbourList keeps rows sorted)
      assert(k == nl.offsets[i] || nl.entries[k - 1].j <= e.j);
      const std::uint32_t row_chunk = chunk_of[i], partner_chunk = chunk_of[j];
      if (row_chunk == partner_chunk) continue;
      crossing_of[row_chunk].push_back({static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(i),
                                        partner_chunk,
                                        static_cast<std::uint32_t>(mirrors_of[partner_chunk].size())});
      mirrors_of[partner_chunk].push_back({e, 0});  // ghost: set below, once the reads are sorted
      reads[partner_chunk].push_back(static_cast<std::uint32_t>(i));
      crossing_row_[i] = 1;
    }
  ghost_grains_.clear();
  ghost_offsets_.assign(count + 1, 0);
  for (std::size_t c = 0; c < count; ++c) {
    std::sort(reads[c].begin(), reads[c].end());
    reads[c].erase(std::unique(reads[c].begin(), reads[c].end()), reads[c].end());
    ghost_grains_.insert(ghost_grains_.end(), reads[c].begin(), reads[c].end());
    ghost_offsets_[c + 1] = ghost_grains_.size();
  }
  for (auto& buffer : ghosts_) buffer.resize(ghost_grains_.size());
  ghost_shapes_.resize(ghost_grains_.size());
  for (const auto& crossings : crossing_of)
    for (const MirrorOf& m : crossings) {  // every mirror's row grain is among its chunk's reads
      const auto& read = reads[m.chunk];
      const auto at =
          static_cast<std::size_t>(std::lower_bound(read.begin(), read.end(), m.grain) - read.begin());
      mirrors_of[m.chunk][m.index].ghost = static_cast<std::uint32_t>(ghost_offsets_[m.chunk] + at);
    }
  mirrors_.clear();
  mirror_offsets_.assign(count + 1, 0);
  for (std::size_t c = 0; c < count; ++c) {
    mirrors_.insert(mirrors_.end(), mirrors_of[c].begin(), mirrors_of[c].end());
    mirror_offsets_[c + 1] = mirrors_.size();
  }
  mirror_results_.resize(mirrors_.size());
  mirrors_done_ = std::make_unique<ChunkFlag[]>(count);
  crossing_.clear();
  crossing_offsets_.assign(count + 1, 0);
  for (std::size_t c = 0; c < count; ++c) {
    for (const MirrorOf& m : crossing_of[c])
      crossing_.push_back({m.entry, m.grain, static_cast<std::uint32_t>(mirror_offsets_[m.chunk] + m.index)});
    crossing_offsets_[c + 1] = crossing_.size();
  }
  // Each ghost is written by its grain's chunk; a chunk's writes, in ghost order, stream through each
  // reader's buffer in turn.
  ghost_writes_.clear();
  ghost_write_offsets_.assign(count + 1, 0);
  for (std::size_t c = 0; c < count; ++c) {
    for (std::size_t s = 0; s < ghost_grains_.size(); ++s)
      if (chunk_of[ghost_grains_[s]] == c) ghost_writes_.push_back(static_cast<std::uint32_t>(s));
    ghost_write_offsets_[c + 1] = ghost_writes_.size();
  }
  fill_ghosts();
}

void DemSystem::fill_ghosts() {
  const auto& p = particles_;
  for (std::size_t s = 0; s < ghost_grains_.size(); ++s) {
    const std::uint32_t g = ghost_grains_[s];
    for (auto& buffer : ghosts_) buffer[s] = {p.position[g], p.velocity[g], p.angular_velocity[g]};
    ghost_shapes_[s] = {p.radius[g], p.mass[g]};
  }
}

bool DemSystem::match_chunks_to_team() {
#pragma omp single
  if (chunk_count() != omp_get_num_threads())
    keep_team_failure([this] {
      copy_mirror_state_to_entries();
      compute_borders(omp_get_num_threads());
    });
  return !team_failure_;  // after the single's barrier: the same answer on every thread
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
  if (largest_move * 200 < n) return;  // within 0.5 %: not worth new border lists
  copy_mirror_state_to_entries();
  chunk_bounds_ = bounds;
  compute_borders(static_cast<int>(count));
}

void DemSystem::flush_batch(ContactBatch& batch, const StepContext& step, std::size_t end) {
  evaluate_batch(grain_law_, step.history_dt, batch);
  auto& p = particles_;
  auto& nl = neighbours_;
  Vec3* const force = p.force.data();
  Vec3* const torque = p.torque.data();
  // Consecutive contacts mostly share grain i: keep its sums in registers while they do. The sums continue
  // from the grain's stored value (its partners' sum, then its own contacts so far), so a row split across
  // batches adds in the same order as one that is not.
  Vec3 force_sum = Vec3::Zero(), torque_sum = Vec3::Zero();
  std::uint32_t current = batch.size ? batch.grain[0] : 0;
  if (batch.size) {
    force_sum = force[current];
    torque_sum = torque[current];
  }
  for (std::size_t c = 0; c < batch.size; ++c) {
    const std::uint32_t k = batch.entry[c];
    const std::uint32_t i = batch.grain[c];
    if (i != current) {
      force[current] = force_sum;
      torque[current] = torque_sum;
      current = i;
      force_sum = force[current];
      torque_sum = torque[current];
    }
    const Vec3 f(batch.force_x[c], batch.force_y[c], batch.force_z[c]);
    force_sum += f;
    torque_sum += Vec3(batch.torque_i_x[c], batch.torque_i_y[c], batch.torque_i_z[c]);
    const Vec3 torque_j(batch.torque_j_x[c], batch.torque_j_y[c], batch.torque_j_z[c]);
    NeighbourEntry& e = nl.entries[k];
    const auto j = static_cast<std::size_t>(e.j);
    // A partner in this chunk (j > i, so before `end`) takes the reaction at once (its row comes later, so
    // its sum starts with its partners); one in another chunk takes it from that chunk's mirror of this
    // entry.
    if (j < end) {
      force[j] += -f;
      torque[j] += torque_j;
    }
    if (step.record_contacts) nl.contact_force[k] = f;
    store_contact(e, Vec3(batch.spring_x[c], batch.spring_y[c], batch.spring_z[c]), batch.sliding[c]);
  }
  if (batch.size) {
    force[current] = force_sum;
    torque[current] = torque_sum;
  }
  batch.size = 0;
}

void DemSystem::flush_mirrors(ContactBatch& batch, const StepContext& step) {
  evaluate_batch(grain_law_, step.history_dt, batch);
  Vec3* const force = particles_.force.data();
  Vec3* const torque = particles_.torque.data();
  for (std::size_t c = 0; c < batch.size; ++c) {
    const std::uint32_t j = batch.grain[c];
    force[j] += -Vec3(batch.force_x[c], batch.force_y[c], batch.force_z[c]);
    torque[j] += Vec3(batch.torque_j_x[c], batch.torque_j_y[c], batch.torque_j_z[c]);
    const Vec3 spring(batch.spring_x[c], batch.spring_y[c], batch.spring_z[c]);
    store_contact(mirrors_[batch.entry[c]].contact, spring, batch.sliding[c]);
    // the row's side of the contact, for the row's own thread (take_mirror_results)
    const MirrorResult result{Vec3(batch.force_x[c], batch.force_y[c], batch.force_z[c]),
                              Vec3(batch.torque_i_x[c], batch.torque_i_y[c], batch.torque_i_z[c])};
    stream_record(&mirror_results_[batch.entry[c]], &result);
  }
  batch.size = 0;
}

namespace {

// Stages one touching contact (grain i's row entry `entry`, partner j) into the next column of the batch.
[[gnu::always_inline]] inline void stage(ContactBatch& batch, std::uint32_t entry, std::uint32_t grain,
                                         const Vec3& branch, double distance_sq, double ri, double rj,
                                         double mi, double mj, const Vec3& relative, const Vec3& spins,
                                         const Vec3& spring) {
  const std::size_t c = batch.size++;
  batch.entry[c] = entry;
  batch.grain[c] = grain;
  batch.branch_x[c] = branch.x();
  batch.branch_y[c] = branch.y();
  batch.branch_z[c] = branch.z();
  batch.distance_sq[c] = distance_sq;
  batch.radius_i[c] = ri;
  batch.radius_j[c] = rj;
  batch.mass_i[c] = mi;
  batch.mass_j[c] = mj;
  batch.velocity_x[c] = relative.x();
  batch.velocity_y[c] = relative.y();
  batch.velocity_z[c] = relative.z();
  batch.spin_x[c] = spins.x();
  batch.spin_y[c] = spins.y();
  batch.spin_z[c] = spins.z();
  batch.spring_x[c] = spring.x();
  batch.spring_y[c] = spring.y();
  batch.spring_z[c] = spring.z();
}

}  // namespace

void DemSystem::sweep_mirrors(std::size_t chunk, const StepContext& step) {
  const auto& p = particles_;
  const Vec3* const position = p.position.data();
  const Vec3* const velocity = p.velocity.data();
  const Vec3* const spin = p.angular_velocity.data();
  const double* const radius = p.radius.data();
  const double* const mass = p.mass.data();
  const GhostGrain* const ghosts = ghosts_[step.sequence & 1].data();
  ContactBatch batch;
  for (std::size_t q = mirror_offsets_[chunk]; q < mirror_offsets_[chunk + 1]; ++q) {
    const GhostGrain& gi = ghosts[mirrors_[q].ghost];  // grain i, from its copy
    const GhostShape& si = ghost_shapes_[mirrors_[q].ghost];
    NeighbourEntry& e = mirrors_[q].contact;
    const std::int32_t j = e.j;
    // the same expressions as the row's own evaluation in sweep_chunk, so the force has the same bits
    const Vec3 xi = gi.position;
    const Vec3 branch = xi - position[j] - neighbours_.shift(e.shift_code);
    const double ri = si.radius, rj = radius[j];
    const double reach = ri + rj;
    const double distance_sq = branch.squaredNorm();
    if (distance_sq >= reach * reach) {
      if (e.touching) forget_contact(e);
      const MirrorResult apart{Vec3::Zero(), Vec3::Zero()};
      stream_record(&mirror_results_[q], &apart);
      continue;
    }
    const Vec3 vi = gi.velocity;
    const Vec3 wi = gi.spin;
    stage(batch, static_cast<std::uint32_t>(q), static_cast<std::uint32_t>(j), branch, distance_sq, ri, rj,
          si.mass, mass[j], vi - velocity[j], ri * wi + rj * spin[j], e.history.elastic_force);
    if (batch.full()) flush_mirrors(batch, step);
  }
  flush_mirrors(batch, step);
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

// The ghosts arrive from memory (they are written around the caches: see write_ghosts). Asking for all of a
// chunk's at once, before its mirrors, overlaps those misses: 4-5 % of the step at N = 4000 on 2 threads
// with the 36 KB fetched into L1, 2-3 % into L2 only (this project's VM: L1d 48 KB, L2 1 MB; alternating
// runs). A chunk's ghosts grow with the border's area; beyond what L2 holds they would only evict what the
// sweep needs, and at such sizes the border is a small part of the step.
void DemSystem::prefetch_ghosts(std::size_t chunk, const StepContext& step) const {
  constexpr std::size_t into_l1_below = 40 * 1024, into_l2_below = 512 * 1024;
  const GhostGrain* const ghosts = ghosts_[step.sequence & 1].data();
  const char* from = reinterpret_cast<const char*>(ghosts + ghost_offsets_[chunk]);
  const char* const to = reinterpret_cast<const char*>(ghosts + ghost_offsets_[chunk + 1]);
  const auto bytes = static_cast<std::size_t>(to - from);
  if (bytes < into_l1_below)
    for (; from < to; from += 64) __builtin_prefetch(from, 0, 3);
  else if (bytes < into_l2_below)
    for (; from < to; from += 64) __builtin_prefetch(from, 0, 2);
}

template <bool prefetch>
double DemSystem::sweep_chunk(std::size_t chunk, const StepContext& step, double& max_displacement_sq) {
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
  const std::uint8_t* const crossing_row = crossing_row_.data();

  // First the mirrors: the other chunks' contacts with this chunk's grains, which come first in their sums.
  prefetch_ghosts(chunk, step);
  sweep_mirrors(chunk, step);
  finish_streamed_writes();
  mirrors_done_[chunk].sequence.store(step.sequence, std::memory_order_release);

  ContactBatch batch;
  const std::size_t entry_count = nl.entries.size();

  // One row. A crossing row names grains of later chunks in its last entries (rows are in ascending partner
  // order); those contacts are evaluated by the partners' mirrors, and taken from them after the sweep.
  auto sweep_row = [&]<bool crossing>(std::size_t i) __attribute__((always_inline)) {
    const Vec3 xi = position[i];
    const Vec3 vi = velocity[i];
    const Vec3 wi = spin[i];
    const double ri = radius[i];
    const double mi = mass[i];
    for (std::size_t k = offsets[i]; k < offsets[i + 1]; ++k) {
      if constexpr (prefetch) {
        // not a later chunk's grain: reading its arrays is what the ghosts are there to avoid
        if (k + prefetch_distance < entry_count) {
          const std::int32_t ahead = entries[k + prefetch_distance].j;
          if (static_cast<std::size_t>(ahead) < end) prefetch_partner(ahead);
        }
      }
      NeighbourEntry& e = entries[k];
      const std::int32_t j = e.j;
      if constexpr (crossing) {
        if (static_cast<std::size_t>(j) >= end) break;
      }
      const Vec3 branch = xi - position[j] - nl.shift(e.shift_code);
      const double rj = radius[j];
      const double reach = ri + rj;
      const double distance_sq = branch.squaredNorm();
      if (distance_sq >= reach * reach) {
        if (e.touching) {  // the contact just opened
          forget_contact(e);
          nl.contact_force[k].setZero();
        }
        continue;
      }
      stage(batch, static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(i), branch, distance_sq, ri, rj,
            mi, mass[j], vi - velocity[j], ri * wi + rj * spin[j], e.history.elastic_force);
      if (batch.full()) flush_batch(batch, step, end);
    }
  };
  if (crossing_offsets_[chunk] == crossing_offsets_[chunk + 1]) {  // the last chunk, or the only one
    for (std::size_t i = begin; i < end; ++i) sweep_row.template operator()<false>(i);
  } else {
    for (std::size_t i = begin; i < end; ++i) {
      if (crossing_row[i])
        sweep_row.template operator()<true>(i);
      else
        sweep_row.template operator()<false>(i);
    }
  }
  flush_batch(batch, step, end);
  const double waited = take_mirror_results(chunk, step);
  finish_grains(begin, end, step, max_displacement_sq);
  write_ghosts(chunk, step);
  return waited;
}

double DemSystem::take_mirror_results(std::size_t chunk, const StepContext& step) {
  const std::size_t first = crossing_offsets_[chunk], last = crossing_offsets_[chunk + 1];
  if (first == last) return 0.0;
  const auto count = static_cast<std::size_t>(chunk_count());
  double waited = 0.0;
  for (std::size_t later = chunk + 1; later < count; ++later)
    waited += wait_for_mirrors(later, step.sequence);
  Vec3* const force = particles_.force.data();
  Vec3* const torque = particles_.torque.data();
  Vec3* const contact_force = neighbours_.contact_force.data();
  // Each row's crossing entries are its last, so their contributions come last in its grain's sum, in entry
  // order, as on one thread. A contact that does not touch adds zeros, which leave the sum's bits as they
  // are: it started the step at +0 and so cannot be -0.
  for (std::size_t q = first; q < last; ++q) {
    const Crossing& c = crossing_[q];
    const MirrorResult& r = mirror_results_[c.mirror];
    force[c.grain] += r.force;
    torque[c.grain] += r.torque;
    if (step.record_contacts) contact_force[c.entry] = r.force;
  }
  return waited;
}

void DemSystem::copy_mirror_state_to_entries() {
  auto& nl = neighbours_;
  for (const Crossing& c : crossing_) {
    const NeighbourEntry& m = mirrors_[c.mirror].contact;
    NeighbourEntry& e = nl.entries[c.entry];
    if (!m.touching) nl.contact_force[c.entry].setZero();  // as for a row's own contact that came apart
    e.history = m.history;
    e.touching = m.touching;
    e.sliding = m.sliding;
  }
}

double DemSystem::wait_for_mirrors(std::size_t chunk, std::uint64_t sequence) const {
  const auto& done = mirrors_done_[chunk].sequence;
  if (done.load(std::memory_order_acquire) >= sequence) return 0.0;  // the usual case: done first thing
  const double start = omp_get_wtime();
  for (unsigned spins = 0; done.load(std::memory_order_acquire) < sequence; ++spins) {
    if (spins > 4096) std::this_thread::yield();  // the other thread may have lost its core
#if defined(__x86_64__)
    _mm_pause();
#endif
  }
  return omp_get_wtime() - start;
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
  wc.work[i] += history_dt * f.dot(wall.velocity);  // the set-up evaluation (history_dt 0) does none
  return f;
}

// Finishes grains: takes their force sums, adds walls and drag, and completes the velocity-Verlet step.
// The per-step constants are read once here, not once per grain.
// Inlined: one call per grain cost the sweep 15 %.
[[gnu::always_inline]] inline void DemSystem::finish_grains(std::size_t begin, std::size_t end,
                                                            const StepContext& step,
                                                            double& max_displacement_sq) {
  auto& p = particles_;
  const Vec3* const reference = neighbours_.reference_positions().data();
  Vec3* const force = p.force.data();
  Vec3* const torque = p.torque.data();
  Vec3* const velocity = p.velocity.data();
  Vec3* const spin = p.angular_velocity.data();
  Vec3* const position = p.position.data();
  const double* const radius = p.radius.data();
  const double* const inv_mass = p.inv_mass.data();
  const double* const inv_inertia = p.inv_inertia.data();
  const std::size_t wall_count = walls_.size();
  const GlobalDrag::Coefficients drag = drag_.coefficients();
  const double dt = settings_.time_step;
  const double half = 0.5 * dt;
  double max_sq = max_displacement_sq;
  for (std::size_t i = begin; i < end; ++i) {
    // the partners' contacts in row order, then the grain's own in entry order, summed by the sweep
    Vec3 f = force[i], t = torque[i];
    for (std::size_t w = 0; w < wall_count; ++w)
      f += wall_force(w, step.wall_points[w], i, step.history_dt, t);
    const double r = radius[i];
    f -= drag.translation(r) * velocity[i];
    if (drag.rotational > 0.0) t -= drag.spin(r) * spin[i];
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
  }
  max_displacement_sq = max_sq;
}

void DemSystem::write_ghosts(std::size_t chunk, const StepContext& step) {
  const auto& p = particles_;
  GhostGrain* const next = ghosts_[(step.sequence + 1) & 1].data();
  for (std::size_t w = ghost_write_offsets_[chunk]; w < ghost_write_offsets_[chunk + 1]; ++w) {
    const std::uint32_t s = ghost_writes_[w];
    const std::uint32_t g = ghost_grains_[s];
    const GhostGrain copy{p.position[g], p.velocity[g], p.angular_velocity[g]};
    stream_record(next + s, &copy);
  }
  finish_streamed_writes();  // before the step's barrier, after which the readers read them
}

void DemSystem::force_sweep(const StepContext& step, double& max_displacement_sq) {
  const auto chunks = static_cast<std::ptrdiff_t>(chunk_count());
  // One iteration per thread (the team has chunk_count() threads), so chunk c is the c-th contiguous range
  // and all chunks run at once. The loop's end is the step's only barrier.
#pragma omp for schedule(static, 1) reduction(max : max_displacement_sq)
  for (std::ptrdiff_t c = 0; c < chunks; ++c) {
    const double start = omp_get_wtime();
    const double waited = particles_.size() > prefetch_above_grains
                              ? sweep_chunk<true>(static_cast<std::size_t>(c), step, max_displacement_sq)
                              : sweep_chunk<false>(static_cast<std::size_t>(c), step, max_displacement_sq);
    chunk_seconds_[c].seconds += omp_get_wtime() - start - waited;
  }
}

}  // namespace pressrig::dem
