# Simulated press tests: specimen models and the frame controller emulator.
add_executable(test_sim_specimen
  specimen_factory_test.cpp
  elastic_specimen_test.cpp
  relaxation_test.cpp
  compaction_test.cpp
)
target_link_libraries(test_sim_specimen PRIVATE pressrig_sim GTest::gtest_main)
gtest_discover_tests(test_sim_specimen)

add_executable(test_sim_frame
  frame_test_support.cpp
  frame_segments_test.cpp
  frame_tracking_test.cpp
  frame_limits_test.cpp
  frame_stream_test.cpp
  frame_compaction_test.cpp
  frame_modes_test.cpp
)
target_link_libraries(test_sim_frame PRIVATE pressrig_sim GTest::gtest_main)
gtest_discover_tests(test_sim_frame)
