# Wire protocol: codec (round trips, random and adversarial bytes), frame session, transports, driver.
add_executable(test_wire_codec test_line_framing.cpp test_wire_messages.cpp test_codec_fuzz.cpp)
target_link_libraries(test_wire_codec PRIVATE pressrig_wire_codec GTest::gtest_main)
gtest_discover_tests(test_wire_codec DISCOVERY_TIMEOUT 30)

add_executable(test_wire_conformance test_conformance.cpp)
target_link_libraries(test_wire_conformance PRIVATE pressrig_wire pressrig_wire_listener GTest::gtest_main)
gtest_discover_tests(test_wire_conformance DISCOVERY_TIMEOUT 30)

add_executable(test_wire_determinism test_wire_determinism.cpp)
target_link_libraries(test_wire_determinism PRIVATE pressrig_wire pressrig_wire_listener pressrig_engine
                                                    pressrig_drivers pressrig_protocol GTest::gtest_main)
target_compile_definitions(test_wire_determinism PRIVATE PRESSRIG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(test_wire_determinism DISCOVERY_TIMEOUT 30)

# End to end: `pressrig sim` with injected faults, `pressrig run` over TCP and a pty, the HDF5 file afterwards.
add_executable(test_wire_faults test_wire_faults.cpp test_wire_recorded.cpp)
target_link_libraries(test_wire_faults PRIVATE pressrig_record GTest::gtest_main)
target_compile_definitions(test_wire_faults PRIVATE PRESSRIG_EXE="$<TARGET_FILE:pressrig>"
                                                    PRESSRIG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_wire_faults pressrig)
gtest_discover_tests(test_wire_faults DISCOVERY_TIMEOUT 30)

add_executable(test_wire_press test_wire_press.cpp)
target_link_libraries(test_wire_press PRIVATE pressrig_wire pressrig_sim_server pressrig_protocol GTest::gtest_main)
target_compile_definitions(test_wire_press PRIVATE PRESSRIG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(test_wire_press DISCOVERY_TIMEOUT 30)

add_executable(test_wire_listener_hosts test_listener_hosts.cpp)
target_link_libraries(test_wire_listener_hosts PRIVATE pressrig_wire pressrig_wire_listener GTest::gtest_main)
gtest_discover_tests(test_wire_listener_hosts DISCOVERY_TIMEOUT 30)
