// Runs one two-body impact (grain-grain or grain-wall) to separation and reports what Hertz theory predicts.
#pragma once

#include <algorithm>
#include <cmath>
#include <optional>

#include "sim/dem/dem_system.hpp"
#include "tests/dem/dem_test_scenes.hpp"

namespace pressrig::dem::testing {

struct ImpactRecord {
  double max_overlap = 0.0;
  double max_normal_force = 0.0;
  double contact_time = 0.0;
  double worst_hertz_deviation = 0.0;  // max |F_n - 4/3 E* sqrt(R*) d^1.5| / F_max over the contact
  Vec3 velocity_after = Vec3::Zero();  // of grain 0
  Vec3 spin_after = Vec3::Zero();      // of grain 0
  Vec3 partner_velocity_after = Vec3::Zero();
};

// Steps until the contact has opened again (or `max_steps`); samples force and overlap every step.
inline ImpactRecord run_impact(DemSystem& system, double hertz_stiffness_sqrt_r, long max_steps) {
  ImpactRecord rec;
  bool started = false;
  long contact_steps = 0;
  std::vector<std::pair<double, double>> curve;  // (overlap, normal force)
  for (long s = 0; s < max_steps; ++s) {
    system.step();
    bool touching = false;
    system.for_each_contact([&](const ContactView& c) {
      touching = true;
      const double fn = c.force_on_i.dot(c.normal);
      rec.max_overlap = std::max(rec.max_overlap, c.overlap);
      rec.max_normal_force = std::max(rec.max_normal_force, fn);
      curve.emplace_back(c.overlap, fn);
    });
    if (touching) {
      started = true;
      ++contact_steps;
    } else if (started) {
      break;
    }
  }
  for (const auto& [d, f] : curve)
    rec.worst_hertz_deviation =
        std::max(rec.worst_hertz_deviation,
                 std::abs(f - hertz_stiffness_sqrt_r * std::pow(d, 1.5)) / rec.max_normal_force);
  rec.contact_time = static_cast<double>(contact_steps) * system.settings().time_step;
  rec.velocity_after = system.particles().velocity[0];
  rec.spin_after = system.particles().angular_velocity[0];
  if (system.particles().size() > 1) rec.partner_velocity_after = system.particles().velocity[1];
  return rec;
}

// Hertz theory of a normal elastic impact at approach speed v.
struct HertzImpact {
  double e_star, r_eff, m_eff, v;
  double max_overlap() const {
    return std::pow(15.0 * m_eff * v * v / (16.0 * e_star * std::sqrt(r_eff)), 0.4);
  }
  double contact_time() const { return 2.87 * std::pow(m_eff * m_eff / (r_eff * e_star * e_star * v), 0.2); }
  double force(double overlap) const {
    return 4.0 / 3.0 * e_star * std::sqrt(r_eff) * std::pow(overlap, 1.5);
  }
  double max_force() const { return force(max_overlap()); }
};

inline Material material_from_young(double e, double nu, double rho) {
  Material m;
  m.shear_modulus = e / (2.0 * (1.0 + nu));
  m.poisson_ratio = nu;
  m.density = rho;
  return m;
}

inline Material rigid_material() {
  Material m;
  m.shear_modulus = std::numeric_limits<double>::infinity();
  return m;
}

}  // namespace pressrig::dem::testing
