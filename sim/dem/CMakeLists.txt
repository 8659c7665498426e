find_package(OpenMP REQUIRED COMPONENTS CXX)

add_library(pressrig_dem STATIC
  material.cpp
  particles.cpp
  domain.cpp
  contact_law.cpp
  neighbour_list.cpp
  dem_system.cpp
  forces.cpp
  packing_reader.cpp
  measurements.cpp
  time_scales.cpp
  stability.cpp
  box_control.cpp
  scene.cpp
)
target_link_libraries(pressrig_dem PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX)
# sqrt without the errno branch (results unchanged: no IEEE semantics are relaxed).
target_compile_options(pressrig_dem PRIVATE -fno-math-errno)
