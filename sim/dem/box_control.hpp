// Per-axis control of the periodic box: each length fixed, driven at a strain rate, or servoed to a target
// stress (compression positive). Configured before the run; apply() is called by the driving thread between
// steps (run_scene does it every `interval` steps) and deforms the box affinely through DemSystem::set_box.
// Servo law (Berendsen-like, as LAMMPS press/berendsen): strain rate = (sigma_kk - target) / (modulus * tau),
// capped at max_strain_rate; an isotropic servo uses the pressure on all three axes.
#pragma once

#include <array>
#include <cstdint>

#include "sim/dem/dem_system.hpp"

namespace pressrig::dem {

enum class AxisMode : std::uint8_t { fixed, strain_rate, stress };

struct AxisControl {
  AxisMode mode = AxisMode::fixed;
  double strain_rate = 0.0;    // d ln L / dt [1/s] (negative compresses), for strain_rate
  double target_stress = 0.0;  // [Pa], compression positive, for stress
};

// What BoxControl::apply did. It does not set a periodic length that is not longer than the neighbour list
// needs (Box::min_periodic_length, the rule the system was built with): the grains would meet two images of
// one partner. Nor a length that is not a positive finite number (a servo whose gain or strain rate is far
// too large for the time step). The box then stays as it was, and the first such axis is named. A status,
// not an exception: apply() runs inside the scene's step loop.
struct BoxChange {
  int short_axis = -1;      // -1: the box was changed
  double length = 0.0;      // what that axis would have been [m]
  double minimum = 0.0;     // what it must be longer than [m]
  bool impossible = false;  // the length was not a positive finite number (overflow, NaN), not merely short
  bool ok() const { return short_axis < 0; }
};

struct BoxControl {
  std::array<AxisControl, 3> axes{};
  bool isotropic = false;         // stress axes follow the pressure instead of their own sigma_kk
  double modulus = 1e8;           // expected stiffness of the packing [Pa]
  double time_constant = 2e-5;    // servo relaxation time [s] (>> contact time)
  double max_strain_rate = 10.0;  // [1/s]

  void validate() const;  // throws std::invalid_argument("BoxControl: ...")
  bool active() const;
  // Deforms the box for the elapsed `dt` since the last call, from the current stress. Lengths that are not
  // finite are left to DemSystem::set_box, which throws std::invalid_argument.
  BoxChange apply(DemSystem& system, double dt) const;
};

}  // namespace pressrig::dem
