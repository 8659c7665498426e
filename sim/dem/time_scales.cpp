#include "sim/dem/time_scales.hpp"

#include <cmath>
#include <limits>
#include <numbers>

namespace pressrig::dem {

double rayleigh_time(const Material& m, double radius) {
  return std::numbers::pi * radius * std::sqrt(m.density / m.shear_modulus) /
         (0.1631 * m.poisson_ratio + 0.8766);
}

GrainTime shortest_rayleigh_time(const Material& m, const ParticleSystem& grains) {
  GrainTime shortest{std::numeric_limits<double>::infinity(), 0, 0.0};
  Material own = m;
  for (std::size_t i = 0; i < grains.size(); ++i) {
    const double r = grains.radius[i];
    own.density = grains.mass[i] / (4.0 / 3.0 * std::numbers::pi * r * r * r);
    if (const double t = rayleigh_time(own, r); t < shortest.time) shortest = {t, i, own.density};
  }
  return shortest;
}

double hertz_contact_time(const Material& m, double radius, double approach_speed) {
  const double mass = m.density * 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
  const double m_eff = 0.5 * mass, r_eff = 0.5 * radius;
  const double e_star = pair_moduli(m, m).e_star;
  return 2.87 * std::pow(m_eff * m_eff / (r_eff * e_star * e_star * approach_speed), 0.2);
}

}  // namespace pressrig::dem
