// pressrig vs LAMMPS on the shared packing: contact (virial) pressure after 1e4 steps from packed.data, with
// no initial tangential history, same contact law and drag (see tests/bench/bench_dem_lammps_case.hpp).
//
// Reference figures, measured with LAMMPS 29Sep2021 (Debian 20220106 `lammps` package), 1 rank:
//   929392.83 Pa  `lmp -in in.hm_bench_from_data.lmp -var nbench 10000`      (tangential mindlin: total-
//                 displacement history, F_t = -k_t a xi)
//   929733.38 Pa  the same input with `tangential mindlin/force` (incremental dF_t = -k_t a dxi, pressrig's law)
// Regenerate: cd ../shared/bench/lammps && lmp -in in.hm_bench_from_data.lmp -var nbench 10000 (c_pv column of
// the last thermo line); for the second, replace "tangential mindlin NULL" with "tangential mindlin/force NULL".
// tests/bench/bench_dem runs LAMMPS and pressrig side by side and prints both traces.
#include <gtest/gtest.h>

#include "sim/dem/measurements.hpp"
#include "tests/bench/bench_dem_lammps_case.hpp"

namespace pressrig::dem {
namespace {

constexpr double kLammpsMindlin = 929392.83;       // Pa
constexpr double kLammpsMindlinForce = 929733.38;  // Pa
constexpr double kLammpsInitial = 988282.52;       // Pa, step 0 of both

TEST(LammpsComparison, PressureAfter10000StepsFromPackedData) {
  DemSystem system = bench::make_lammps_case(std::string(PRESSRIG_LAMMPS_BENCH_DIR) + "/packed.data", 1);
  EXPECT_NEAR(stress(system).contact_pressure() / kLammpsInitial, 1.0, 1e-7);
  system.run(10000);
  const double p = stress(system).contact_pressure();
  EXPECT_NEAR(p / kLammpsMindlinForce, 1.0, 0.005);
  EXPECT_NEAR(p / kLammpsMindlin, 1.0, 0.005);
  // the same law as mindlin/force: agreement far inside the 0.5 % requirement
  EXPECT_NEAR(p / kLammpsMindlinForce, 1.0, 1e-5);
  const ContactStatistics st = contact_statistics(system);
  EXPECT_NEAR(st.coordination, 4.46, 0.05);  // LAMMPS c_zbar: 4.4635 - 4.468
  // Without rattlers (friction 0.3: fewer than 2 contacts) the mean rises, and most grains stay.
  const ContactStatistics backbone = contact_statistics(system, rattler_min_contacts(0.3));
  EXPECT_GT(backbone.coordination_without_rattlers, st.coordination);
  EXPECT_LT(backbone.rattlers, system.particles().size() / 4);
}

}  // namespace
}  // namespace pressrig::dem
