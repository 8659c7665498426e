// A complete contact law composed of its parts, and the global (Stokes) drag. Built once at configuration
// time from physical parameters by make_contact_law (which validates and throws std::invalid_argument with
// context); afterwards immutable and shared read-only by all force-loop threads.
#pragma once

#include <limits>
#include <numbers>
#include <string>

#include "sim/dem/contact_parts.hpp"
#include "sim/dem/material.hpp"

namespace pressrig::dem {

struct ContactLaw {
  HertzNormal normal;
  MindlinTangential tangential;
  BrilliantovDamping contact_damping;     // the paper's form
  MassScaledDamping mass_scaled_damping;  // LAMMPS's viscoelastic form
  bool forbid_attraction = true;          // clamp F_n (elastic + damping) at 0, as LAMMPS limit_damping

  DampingCoefficients damping(const ContactGeometry& g) const {
    DampingCoefficients c = mass_scaled_damping.coefficients(g);
    if (contact_damping.active()) {  // skip its square root when off
      const DampingCoefficients b = contact_damping.coefficients(g);
      c.normal += b.normal;
      c.tangential += b.tangential;
    }
    return c;
  }

  // Normal force (elastic + damping, optionally clamped) and tangential force of one contact.
  struct Result {
    double normal_force;
    Vec3 tangential_force;
  };
  Result evaluate(const ContactGeometry& g, double dt, TangentialHistory& history,
                  std::uint8_t& sliding) const {
    const DampingCoefficients c = damping(g);
    double fn = normal.force(g) - c.normal * g.normal_velocity;
    if (forbid_attraction && fn < 0.0) fn = 0.0;
    return {fn, tangential.force(g, c.tangential, fn, dt, history, sliding)};
  }
};

// Physical parameters of a contact law, as a scene states them.
struct ContactParameters {
  double friction = 0.3;  // mu; 0 and +infinity accepted
  double gamma_n = 0.0;   // paper damping [kg/(s m^(1/2))]
  double gamma_t = 0.0;
  double eta_n0 = 0.0;                // LAMMPS viscoelastic damping [1/(m s)]
  double eta_tangential_ratio = 1.0;  // LAMMPS x_gt
  bool forbid_attraction = true;
};

// Throws std::invalid_argument("ContactLaw (<owner>): ...") on unphysical parameters.
ContactLaw make_contact_law(const Material& a, const Material& b, const ContactParameters& p,
                            const std::string& owner);

// Global drag of a surrounding fluid: F = -c_i v_i, torque = -8 pi eta r_i^3 omega_i.
struct GlobalDrag {
  double viscosity = 0.0;           // eta [Pa s]; Stokes c_i = 6 pi eta r_i
  double fixed_coefficient = -1.0;  // if >= 0, c_i = this for every grain (LAMMPS fix viscous) [kg/s]
  bool rotational = true;           // apply the 8 pi eta r^3 torque (LAMMPS fix viscous does not)

  void validate() const;  // throws std::invalid_argument("GlobalDrag: ...")

  // The coefficients' constant parts, formed once per pass (the force loop's finishing and the damping's
  // rate, damping_rate.hpp, take the same numbers from them).
  struct Coefficients {
    bool fixed;
    double fixed_coefficient;  // [kg/s]
    double stokes;             // 6 pi eta [Pa s]
    double rotational;         // 8 pi eta, 0 without the torque [Pa s]
    double translation(double r) const { return fixed ? fixed_coefficient : stokes * r; }  // [kg/s]
    double spin(double r) const { return rotational * r * r * r; }                         // [kg m^2/s]
  };
  Coefficients coefficients() const {
    return {fixed_coefficient >= 0.0, fixed_coefficient, 6.0 * std::numbers::pi * viscosity,
            rotational && viscosity > 0.0 ? 8.0 * std::numbers::pi * viscosity : 0.0};
  }
};

}  // namespace pressrig::dem
