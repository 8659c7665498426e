# End-to-end tests of the pressrig executable.
add_executable(test_cli test_cli.cpp test_cli_recover.cpp)
target_link_libraries(test_cli PRIVATE pressrig_record nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(test_cli PRIVATE PRESSRIG_EXE="$<TARGET_FILE:pressrig>"
                                            PRESSRIG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_cli pressrig)
gtest_discover_tests(test_cli DISCOVERY_TIMEOUT 30)
