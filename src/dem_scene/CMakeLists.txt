# pressrig_dem_scene: scene JSON -> dem::Scene (with located diagnostics) and the HDF5 file of a DEM run.
add_library(pressrig_dem_scene STATIC
  scene_fields.cpp
  scene_sections.cpp
  load_scene.cpp
  dem_run_file.cpp
  dem_run_reader.cpp
  dem_state_file.cpp
)
target_link_libraries(pressrig_dem_scene PUBLIC pressrig_dem pressrig_record pressrig_protocol
                      nlohmann_json::nlohmann_json)
