#include "sim/dem/measurements.hpp"

namespace pressrig::dem {

KineticEnergy kinetic_energy(const ParticleSystem& p) {
  KineticEnergy e;
  for (std::size_t i = 0; i < p.size(); ++i) {
    e.translational += 0.5 * p.mass[i] * p.velocity[i].squaredNorm();
    e.rotational += 0.5 / p.inv_inertia[i] * p.angular_velocity[i].squaredNorm();
  }
  return e;
}

double contact_elastic_energy(const DemSystem& system) {
  double energy = 0.0;
  system.for_each_contact([&](const ContactView& c) {
    const ContactLaw& law = c.j >= 0 ? system.grain_law() : system.wall_law();
    energy += law.normal.energy(c.overlap, c.contact_radius);
    const double kt = law.tangential.stiffness_factor * c.contact_radius;
    if (kt > 0.0) {
      const Vec3 ft = c.force_on_i - c.force_on_i.dot(c.normal) * c.normal;
      energy += 0.5 * ft.squaredNorm() / kt;
    }
  });
  return energy;
}

double wall_work(const DemSystem& system) {
  double work = 0.0;  // in grain order, so the same bits on any number of threads
  for (const WallContacts& wc : system.wall_contacts())
    for (double w : wc.work) work += w;
  return work;
}

Stress stress(const DemSystem& system, double volume) {
  const double v = volume > 0.0 ? volume : system.box().volume();
  Stress s;
  // The grain pairs straight from the list: the virial needs only each branch and its recorded force, and
  // the normal, overlap and contact radius for_each_contact also forms cost four times the sum (100 us
  // against 23 at N = 4000, half a step, paid at every box-control step). The same terms in the same order as
  // for_each_contact, so the same bits.
  const ParticleSystem& p = system.particles();
  const NeighbourList& list = system.neighbours();
  double sum[3][3] = {};  // plain doubles: a Matrix3d += outer product cost twice the whole loop
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t k = list.offsets[i]; k < list.offsets[i + 1]; ++k) {
      const NeighbourEntry& entry = list.entries[k];
      if (!entry.touching) continue;
      const Vec3 branch =
          p.position[i] - p.position[static_cast<std::size_t>(entry.j)] - list.shift(entry.shift_code);
      const Vec3& force = list.contact_force[k];
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) sum[a][b] += branch[a] * force[b];
    }
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) s.contact(a, b) = sum[a][b];
  system.for_each_wall_contact(
      [&](const ContactView& c) { s.contact += c.branch * c.force_on_i.transpose(); });
  double kinetic[3][3] = {};
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 momentum = p.mass[i] * p.velocity[i];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) kinetic[a][b] += momentum[a] * p.velocity[i][b];
  }
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) s.kinetic(a, b) = kinetic[a][b];
  s.contact /= v;
  s.kinetic /= v;
  return s;
}

ContactStatistics contact_statistics(const DemSystem& system, int min_contacts) {
  ContactStatistics st;
  const std::size_t n = system.particles().size();
  struct Pair {
    std::size_t i;
    std::int64_t j;
  };
  std::vector<Pair> pairs;
  std::vector<int> degree(n, 0);
  system.for_each_contact([&](const ContactView& c) {
    if (c.sliding) ++st.sliding_contacts;
    ++degree[c.i];
    if (c.j >= 0) {
      ++st.grain_contacts;
      ++degree[static_cast<std::size_t>(c.j)];
    } else {
      ++st.wall_contacts;
    }
    pairs.push_back({c.i, c.j});
  });
  const std::size_t all = st.grain_contacts + st.wall_contacts;
  st.sliding_fraction = all ? static_cast<double>(st.sliding_contacts) / static_cast<double>(all) : 0.0;
  st.coordination = n ? 2.0 * static_cast<double>(st.grain_contacts) / static_cast<double>(n) : 0.0;

  std::vector<std::vector<std::size_t>> partners(n);
  for (const Pair& c : pairs)
    if (c.j >= 0) {
      partners[c.i].push_back(static_cast<std::size_t>(c.j));
      partners[static_cast<std::size_t>(c.j)].push_back(c.i);
    }
  std::vector<char> removed(n, 0);
  std::vector<std::size_t> pending;
  for (std::size_t i = 0; i < n; ++i)
    if (degree[i] < min_contacts) {
      removed[i] = 1;
      pending.push_back(i);
    }
  while (!pending.empty()) {
    const std::size_t i = pending.back();
    pending.pop_back();
    for (std::size_t j : partners[i])
      if (!removed[j] && --degree[j] < min_contacts) {
        removed[j] = 1;
        pending.push_back(j);
      }
  }
  std::size_t kept = 0, kept_contacts = 0;
  for (std::size_t i = 0; i < n; ++i) kept += removed[i] ? 0 : 1;
  for (const Pair& c : pairs)
    if (c.j >= 0 && !removed[c.i] && !removed[static_cast<std::size_t>(c.j)]) ++kept_contacts;
  st.rattlers = n - kept;
  st.coordination_without_rattlers =
      kept ? 2.0 * static_cast<double>(kept_contacts) / static_cast<double>(kept) : 0.0;
  return st;
}

std::vector<SlidingState> sliding_states(const DemSystem& system) {
  std::vector<SlidingState> out;
  const auto& ids = system.particles().id;
  system.for_each_contact([&](const ContactView& c) {
    out.push_back({ids[c.i], c.j >= 0 ? ids[static_cast<std::size_t>(c.j)] : c.j,
                   static_cast<std::int8_t>(c.sliding ? 1 : -1)});
  });
  return out;
}

}  // namespace pressrig::dem
