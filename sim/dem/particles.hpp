// The spheres' state. Lifecycle: filled at configuration time (add), then owned by a DemSystem, which updates
// it in place every step; measurement code reads it between steps. Not thread-safe by itself: the DemSystem's
// loops split it by particle index across OpenMP threads.
//
// Layout: one contiguous array per quantity (a structure of arrays whose elements are 3-vectors). The force
// loop walks a half neighbour list: particle i's data is loaded once per row, and for every neighbour j it
// gathers position, radius, velocity, spin and mass. With per-quantity arrays each gather is one short
// contiguous load, the integrator streams the arrays linearly, and the loops that need one quantity only
// (displacement check, kinetic energy) touch nothing else. A full AoS record would pull forces and torques
// into cache on every gather; per-component SoA (x[], y[], z[]) would triple the cache lines per gather.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "sim/dem/vec3.hpp"

namespace pressrig::dem {

struct ParticleSystem {
  std::vector<Vec3> position;          // [m], wrapped into the periodic box at each neighbour-list rebuild
  std::vector<Vec3> velocity;          // [m/s]
  std::vector<Vec3> angular_velocity;  // [rad/s]
  std::vector<Vec3> force;             // [N], total of the last force evaluation
  std::vector<Vec3> torque;            // [N m]
  std::vector<double> radius;          // [m]
  std::vector<double> mass;            // [kg]
  std::vector<double> inv_mass;        // [1/kg]
  std::vector<double> inv_inertia;     // [1/(kg m^2)], solid sphere: I = 2/5 m r^2
  std::vector<std::array<std::int32_t, 3>> image;  // periodic images crossed since the start (unwrapping)
  std::vector<std::int64_t> id;                    // caller's identifier (for example the LAMMPS atom id)

  std::size_t size() const { return radius.size(); }
  // Room for `count` spheres in every array, so that adding them moves nothing (a million-grain file).
  void reserve(std::size_t count);
  // Appends one sphere of the given density. Throws std::invalid_argument on a non-positive radius/density.
  std::size_t add(const Vec3& x, double radius_m, double density, const Vec3& v = Vec3::Zero(),
                  const Vec3& omega = Vec3::Zero(), std::int64_t caller_id = -1);
  // Unwrapped position (position + image * box length).
  Vec3 unwrapped(std::size_t i, const Vec3& box_length) const;
};

}  // namespace pressrig::dem
