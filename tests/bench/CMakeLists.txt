# Benchmarks: executables that print figures; not registered with ctest. Each area adds its block.
# --- record bench begin ---
add_executable(bench_record bench_record.cpp)
target_link_libraries(bench_record PRIVATE pressrig_record)
# --- record bench end ---
# --- engine bench begin ---
add_executable(bench_ladder bench_ladder.cpp)
target_link_libraries(bench_ladder PRIVATE pressrig_engine pressrig_drivers pressrig_record pressrig_protocol)
target_compile_definitions(bench_ladder PRIVATE PRESSRIG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# --- engine bench end ---
# --- sim bench begin ---
add_executable(bench_frame bench_frame.cpp)
target_link_libraries(bench_frame PRIVATE pressrig_sim)
# --- sim bench end ---
# --- dem bench begin ---
# bench_dem: pressrig's DEM core vs LAMMPS (if `lmp` is installed; 1 rank, and 2 ranks through mpirun) on
# ../shared/bench/lammps/packed.data, on 1 and on 2 cores.
# Run: bench_dem [packed.data] [steps] [lammps input] [rounds]; prints pressure traces, particle-steps/s,
# ratios. bench_dem --scaling [packed.data] [lammps input]: cost per particle-step at N = 4000 to 1M, for
# pressrig and for LAMMPS (the packing replicated, 1 thread / 1 rank on core 0), and pressrig's 2-thread
# speed-up at each size. bench_dem --paired [packed.data] [pairs]: the paired 2-thread speed-up alone.
add_executable(bench_dem bench_dem.cpp)
target_link_libraries(bench_dem PRIVATE pressrig_dem)
# bench_dem_accuracy [packed.data]: accuracy against cost over a range of time steps, and where each case stops
# running: the glass impact scene against Hertz, and the LAMMPS packing's pressure against the finest dt's.
add_executable(bench_dem_accuracy bench_dem_accuracy.cpp)
target_link_libraries(bench_dem_accuracy PRIVATE pressrig_dem pressrig_dem_scene)
target_compile_definitions(bench_dem_accuracy PRIVATE PRESSRIG_DEM_SCENES_DIR="${PROJECT_SOURCE_DIR}/sim/dem/scenes"
                                                      PRESSRIG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# --- dem bench end ---
# --- wire bench begin ---
# bench_wire: streaming at 1 kHz and at the highest rate the link holds, host CPU, PING round trip p50/p99,
# over TCP loopback and a pty. Run: bench_wire [seconds of real-time streaming].
add_executable(bench_wire bench_wire.cpp)
target_link_libraries(bench_wire PRIVATE pressrig_wire pressrig_wire_listener GTest::gtest)
# --- wire bench end ---
