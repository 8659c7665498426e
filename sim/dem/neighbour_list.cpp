#include "sim/dem/neighbour_list.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pressrig::dem {

namespace {

void wrap_into_box(ParticleSystem& p, const Box& box) {
  const Vec3 length = box.length();
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      if (!box.periodic[k]) continue;
      double crossings = std::floor((p.position[i][k] - box.lo[k]) / length[k]);
      // A grain blown a billion box lengths away (or to NaN) between two stability checks is left where it
      // is, for the next check to name: its image count would overflow (undefined behaviour, seen by UBSan
      // in a damping blow-up).
      if (!(std::abs(p.image[i][k] + crossings) < 1e9)) continue;
      if (crossings != 0.0) {
        p.position[i][k] -= crossings * length[k];
        // Floating-point edge: the shift rounded to hi (a grain within half an ulp below lo, shifted up by
        // L): the grain is at the next image's lo, one crossing fewer, or its unwrapped position is off by L
        // and its pairs' images no longer match their history.
        if (p.position[i][k] >= box.hi[k]) {
          p.position[i][k] = box.lo[k];
          crossings += 1.0;
        }
        p.image[i][k] += static_cast<std::int32_t>(crossings);
      }
    }
  }
}

}  // namespace

void NeighbourList::update_shifts(const Box& box) {
  const Vec3 l = box.length();
  for (int sx = -1; sx <= 1; ++sx)
    for (int sy = -1; sy <= 1; ++sy)
      for (int sz = -1; sz <= 1; ++sz)
        shifts_[(sx + 1) * 9 + (sy + 1) * 3 + (sz + 1)] = Vec3(sx * l.x(), sy * l.y(), sz * l.z());
}

bool NeighbourList::needs_rebuild(double max_displacement_sq, const Box& box) const {
  if (reference_.empty()) return true;
  const double box_change = (box.length() - reference_length_).cwiseAbs().maxCoeff();
  const double budget = 0.5 * (skin_ - box_change);
  return budget <= 0.0 || max_displacement_sq > budget * budget;
}

namespace {

template <class T>
void permute(std::vector<T>& v, const std::vector<std::uint32_t>& order) {
  std::vector<T> out(v.size());
  for (std::size_t i = 0; i < order.size(); ++i) out[i] = v[order[i]];
  v.swap(out);
}

void permute_particles(ParticleSystem& p, const std::vector<std::uint32_t>& order) {
  permute(p.position, order);
  permute(p.velocity, order);
  permute(p.angular_velocity, order);
  permute(p.force, order);
  permute(p.torque, order);
  permute(p.radius, order);
  permute(p.mass, order);
  permute(p.inv_mass, order);
  permute(p.inv_inertia, order);
  permute(p.image, order);
  permute(p.id, order);
}

}  // namespace

// A row's entries in ascending partner order (then image), so that the partners in later chunks are always
// the row's last entries, whatever the chunks (forces.cpp relies on it). Before any state is carried over.
void NeighbourList::sort_row_by_partner(std::size_t begin, std::size_t end) {
  const std::size_t length = end - begin;
  if (length < 2) return;
  row_order_.resize(length);
  for (std::size_t q = 0; q < length; ++q) row_order_[q] = static_cast<std::uint32_t>(q);
  std::sort(row_order_.begin(), row_order_.end(), [&](std::uint32_t a, std::uint32_t b) {
    const NeighbourEntry& x = entries[begin + a];
    const NeighbourEntry& y = entries[begin + b];
    return x.j != y.j ? x.j < y.j : x.shift_code < y.shift_code;
  });
  row_entries_.assign(entries.begin() + begin, entries.begin() + end);
  row_images_.assign(pair_image_.begin() + begin, pair_image_.begin() + end);
  for (std::size_t q = 0; q < length; ++q) {
    entries[begin + q] = row_entries_[row_order_[q]];
    pair_image_[begin + q] = row_images_[row_order_[q]];
  }
}

std::vector<std::uint32_t> NeighbourList::rebuild(ParticleSystem& p, const Box& box, double skin, bool sort) {
  wrap_into_box(p, box);
  update_shifts(box);
  skin_ = skin;
  const std::size_t n = p.size();
  const Vec3 length = box.length();
  const double r_max = n ? *std::max_element(p.radius.begin(), p.radius.end()) : 0.0;
  const double cell_size = 2.0 * r_max + skin;

  // The grid spans the box on periodic axes and the grains' extent on bounded ones (a few grains in a large
  // open box must not allocate a huge grid); the cell count is capped near the grain count.
  Vec3 grid_lo = box.lo;
  Vec3 grid_length = length;
  for (int k = 0; k < 3; ++k) {
    if (box.periodic[k] || n == 0) continue;
    double lo_k = p.position[0][k], hi_k = lo_k;
    for (std::size_t i = 1; i < n; ++i) {
      lo_k = std::min(lo_k, p.position[i][k]);
      hi_k = std::max(hi_k, p.position[i][k]);
    }
    grid_lo[k] = lo_k;
    grid_length[k] = std::max(hi_k - lo_k, cell_size);
  }
  std::array<int, 3> cells{};
  for (int k = 0; k < 3; ++k)
    // clamped before the cast: a box or a spread of grains 1e300 long must not overflow the int (the cap
    // below then shrinks the grid to the grain count)
    cells[k] = static_cast<int>(std::clamp(std::floor(grid_length[k] / cell_size), 1.0, 1048576.0));
  const double cap = 8.0 * static_cast<double>(n) + 64.0;
  const double total = static_cast<double>(cells[0]) * cells[1] * cells[2];
  if (total > cap) {
    const double shrink = std::cbrt(cap / total);
    for (int k = 0; k < 3; ++k) {
      const int reduced = std::max(1, static_cast<int>(std::floor(cells[k] * shrink)));
      // a periodic axis keeps whole cells of at least the cutoff, and so may only lose cells
      cells[k] = reduced;
    }
  }
  const std::size_t cell_count = static_cast<std::size_t>(cells[0]) * cells[1] * cells[2];

  auto cell_coord = [&](const Vec3& x, int k) {
    // Clamped before the cast (a blown-up grain's coordinate overflows an int, a NaN compares false): grains
    // outside a bounded axis, or not in the box at all, go to its edge cells.
    const double c = std::floor((x[k] - grid_lo[k]) / grid_length[k] * cells[k]);
    if (!(c > 0.0)) return 0;
    return c >= cells[k] - 1 ? cells[k] - 1 : static_cast<int>(c);
  };
  particle_cell_.resize(n);
  cell_start_.assign(cell_count + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& x = p.position[i];
    const int c = (cell_coord(x, 0) * cells[1] + cell_coord(x, 1)) * cells[2] + cell_coord(x, 2);
    particle_cell_[i] = c;
    ++cell_start_[c + 1];
  }
  for (std::size_t c = 0; c < cell_count; ++c) cell_start_[c + 1] += cell_start_[c];
  cell_particles_.resize(n);
  {
    std::vector<std::int32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
      cell_particles_[fill[particle_cell_[i]]++] = static_cast<std::int32_t>(i);
  }
  std::vector<std::uint32_t> order;   // new index -> old index
  std::vector<std::uint32_t> new_of;  // old index -> new index
  if (sort) {
    order.assign(cell_particles_.begin(), cell_particles_.end());
    new_of.resize(n);
    for (std::size_t i = 0; i < n; ++i) new_of[order[i]] = static_cast<std::uint32_t>(i);
    permute_particles(p, order);
    std::vector<std::int32_t> cells_sorted(n);
    for (std::size_t i = 0; i < n; ++i) cells_sorted[i] = particle_cell_[order[i]];
    particle_cell_.swap(cells_sorted);
    for (std::size_t i = 0; i < n; ++i) cell_particles_[i] = static_cast<std::int32_t>(i);
  }

  // Keep the old list to carry contact state over.
  std::vector<std::size_t> old_offsets;
  std::vector<NeighbourEntry> old_entries;
  std::vector<PairImage> old_images;
  old_offsets.swap(offsets);
  old_entries.swap(entries);
  old_images.swap(pair_image_);
  const bool carry_over = old_offsets.size() == n + 1;

  offsets.assign(n + 1, 0);
  entries.reserve(old_entries.size() + n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& xi = p.position[i];
    const int ci[3] = {particle_cell_[i] / (cells[1] * cells[2]), (particle_cell_[i] / cells[2]) % cells[1],
                       particle_cell_[i] % cells[2]};
    for (int ox = -1; ox <= 1; ++ox)
      for (int oy = -1; oy <= 1; ++oy)
        for (int oz = -1; oz <= 1; ++oz) {
          const int o[3] = {ox, oy, oz};
          int c[3], s[3];
          bool inside = true;
          for (int k = 0; k < 3; ++k) {
            c[k] = ci[k] + o[k];
            s[k] = 0;
            if (c[k] < 0 || c[k] >= cells[k]) {
              if (!box.periodic[k]) {
                inside = false;
                break;
              }
              s[k] = c[k] < 0 ? -1 : 1;
              c[k] -= s[k] * cells[k];
            }
          }
          if (!inside) continue;
          const int cell = (c[0] * cells[1] + c[1]) * cells[2] + c[2];
          const std::uint8_t code = static_cast<std::uint8_t>((s[0] + 1) * 9 + (s[1] + 1) * 3 + (s[2] + 1));
          const Vec3& shift = shifts_[code];
          for (int q = cell_start_[cell]; q < cell_start_[cell + 1]; ++q) {
            const std::int32_t j = cell_particles_[q];
            if (static_cast<std::size_t>(j) <= i) continue;
            const double cutoff = p.radius[i] + p.radius[j] + skin;
            if ((xi - p.position[j] - shift).squaredNorm() < cutoff * cutoff) {
              entries.push_back({TangentialHistory{}, j, code, 0, 0});
              pair_image_.push_back({static_cast<std::int16_t>(s[0] + p.image[i][0] - p.image[j][0]),
                                     static_cast<std::int16_t>(s[1] + p.image[i][1] - p.image[j][1]),
                                     static_cast<std::int16_t>(s[2] + p.image[i][2] - p.image[j][2])});
            }
          }
        }
    sort_row_by_partner(offsets[i], entries.size());
    offsets[i + 1] = entries.size();
  }

  const std::size_t m = entries.size();
  if (carry_over) {
    // Find each new pair in the old list: under the old numbering it sits in the row of its smaller index;
    // when the reordering swapped the pair's orientation, its image offset and spring force change sign.
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t k = offsets[i]; k < offsets[i + 1]; ++k) {
        const auto j = static_cast<std::size_t>(entries[k].j);
        std::size_t old_i = sort ? order[i] : i;
        std::size_t old_j = sort ? order[j] : j;
        PairImage image = pair_image_[k];
        double sign = 1.0;
        if (old_j < old_i) {
          std::swap(old_i, old_j);
          image = {static_cast<std::int16_t>(-image[0]), static_cast<std::int16_t>(-image[1]),
                   static_cast<std::int16_t>(-image[2])};
          sign = -1.0;
        }
        for (std::size_t q = old_offsets[old_i]; q < old_offsets[old_i + 1]; ++q)
          if (static_cast<std::size_t>(old_entries[q].j) == old_j && old_images[q] == image) {
            entries[k].history.elastic_force = sign * old_entries[q].history.elastic_force;
            entries[k].touching = old_entries[q].touching;
            entries[k].sliding = old_entries[q].sliding;
            break;
          }
      }
  }
  // Rewritten by the force evaluation that always follows a rebuild.
  contact_force.assign(m, Vec3::Zero());

  reference_ = p.position;
  reference_length_ = length;
  ++rebuilds_;
  return order;
}

NeighbourList::State NeighbourList::state() const {
  return {skin_, reference_length_, offsets, entries, contact_force, pair_image_, reference_};
}

void NeighbourList::restore(State state, const Box& box) {
  skin_ = state.skin;
  reference_length_ = state.reference_length;
  offsets = std::move(state.offsets);
  entries = std::move(state.entries);
  contact_force = std::move(state.contact_force);
  pair_image_ = std::move(state.pair_images);
  reference_ = std::move(state.reference_positions);
  update_shifts(box);
}

void NeighbourList::check(const State& state, const ParticleSystem& grains, const Box& box) {
  auto fail = [](const std::string& what) { throw std::invalid_argument("neighbour list: " + what); };
  const std::size_t n = grains.size();
  if (!(state.skin > 0.0) || !std::isfinite(state.skin)) fail("its skin is not a positive length");
  if (!state.reference_length.allFinite() || !(state.reference_length.minCoeff() > 0.0))
    fail("its box lengths at the last rebuild are not positive lengths");
  if (state.offsets.size() != n + 1)
    fail(std::to_string(state.offsets.size()) + " row offsets for " + std::to_string(n) +
         " grains (one more than the grains are needed)");
  const std::size_t m = state.entries.size();
  if (state.offsets.front() != 0 || state.offsets.back() != m)
    fail("its rows do not cover its " + std::to_string(m) + " entries");
  // before any row is read: a row may not end before it starts, nor beyond the entries
  for (std::size_t i = 0; i < n; ++i)
    if (state.offsets[i + 1] < state.offsets[i] || state.offsets[i + 1] > m)
      fail("row " + std::to_string(i) + " runs from entry " + std::to_string(state.offsets[i]) + " to " +
           std::to_string(state.offsets[i + 1]) + ", not within its " + std::to_string(m) +
           " entries in order");
  if (state.contact_force.size() != m || state.pair_images.size() != m)
    fail("its entries' forces or pair images are not one per entry");
  if (state.reference_positions.size() != n) fail("its reference positions are not one per grain");
  for (std::size_t i = 0; i < n; ++i)
    if (!state.reference_positions[i].allFinite())
      fail("grain " + std::to_string(grains.id[i]) + "'s position at the last rebuild is not finite");
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = state.offsets[i]; k < state.offsets[i + 1]; ++k) {
      const NeighbourEntry& e = state.entries[k];
      const std::string where = "entry " + std::to_string(k) + " (row " + std::to_string(i) + ")";
      if (e.j < 0 || static_cast<std::size_t>(e.j) <= i || static_cast<std::size_t>(e.j) >= n)
        fail(where + " names grain " + std::to_string(e.j) + ", not one after its row's");
      if (e.shift_code >= 27) fail(where + " has image code " + std::to_string(e.shift_code) + " (0 to 26)");
      // rows are in ascending (partner, image) order, each pair and image once: a second copy would count
      // twice
      if (k > state.offsets[i]) {
        const NeighbourEntry& before = state.entries[k - 1];
        if (before.j > e.j || (before.j == e.j && before.shift_code >= e.shift_code))
          fail(where + " is not in ascending partner order, or repeats its pair and image");
      }
      const int shift[3] = {e.shift_code / 9 - 1, e.shift_code / 3 % 3 - 1, e.shift_code % 3 - 1};
      const auto j = static_cast<std::size_t>(e.j);
      for (std::size_t a = 0; a < 3; ++a) {
        if (shift[a] != 0 && !box.periodic[a])
          fail(where + " reaches an image across bounded axis " + axis_name(a));
        if (state.pair_images[k][a] != shift[a] + grains.image[i][a] - grains.image[j][a])
          fail(where + "'s pair image is not its image shift plus its grains' image counts");
      }
      if (e.touching > 1 || e.sliding > 1 || (e.sliding && !e.touching))
        fail(where + " has contact flags other than 0 and 1, or slides without touching");
      if (!e.history.elastic_force.allFinite() || !state.contact_force[k].allFinite())
        fail(where + " has a force that is not finite");
    }
  }
}

}  // namespace pressrig::dem
