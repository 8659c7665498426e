configure_file(version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/cli/version.hpp @ONLY)

# What the subcommands share: option values, operator interrupts, the version header.
add_library(pressrig_cli_common STATIC option_parsing.cpp abort_signals.cpp pause_signal.cpp)
target_include_directories(pressrig_cli_common PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(pressrig_cli_common PUBLIC pressrig_sim pressrig_protocol)  # --specimen's models; displayable()

add_library(pressrig_cmd_run STATIC cmd_run.cpp)
target_link_libraries(pressrig_cmd_run PUBLIC pressrig_cli_common pressrig_engine pressrig_drivers pressrig_record
                                              pressrig_protocol)

add_library(pressrig_cmd_sim STATIC cmd_sim.cpp)
target_link_libraries(pressrig_cmd_sim PUBLIC pressrig_cli_common pressrig_wire_listener pressrig_wire)

add_library(pressrig_cmd_dem STATIC cmd_dem.cpp)
target_link_libraries(pressrig_cmd_dem PUBLIC pressrig_cli_common pressrig_dem_scene)

add_library(pressrig_cmd_recover STATIC cmd_recover.cpp)
target_link_libraries(pressrig_cmd_recover PUBLIC pressrig_cli_common pressrig_record pressrig_dem_scene)

add_executable(pressrig main.cpp)
target_link_libraries(pressrig PRIVATE pressrig_cmd_run pressrig_cmd_validate pressrig_cmd_inspect pressrig_cmd_analyze pressrig_cmd_sim
                      pressrig_cmd_dem pressrig_cmd_recover)
set_target_properties(pressrig PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
