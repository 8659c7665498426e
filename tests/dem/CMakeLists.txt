# The LAMMPS reference packing (a copy of shared/bench/lammps/packed.data, see tests/data/lammps/README.md).
set(PRESSRIG_LAMMPS_BENCH_DIR "${PROJECT_SOURCE_DIR}/tests/data/lammps" CACHE PATH
    "Directory with the LAMMPS reference packing packed.data")

set(DEM_TESTS
  test_dem_contact_parts
  test_dem_contact_batch
  test_dem_normal_impact
  test_dem_oblique_impact
  test_dem_conservation
  test_dem_history
  test_dem_measurements
  test_dem_packing_reader
  test_dem_lammps_pressure
  test_dem_stability
  test_dem_damping_rate
  test_dem_scene
  test_dem_restart
)
foreach(name IN LISTS DEM_TESTS)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE pressrig_dem GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE PRESSRIG_LAMMPS_BENCH_DIR="${PRESSRIG_LAMMPS_BENCH_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30)
endforeach()
# The batch test compares bits with the one-contact law compiled into the test itself: no contraction there
# either (the DEM library is built the same way).
target_compile_options(test_dem_contact_batch PRIVATE -ffp-contract=off)

# Replaces the global operator new for itself, to refuse allocations mid-run (see the test's header).
add_executable(test_dem_out_of_memory test_dem_out_of_memory.cpp)
target_link_libraries(test_dem_out_of_memory PRIVATE pressrig_dem GTest::gtest_main)
gtest_discover_tests(test_dem_out_of_memory DISCOVERY_TIMEOUT 30)

# Rebuild decisions on two threads with a thread that leaves every barrier late (see the test's header):
# OpenMP reads the wait policy when the program starts, so ctest sets it.
add_executable(test_dem_rebuild_agreement test_dem_rebuild_agreement.cpp)
target_link_libraries(test_dem_rebuild_agreement PRIVATE pressrig_dem GTest::gtest_main)
gtest_discover_tests(test_dem_rebuild_agreement DISCOVERY_TIMEOUT 30
                     PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=passive" TIMEOUT 300)
