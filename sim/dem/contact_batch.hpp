// A batch of grain-grain contacts evaluated together, lane by lane, so the compiler turns the contact law
// into SIMD code (4 or 8 contacts per instruction with AVX2 or AVX-512, chosen at run time for the CPU; the
// baseline x86-64 clone runs the same loop one contact at a time).
//
// Why: a contact's law is one long dependency chain (square root, division, square root, projection, cap);
// one contact at a time leaves the floating-point units idle waiting on it. The force loop therefore stages
// each touching contact's inputs into these columns (structure of arrays), evaluates the whole batch with
// evaluate_batch, and scatters the results back to grains and neighbour entries.
//
// Lifecycle: one batch per force-loop thread, on its stack; the force loop fills the input columns and
// `size`, calls evaluate_batch, reads the outputs and sets `size` back to 0. Not shared between threads.
// evaluate_batch neither allocates nor throws.
#pragma once

#include <cstddef>
#include <cstdint>

#include "sim/dem/contact_law.hpp"

namespace pressrig::dem {

struct ContactBatch {
  // Measured on packed.data (N = 4000, one thread, ten alternating runs each): 32 contacts 0.93 s, 64 0.76 s,
  // 128 0.67 s, 256 0.665 s, 512 1.9 s (its columns are 4 KB apart and fall into the same L1 sets).
  static constexpr std::size_t capacity = 128;

  std::size_t size = 0;
  // Inputs, staged by the force loop.
  std::uint32_t entry[capacity];                                      // neighbour-list entry k
  std::uint32_t grain[capacity];                                      // its row i
  double branch_x[capacity], branch_y[capacity], branch_z[capacity];  // x_i - x_j (image-corrected) [m]
  double distance_sq[capacity];                                       // |branch|^2 < (r_i + r_j)^2 [m^2]
  double radius_i[capacity], radius_j[capacity];
  double mass_i[capacity], mass_j[capacity];  // [kg]; the kernel forms R* and m* (cheaper than storing them)
  double velocity_x[capacity], velocity_y[capacity], velocity_z[capacity];  // v_i - v_j [m/s]
  double spin_x[capacity], spin_y[capacity], spin_z[capacity];              // r_i w_i + r_j w_j [m/s]
  // In: the stored Mindlin spring force; out: the updated one [N].
  double spring_x[capacity], spring_y[capacity], spring_z[capacity];
  // Outputs.
  double force_x[capacity], force_y[capacity], force_z[capacity];           // on grain i [N]
  double torque_i_x[capacity], torque_i_y[capacity], torque_i_z[capacity];  // [N m]
  double torque_j_x[capacity], torque_j_y[capacity], torque_j_z[capacity];
  std::uint8_t sliding[capacity];

  bool full() const { return size == capacity; }
};

// Evaluates every staged contact with `law` (normal, tangential and damping parts, exactly as
// ContactLaw::evaluate does for one contact) over a history step `dt`.
void evaluate_batch(const ContactLaw& law, double dt, ContactBatch& batch);

}  // namespace pressrig::dem
