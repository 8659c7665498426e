// The parts a contact law is composed of: Hertz normal elasticity, Mindlin tangential elasticity with a
// Coulomb cap, and two viscous damping forms. Value types built at configuration time (see
// contact_model.hpp); their methods are const, inline, allocation- and exception-free, so the OpenMP force
// loop calls them from every thread concurrently.
#pragma once

#include <cmath>
#include <cstdint>

#include "sim/dem/contact_geometry.hpp"

namespace pressrig::dem {

// F_n = 4/3 E* sqrt(R*) d^(3/2) = k a d, with k = 4/3 E*.
struct HertzNormal {
  double stiffness = 0.0;  // 4/3 E* [Pa]

  double force(const ContactGeometry& g) const { return force(g.contact_radius, g.overlap); }
  double force(double contact_radius, double overlap) const { return stiffness * contact_radius * overlap; }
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

  DampingCoefficients coefficients(const ContactGeometry& g) const { return coefficients(g.overlap); }
  DampingCoefficients coefficients(double overlap) const {
    const double s = 0.35355339059327373 * std::sqrt(overlap);  // 2^(-3/2) sqrt(d)
    return {gamma_n * s, gamma_t * s};
  }
  bool active() const { return gamma_n != 0.0 || gamma_t != 0.0; }
};

// LAMMPS GRANULAR's "damping viscoelastic": f_n = -eta_n0 m* a v_n, tangential = x_gt times the normal one.
struct MassScaledDamping {
  double eta_n0 = 0.0;            // [1/(m s)]
  double tangential_ratio = 1.0;  // LAMMPS x_gt

  DampingCoefficients coefficients(const ContactGeometry& g) const {
    return coefficients(g.effective_mass, g.contact_radius);
  }
  DampingCoefficients coefficients(double effective_mass, double contact_radius) const {
    const double c = eta_n0 * effective_mass * contact_radius;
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
//
// The scalar steps (rotation_factor, slip_scale) are shared with the batched force kernel
// (contact_batch.hpp), which applies them to lanes of contacts component by component, so both paths compute
// the same bits.
struct MindlinTangential {
  double stiffness_factor = 0.0;  // 8 G* [Pa]
  double friction = 0.0;          // mu [-]

  // After the off-plane part `off_plane` of a spring force of squared magnitude `before` has been removed
  // (leaving squared magnitude `after`), the factor that restores the magnitude: (1 - x)^(-1/2),
  // x = off^2 / before. Contacts turn little per step, so for x < 1e-8 the series 1 + x/2 is exact to double
  // precision (the next term, 3x^2/8, is below half an ulp).
  // Written without branches (every candidate computed, then selected) so the batched kernel vectorizes: a
  // division under a branch may not be hoisted, the selects may.
  static double rotation_factor(double before, double after, double off_plane) {
    const double x = off_plane * off_plane / before;
    const double root = std::sqrt(before / after);
    const double factor = x < 1e-8 ? 1.0 + 0.5 * x : (after > 0.0 ? root : 0.0);
    return off_plane == 0.0 ? 1.0 : factor;
  }
  // The Coulomb cap on a total tangential force of squared magnitude `total_sq`: whether it slips, and the
  // factor that scales it down to `cap` (1 when it is within the cap and the contact sticks). Without
  // friction the flag says only whether the force's round-off was 0; DemSystem::for_each_contact reports
  // such a contact as sliding (at its cap of 0), which costs the force loop nothing (here, 4 %).
  static bool slips(double total_sq, double cap) { return total_sq > cap * cap; }
  // mu |F_n|, and 0 where F_n is 0 whatever mu: at the end of a damped collision the damping can cancel the
  // elastic force (clamped at 0 then), and mu = infinity would give inf * 0 = NaN, a cap no force exceeds:
  // the contact kept its whole spring with no normal force, where any finite mu, however large, gives none.
  static double coulomb_cap(double friction, double normal_force) {
    const double magnitude = std::abs(normal_force);
    return magnitude > 0.0 ? friction * magnitude : 0.0;
  }
  static double slip_scale(double total_sq, double cap) {
    const double scaled = cap / std::sqrt(total_sq);
    return slips(total_sq, cap) ? scaled : 1.0;
  }

  // Returns the tangential force on grain i; updates `history` and `sliding` in place.
  Vec3 force(const ContactGeometry& g, double damping_coefficient, double normal_force, double dt,
             TangentialHistory& history, std::uint8_t& sliding) const {
    Vec3& spring = history.elastic_force;
    const double off_plane = spring.dot(g.normal);
    const double before = spring.squaredNorm();
    spring -= off_plane * g.normal;
    spring *= rotation_factor(before, spring.squaredNorm(), off_plane);
    spring -= (stiffness_factor * g.contact_radius * dt) * g.tangential_velocity;
    Vec3 total = spring - damping_coefficient * g.tangential_velocity;
    const double cap = coulomb_cap(friction, normal_force);
    const double total_sq = total.squaredNorm();
    sliding = slips(total_sq, cap) ? 1 : 0;
    if (sliding) {
      total *= slip_scale(total_sq, cap);
      spring = total + damping_coefficient * g.tangential_velocity;
    }
    return total;
  }
};

}  // namespace pressrig::dem
