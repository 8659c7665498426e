add_library(pressrig_frame_types STATIC frame_types.cpp)

add_library(pressrig_drivers STATIC sim_press.cpp press_factory.cpp)
target_link_libraries(pressrig_drivers PUBLIC pressrig_frame_types pressrig_sim pressrig_wire)
add_subdirectory(wire)
