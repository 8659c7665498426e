# Numerics on arrays (no HDF5): relaxation fits, compaction analysis, stage identification.
add_library(pressrig_analysis STATIC
  levenberg_marquardt.cpp
  log_binning.cpp
  relaxation_fit.cpp
  log_halves.cpp
  compaction.cpp
  run_analysis.cpp
  sliding_correlation.cpp)
target_link_libraries(pressrig_analysis PUBLIC Eigen3::Eigen)

# `pressrig analyze`: reads a run file (pressrig_record), runs the analysis, prints text or JSON.
add_library(pressrig_cmd_analyze STATIC
  ${PROJECT_SOURCE_DIR}/src/cli/cmd_analyze.cpp
  ${PROJECT_SOURCE_DIR}/src/cli/analyze_dem.cpp
  analysis_report_text.cpp
  analysis_report_json.cpp)
target_link_libraries(pressrig_cmd_analyze PUBLIC pressrig_analysis pressrig_record pressrig_dem_scene
                      nlohmann_json::nlohmann_json)
