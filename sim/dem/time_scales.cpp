#include "sim/dem/time_scales.hpp"

#include <cmath>
#include <numbers>

namespace pressrig::dem {

double rayleigh_time(const Material& m, double radius) {
  return std::numbers::pi * radius * std::sqrt(m.density / m.shear_modulus) /
         (0.1631 * m.poisson_ratio + 0.8766);
}

double hertz_contact_time(const Material& m, double radius, double approach_speed) {
  const double mass = m.density * 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
  const double m_eff = 0.5 * mass, r_eff = 0.5 * radius;
  const double e_star = pair_moduli(m, m).e_star;
  return 2.87 * std::pow(m_eff * m_eff / (r_eff * e_star * e_star * approach_speed), 0.2);
}

}  // namespace pressrig::dem
