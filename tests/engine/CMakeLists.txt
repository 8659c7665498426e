add_executable(test_engine test_run_engine.cpp test_acquisition_filter.cpp test_terminal_progress.cpp
                           test_limit_supervisor.cpp test_progress_estimate.cpp)
target_link_libraries(test_engine PRIVATE pressrig_engine GTest::gtest_main)
gtest_discover_tests(test_engine DISCOVERY_TIMEOUT 30)

add_executable(test_engine_on_sim test_engine_on_sim.cpp test_engine_all_stages.cpp test_engine_pause.cpp)
target_link_libraries(test_engine_on_sim PRIVATE pressrig_engine pressrig_drivers GTest::gtest_main)
gtest_discover_tests(test_engine_on_sim DISCOVERY_TIMEOUT 30)
