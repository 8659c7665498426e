// The parts a contact law is composed of: Hertz normal elasticity, Mindlin tangential elasticity with a
// Coulomb cap, and two viscous damping forms. Value types built at configuration time (see contact_model.hpp);
// their methods are const, inline, allocation- and exception-free, so the OpenMP force loop calls them from
// every thread concurrently.
#pragma once

#include <cmath>
#include <cstdint>

#include "sim/dem/contact_geometry.hpp"

namespace pressrig::dem {

// F_n = 4/3 E* sqrt(R*) d^(3/2) = k a d, with k = 4/3 E*.
struct HertzNormal {
  double stiffness = 0.0;  // 4/3 E* [Pa]

  double force(const ContactGeometry& g) const { return stiffness * g.contact_radius * g.overlap; }
  // Elastic energy stored in the contact, 2/5 k a d^2 [J].
  double energy(double overlap, double contact_radius) const {
    return 0.4 * stiffness * contact_radius * overlap * overlap;
  }
};

// Viscous damping coefficients c_n, c_t of one contact: f_n = -c_n v_n and f_t = -c_t v_t.
struct DampingCoefficients {
  double normal = 0.0;
  double tangential = 0.0;
};

// The paper's (Brilliantov et al. 1996) form f_n = -gamma_n xi^(1/2) xi_dot, f_t = -gamma_t xi^(1/2) s_dot.
// The paper writes it in Makse's half-overlap variables: xi = d/2, and s the half relative tangential
// displacement (with them Makse's k_t (R xi)^(1/2) ds equals our 8 G* a ds). In full variables that is
// f = -gamma 2^(-3/2) d^(1/2) v, so c = gamma 2^(-3/2) sqrt(d).
struct BrilliantovDamping {
  double gamma_n = 0.0;  // [kg/(s m^(1/2))]
  double gamma_t = 0.0;

  DampingCoefficients coefficients(const ContactGeometry& g) const {
    const double s = 0.35355339059327373 * std::sqrt(g.overlap);  // 2^(-3/2) sqrt(d)
    return {gamma_n * s, gamma_t * s};
  }
};

// LAMMPS GRANULAR's "damping viscoelastic": f_n = -eta_n0 m* a v_n, tangential = x_gt times the normal one.
struct MassScaledDamping {
  double eta_n0 = 0.0;            // [1/(m s)]
  double tangential_ratio = 1.0;  // LAMMPS x_gt

  DampingCoefficients coefficients(const ContactGeometry& g) const {
    const double c = eta_n0 * g.effective_mass * g.contact_radius;
    return {c, tangential_ratio * c};
  }
};

// Per-contact tangential state, kept across steps, neighbour-list rebuilds and periodic wraps.
struct TangentialHistory {
  Vec3 elastic_force = Vec3::Zero();  // accumulated Mindlin spring force on grain i [N]
};

// Mindlin, incremental: dF_t = -8 G* a ds (ds = v_t dt), the stored force first rotated onto the current
// tangent plane with its magnitude kept; then Coulomb: |F_t| <= mu |F_n|. When the cap is active the stored
// spring force is reset so that spring + damping equals the capped force, and the contact is flagged sliding.
// mu = 0 gives frictionless contacts, mu = +infinity contacts that never slip.
struct MindlinTangential {
  double stiffness_factor = 0.0;  // 8 G* [Pa]
  double friction = 0.0;          // mu [-]

  // Returns the tangential force on grain i; updates `history` and `sliding` in place.
  Vec3 force(const ContactGeometry& g, double damping_coefficient, double normal_force, double dt,
             TangentialHistory& history, std::uint8_t& sliding) const {
    Vec3& spring = history.elastic_force;
    const double off_plane = spring.dot(g.normal);
    if (off_plane != 0.0) {
      // Project onto the tangent plane and restore the magnitude: factor (1 - x)^(-1/2), x = off^2 / |F|^2.
      // Contacts turn little per step, so for x < 1e-8 the series 1 + x/2 is exact to double precision
      // (the next term, 3x^2/8, is below half an ulp) and saves the square root.
      const double before = spring.squaredNorm();
      const double x = off_plane * off_plane / before;
      spring -= off_plane * g.normal;
      if (x < 1e-8) {
        spring *= 1.0 + 0.5 * x;
      } else {
        const double after = spring.squaredNorm();
        spring *= after > 0.0 ? std::sqrt(before / after) : 0.0;
      }
    }
    spring -= (stiffness_factor * g.contact_radius * dt) * g.tangential_velocity;
    Vec3 total = spring - damping_coefficient * g.tangential_velocity;
    const double cap = friction * std::abs(normal_force);
    const double total_sq = total.squaredNorm();
    sliding = 0;
    if (total_sq > cap * cap) {
      const double scale = cap / std::sqrt(total_sq);
      total *= scale;
      spring = total + damping_coefficient * g.tangential_velocity;
      sliding = 1;
    }
    return total;
  }
};

}  // namespace pressrig::dem
