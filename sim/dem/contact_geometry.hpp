// What every contact-law part sees of one contact, computed once per contact per step by the force loop and
// passed by const reference to the normal, tangential and damping parts (none of them keeps scratch state).
#pragma once

#include "sim/dem/vec3.hpp"

namespace pressrig::dem {

struct ContactGeometry {
  Vec3 normal;               // unit vector from grain j (or the wall) to grain i
  double overlap;            // d = r_i + r_j - |x_i - x_j| > 0 [m]
  double effective_radius;   // R* = r_i r_j / (r_i + r_j); r_i for a wall [m]
  double effective_mass;     // m* = m_i m_j / (m_i + m_j); m_i for a wall [kg]
  double contact_radius;     // a = sqrt(R* d) [m]
  double normal_velocity;    // (v_i - v_j) . n, negative while approaching [m/s]
  Vec3 tangential_velocity;  // relative sliding velocity of i's contact point over j's [m/s]
};

}  // namespace pressrig::dem
