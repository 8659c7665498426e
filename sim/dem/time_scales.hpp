// Characteristic times that choose and judge the time step. Pure functions, any thread.
#pragma once

#include <cstddef>

#include "sim/dem/material.hpp"
#include "sim/dem/particles.hpp"

namespace pressrig::dem {

// Rayleigh-wave transit time over a grain: t_R = pi r sqrt(rho/G) / (0.1631 nu + 0.8766).
double rayleigh_time(const Material& m, double radius);

// The shortest Rayleigh time of `grains` (not empty) and the grain that has it, each grain with its own
// radius and density (mass over volume) and `m`'s moduli: a LAMMPS data file gives every grain its own
// density, which `m.density` does not describe, and dt must be judged against the grains as simulated.
struct GrainTime {
  double time = 0.0;      // [s]
  std::size_t grain = 0;  // its index
  double density = 0.0;   // its own [kg/m^3]
};
GrainTime shortest_rayleigh_time(const Material& m, const ParticleSystem& grains);

// Hertz contact duration of two equal grains of `m` and `radius` meeting at relative normal speed v:
// t_c = 2.87 (m*^2 / (R* E*^2 v))^(1/5).
double hertz_contact_time(const Material& m, double radius, double approach_speed);

}  // namespace pressrig::dem
