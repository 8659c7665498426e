# The simulated press: frame controller emulator and specimen models. Standard library + frame_types only.
add_library(pressrig_sim STATIC
  frame/frame_parameters.cpp
  frame/segment_generator.cpp
  frame/simulated_frame.cpp
  frame/simulated_frame_tick.cpp
  specimen/compaction_law.cpp
  specimen/elastic_specimen.cpp
  specimen/granular_specimen.cpp
  specimen/parameter_set.cpp
  specimen/relaxation_spectrum.cpp
  specimen/specimen_factory.cpp
)
target_include_directories(pressrig_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pressrig_sim PUBLIC pressrig_frame_types)
