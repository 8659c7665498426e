find_package(OpenMP REQUIRED COMPONENTS CXX)

add_library(pressrig_dem STATIC
  material.cpp
  particles.cpp
  domain.cpp
  contact_law.cpp
  contact_batch.cpp
  neighbour_list.cpp
  dem_system.cpp
  forces.cpp
  text_lines.cpp
  packing_reader.cpp
  measurements.cpp
  overlaps.cpp
  time_scales.cpp
  damping_rate.cpp
  stability.cpp
  box_control.cpp
  scene.cpp
)
target_link_libraries(pressrig_dem PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX)
# Results are unchanged by these flags: no IEEE rounding is relaxed.
# -fno-math-errno: sqrt without the errno branch. -fno-trapping-math: floating-point operations may be
# computed ahead of the branch that uses them (no program here reads exception flags), which lets the batched
# contact kernel turn its branches into SIMD selects. -ffp-contract=off: no fused multiply-add, so the
# kernel's clones for each instruction set (contact_batch.cpp), and every x86-64 machine, give the same bits.
target_compile_options(pressrig_dem PRIVATE -fno-math-errno -fno-trapping-math -ffp-contract=off)
