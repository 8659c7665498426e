// Characteristic times that choose and judge the time step. Pure functions, any thread.
#pragma once

#include "sim/dem/material.hpp"

namespace pressrig::dem {

// Rayleigh-wave transit time over a grain: t_R = pi r sqrt(rho/G) / (0.1631 nu + 0.8766).
double rayleigh_time(const Material& m, double radius);

// Hertz contact duration of two equal grains of `m` and `radius` meeting at relative normal speed v:
// t_c = 2.87 (m*^2 / (R* E*^2 v))^(1/5).
double hertz_contact_time(const Material& m, double radius, double approach_speed);

}  // namespace pressrig::dem
