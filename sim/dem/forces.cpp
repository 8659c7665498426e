// The force loop: pass 1 walks the half list by rows (grain i), evaluates each contact once, adds the result
// to i and parks the reaction on the entry; pass 2 gathers, for every grain, the reactions of the entries where
// it is the partner, adds wall contacts and drag, and finishes the velocity-Verlet step. Both passes are
// OpenMP worksharing loops run inside the parallel region opened by compute_forces (orphaned directives).
#include <algorithm>
#include <cmath>
#include <numbers>

#include "sim/dem/dem_system.hpp"

namespace pressrig::dem {

void DemSystem::pair_pass(double history_dt) {
  auto& p = particles_;
  auto& nl = neighbours_;
  const ContactLaw& law = grain_law_;
  const Vec3* const position = p.position.data();
  const Vec3* const velocity = p.velocity.data();
  const Vec3* const spin = p.angular_velocity.data();
  const double* const radius = p.radius.data();
  NeighbourEntry* const entries = nl.entries.data();
  const PairConstants* const constants = nl.constants.data();
  const std::uint32_t* const slot = nl.reaction_slot.data();
  Reaction* const reactions = nl.reactions.data();
  const std::size_t* const offsets = nl.offsets.data();
  const auto n = static_cast<std::ptrdiff_t>(p.size());
#pragma omp for schedule(static)
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    const Vec3 xi = position[i];
    const Vec3 vi = velocity[i];
    const Vec3 wi = spin[i];
    const double ri = radius[i];
    Vec3 fi = Vec3::Zero();
    Vec3 ti = Vec3::Zero();
    for (std::size_t k = offsets[i]; k < offsets[i + 1]; ++k) {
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
          reactions[slot[k]] = Reaction{};
        }
        continue;
      }
      const double distance = std::sqrt(distance_sq);
      ContactGeometry g;
      g.normal = branch * (1.0 / distance);
      g.overlap = reach - distance;
      g.effective_radius = constants[k].effective_radius;
      g.effective_mass = constants[k].effective_mass;
      g.contact_radius = std::sqrt(g.effective_radius * g.overlap);
      const Vec3 relative = vi - velocity[j];
      g.normal_velocity = relative.dot(g.normal);
      g.tangential_velocity =
          relative - g.normal_velocity * g.normal + g.normal.cross(ri * wi + rj * spin[j]);
      const ContactLaw::Result r = law.evaluate(g, history_dt, e.history, e.sliding);
      const Vec3 f = r.normal_force * g.normal + r.tangential_force;
      const Vec3 moment = g.normal.cross(r.tangential_force);
      fi += f;
      ti -= (ri - 0.5 * g.overlap) * moment;
      e.touching = 1;
      Reaction& reaction = reactions[slot[k]];
      reaction.force = -f;
      reaction.torque = -(rj - 0.5 * g.overlap) * moment;
    }
    p.force[i] = fi;
    p.torque[i] = ti;
  }
}

Vec3 DemSystem::wall_force(std::size_t w, std::size_t i, double history_dt, Vec3& torque) {
  const Wall& wall = walls_[w];
  WallContacts& wc = wall_contacts_[w];
  const auto& p = particles_;
  Vec3 towards_grain;
  const double distance = wall.surface_distance(p.position[i], towards_grain);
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

void DemSystem::gather_pass(double history_dt, bool final_kick, bool drift_next, double& max_displacement_sq) {
  auto& p = particles_;
  const auto& nl = neighbours_;
  const double half = 0.5 * settings_.time_step;
  const double viscosity = drag_.viscosity;
  const bool fixed_drag = drag_.fixed_coefficient >= 0.0;
  const bool rotational_drag = drag_.rotational && viscosity > 0.0;
  const std::size_t wall_count = walls_.size();
  const double dt = settings_.time_step;
  const Vec3* const reference = nl.reference_positions().data();
  const auto n = static_cast<std::ptrdiff_t>(p.size());
#pragma omp for schedule(static) reduction(max : max_displacement_sq)
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    Vec3 f = p.force[i];
    Vec3 t = p.torque[i];
    for (std::size_t q = nl.reverse_offsets[i]; q < nl.reverse_offsets[i + 1]; ++q) {
      f += nl.reactions[q].force;  // zero unless touching
      t += nl.reactions[q].torque;
    }
    for (std::size_t w = 0; w < wall_count; ++w) f += wall_force(w, static_cast<std::size_t>(i), history_dt, t);
    const double r = p.radius[i];
    const double drag = fixed_drag ? drag_.fixed_coefficient : 6.0 * std::numbers::pi * viscosity * r;
    f -= drag * p.velocity[i];
    if (rotational_drag) t -= (8.0 * std::numbers::pi * viscosity * r * r * r) * p.angular_velocity[i];
    p.force[i] = f;
    p.torque[i] = t;
    if (final_kick) {
      p.velocity[i] += (half * p.inv_mass[i]) * f;
      p.angular_velocity[i] += (half * p.inv_inertia[i]) * t;
    }
    if (drift_next) {  // the next step's first half kick and drift, fused here to save a barrier
      p.velocity[i] += (half * p.inv_mass[i]) * f;
      p.angular_velocity[i] += (half * p.inv_inertia[i]) * t;
      p.position[i] += dt * p.velocity[i];
      max_displacement_sq = std::max(max_displacement_sq, (p.position[i] - reference[i]).squaredNorm());
    }
  }
}

}  // namespace pressrig::dem
