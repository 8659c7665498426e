#include "sim/dem/overlaps.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace pressrig::dem {

namespace {

// Cells at least a contact wide (2 r_max), so that touching grains sit in the same or neighbouring cells.
// Periodic axes span the box, bounded ones the grains' extent; no more cells than about one per grain.
class CellGrid {
 public:
  CellGrid(const ParticleSystem& g, const Box& box) : periodic_(box.periodic) {
    const double reach = 2.0 * *std::max_element(g.radius.begin(), g.radius.end());
    for (int k = 0; k < 3; ++k) {
      if (periodic_[k]) {
        lo_[k] = box.lo[k];
        length_[k] = box.length()[k];
      } else {
        const auto [low, high] = std::minmax_element(
            g.position.begin(), g.position.end(), [k](const Vec3& a, const Vec3& b) { return a[k] < b[k]; });
        lo_[k] = (*low)[k];
        length_[k] = std::max((*high)[k] - (*low)[k], reach);
      }
      cells_[k] = static_cast<int>(std::clamp(std::floor(length_[k] / reach), 1.0, 1048576.0));
    }
    const double cap = static_cast<double>(g.size()) + 64.0;
    const double total = static_cast<double>(cells_[0]) * cells_[1] * cells_[2];
    if (total > cap)  // fewer, larger cells: still at least a contact wide
      for (int& c : cells_) c = std::max(1, static_cast<int>(std::floor(c * std::cbrt(cap / total))));
  }

  std::size_t count() const { return static_cast<std::size_t>(cells_[0]) * cells_[1] * cells_[2]; }
  int cells(int k) const { return cells_[k]; }
  bool periodic(int k) const { return periodic_[k]; }
  int coordinate(const Vec3& x, int k) const {
    double u = x[k] - lo_[k];
    if (periodic_[k]) u -= length_[k] * std::floor(u / length_[k]);  // a file's grain may lie outside the box
    return std::clamp(static_cast<int>(std::floor(u / length_[k] * cells_[k])), 0, cells_[k] - 1);
  }
  std::size_t index(const std::array<int, 3>& c) const {
    return (static_cast<std::size_t>(c[0]) * cells_[1] + c[1]) * cells_[2] + c[2];
  }

  // The distinct cells next to coordinate c on axis k (itself included): with one or two cells on a periodic
  // axis, the cells on either side are one and the same, and a pair must not be counted twice.
  int neighbours(int c, int k, std::array<int, 3>& out) const {
    int n = 0;
    for (int o = -1; o <= 1; ++o) {
      int d = c + o;
      if (d < 0 || d >= cells_[k]) {
        if (!periodic_[k]) continue;
        d = (d + cells_[k]) % cells_[k];
      }
      if (std::find(out.begin(), out.begin() + n, d) == out.begin() + n) out[n++] = d;
    }
    return n;
  }

 private:
  std::array<bool, 3> periodic_;
  Vec3 lo_ = Vec3::Zero();
  Vec3 length_ = Vec3::Ones();
  std::array<int, 3> cells_{1, 1, 1};
};

}  // namespace

PairOverlap deepest_overlap(const ParticleSystem& g, const Box& box) {
  PairOverlap deepest;
  const std::size_t n = g.size();
  if (n < 2) return deepest;
  const CellGrid grid(g, box);
  // grains by cell (counting sort)
  std::vector<std::uint32_t> cell_of(n), start(grid.count() + 1, 0), grains(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::array<int, 3> c{grid.coordinate(g.position[i], 0), grid.coordinate(g.position[i], 1),
                               grid.coordinate(g.position[i], 2)};
    cell_of[i] = static_cast<std::uint32_t>(grid.index(c));
    ++start[cell_of[i] + 1];
  }
  for (std::size_t c = 0; c < grid.count(); ++c) start[c + 1] += start[c];
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) grains[fill[cell_of[i]]++] = static_cast<std::uint32_t>(i);
  }
  const Vec3 length = box.length();
  auto visit = [&](std::size_t i, std::size_t j) {
    Vec3 d = g.position[i] - g.position[j];
    for (int k = 0; k < 3; ++k)
      if (grid.periodic(k) && std::abs(d[k]) > 0.5 * length[k])
        d[k] -= length[k] * std::round(d[k] / length[k]);
    const double contact = g.radius[i] + g.radius[j];
    if (!(d.squaredNorm() < contact * contact)) return;  // most candidates: apart
    const double distance = d.norm();
    const double fraction = (contact - distance) / std::min(g.radius[i], g.radius[j]);
    const bool same_centre = distance == 0.0;
    if (deepest.same_centre || !(same_centre || fraction > deepest.fraction)) return;
    deepest = {std::min(i, j), std::max(i, j), fraction, same_centre};
  };
  std::array<std::array<int, 3>, 3> near{};
  std::array<int, 3> near_count{};
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& x = g.position[i];
    for (int k = 0; k < 3; ++k) near_count[k] = grid.neighbours(grid.coordinate(x, k), k, near[k]);
    for (int a = 0; a < near_count[0]; ++a)
      for (int b = 0; b < near_count[1]; ++b)
        for (int c = 0; c < near_count[2]; ++c) {
          const std::size_t cell = grid.index({near[0][a], near[1][b], near[2][c]});
          for (std::uint32_t q = start[cell]; q < start[cell + 1]; ++q)
            if (grains[q] > i) visit(i, grains[q]);  // each pair once, from its lower index
        }
  }
  return deepest;
}

}  // namespace pressrig::dem
