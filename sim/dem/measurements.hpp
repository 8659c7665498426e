// Read-only measurements of a DemSystem between steps (HOOMD-style computes): energies, stress, coordination,
// sliding. Pure functions; call them from the driving thread after a step (they see the contacts of the last
// force evaluation, which match the current positions).
#pragma once

#include <cstdint>
#include <vector>

#include "sim/dem/dem_system.hpp"

namespace pressrig::dem {

struct KineticEnergy {
  double translational = 0.0;  // sum 1/2 m v^2 [J]
  double rotational = 0.0;     // sum 1/2 I w^2 [J]
  double total() const { return translational + rotational; }
};
KineticEnergy kinetic_energy(const ParticleSystem& particles);

// Elastic energy stored in contacts: Hertz 2/5 k a d^2 plus the Mindlin spring |F_t|^2 / (2 * 8 G* a) [J].
double contact_elastic_energy(const DemSystem& system);
// Work the walls have done on the grains since the system was built, booked every step [J].
double wall_work(const DemSystem& system);

// Stress, positive in compression: sigma = (1/V) [sum_c b_c (x) f_c + sum_i m_i v_i (x) v_i], with b_c the
// branch vector (x_i - x_j, or x_i - contact point at a wall) and f_c the force on i.
struct Stress {
  Mat3 contact = Mat3::Zero();  // [Pa]
  Mat3 kinetic = Mat3::Zero();  // [Pa]
  Mat3 total() const { return contact + kinetic; }
  double contact_pressure() const { return contact.trace() / 3.0; }
  double pressure() const { return total().trace() / 3.0; }
};
// `volume` <= 0 means the box volume.
Stress stress(const DemSystem& system, double volume = 0.0);

struct ContactStatistics {
  std::size_t grain_contacts = 0;  // grain-grain contacts
  std::size_t wall_contacts = 0;
  std::size_t sliding_contacts = 0;  // of all contacts
  double coordination = 0.0;         // Z = 2 grain contacts / N (wall contacts excluded; LAMMPS contact/atom)
  double coordination_without_rattlers = 0.0;  // Z over the non-rattlers, grain-grain contacts among them
  std::size_t rattlers = 0;
  double sliding_fraction = 0.0;  // sliding / all contacts
};
// Rattlers are removed iteratively: a grain with fewer than `min_contacts` contacts (walls count) carries no
// load and is dropped together with its contacts, until no more grains drop.
ContactStatistics contact_statistics(const DemSystem& system, int min_contacts = 4);

// The fewest contacts that can hold a grain: d + 1 = 4 without friction; 2 with friction, whose tangential
// forces let two contacts balance force and torque. With 4, the removal cascades through a frictional packing
// at Z ~ 4.5 (its 4-core is empty) and leaves no grain at all.
inline int rattler_min_contacts(double friction) {
  return friction > 0.0 ? 2 : 4;
}

// Per-contact sliding state s = +1 sliding, -1 sticking, keyed by the grains' caller ids (for correlation
// functions across snapshots).
struct SlidingState {
  std::int64_t id_i;
  std::int64_t id_j;  // negative: -(wall index + 1)
  std::int8_t state;
};
std::vector<SlidingState> sliding_states(const DemSystem& system);

}  // namespace pressrig::dem
