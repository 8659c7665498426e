# Numerics alone: fits, binning, compaction, stage identification on synthetic arrays.
add_executable(test_analysis_numerics
  test_levenberg_marquardt.cpp
  test_log_binning.cpp
  test_relaxation_fit.cpp
  test_compaction.cpp
  test_run_analysis.cpp
  test_sliding_correlation.cpp)
target_link_libraries(test_analysis_numerics PRIVATE pressrig_analysis GTest::gtest_main)
gtest_discover_tests(test_analysis_numerics)

# The fit against the simulated granular specimen (sim/specimen), driven without a frame.
add_executable(test_analysis_granular test_granular_relaxation.cpp)
target_link_libraries(test_analysis_granular PRIVATE pressrig_analysis pressrig_sim GTest::gtest_main)
gtest_discover_tests(test_analysis_granular)

# `pressrig analyze` on run files written by RunRecorder.
add_executable(test_analyze_command test_analyze_command.cpp)
target_link_libraries(test_analyze_command PRIVATE pressrig_cmd_analyze GTest::gtest_main)
gtest_discover_tests(test_analyze_command)

# `pressrig analyze` on DEM run files written by DemRunFile.
add_executable(test_analyze_dem test_analyze_dem.cpp)
target_link_libraries(test_analyze_dem PRIVATE pressrig_cmd_analyze GTest::gtest_main)
gtest_discover_tests(test_analyze_dem)
