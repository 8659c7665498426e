// The LAMMPS comparison case (../shared/bench/lammps/in.hm_bench_from_data.lmp) as a pressrig DemSystem:
// same packing, same contact law (Hertz + incremental Mindlin + Coulomb + mass-scaled viscoelastic damping with
// limit_damping), same one-constant drag without torque, same skin and time step.
#pragma once

#include <cmath>
#include <numbers>
#include <string>

#include "sim/dem/dem_system.hpp"
#include "sim/dem/packing_reader.hpp"

namespace pressrig::dem::bench {

inline DemSystem make_lammps_case(const std::string& data_path, int threads) {
  Packing packing = read_lammps_data_file(data_path);
  Material glass;  // G = 29 GPa, nu = 0.2, rho = 2500
  ContactParameters contact;
  contact.friction = 0.3;
  contact.eta_n0 = 1.0e11;
  contact.eta_tangential_ratio = 1.0;
  contact.forbid_attraction = true;
  const ContactLaw law = make_contact_law(glass, glass, contact, "LAMMPS bench");
  GlobalDrag drag;
  drag.fixed_coefficient = 6.0 * std::numbers::pi * 0.1 * 1.0e-4;
  drag.rotational = false;
  DemSettings settings;
  settings.time_step = 1.0e-8;
  settings.skin = 0.2 * 1.0e-4;
  settings.threads = threads;
  return DemSystem(std::move(packing.particles), packing.box, {}, law, law, drag, settings);
}

}  // namespace pressrig::dem::bench
