# pressrig_record: the HDF5 run recorder (writer thread, SWMR) and reader; pressrig_cmd_inspect: `pressrig inspect`.
add_library(pressrig_record STATIC
  h5_handle.cpp
  writer_lock.cpp
  global_heap_check.cpp
  h5_attributes.cpp
  file_layout.cpp
  record_names.cpp
  sample_handoff.cpp
  h5_extendible.cpp
  h5_read.cpp
  run_file_writer.cpp
  hdf5_run_recorder.cpp
  run_file.cpp
  run_summary.cpp
  superblock.cpp
  open_for_write_flag.cpp
)
target_include_directories(pressrig_record SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
target_compile_definitions(pressrig_record PUBLIC ${HDF5_C_DEFINITIONS})
# pressrig_protocol provides protocol::Sample's and to_string(StageKind/StageControl)'s definitions.
target_link_libraries(pressrig_record PUBLIC ${HDF5_C_LIBRARIES} Threads::Threads pressrig_protocol)

add_library(pressrig_cmd_inspect STATIC ${PROJECT_SOURCE_DIR}/src/cli/cmd_inspect.cpp
                                        ${PROJECT_SOURCE_DIR}/src/cli/inspect_dem.cpp
                                        ${PROJECT_SOURCE_DIR}/src/cli/inspect_dem_state.cpp)
target_link_libraries(pressrig_cmd_inspect PUBLIC pressrig_record pressrig_dem_scene nlohmann_json::nlohmann_json)
