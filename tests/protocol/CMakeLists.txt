# Tests of the protocol model: units, SHA-256, JSON locations, compiler, malformed files, shipped protocols,
# and `pressrig validate`.
set(PRESSRIG_PROTOCOL_TEST_DEFINES
  PRESSRIG_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../.."
  PRESSRIG_MALFORMED_DIR="${CMAKE_CURRENT_SOURCE_DIR}/malformed")

foreach(name units sha256 json_locator condition compile malformed shipped_protocols validate_command text_file)
  add_executable(test_protocol_${name} test_${name}.cpp)
  target_link_libraries(test_protocol_${name} PRIVATE pressrig_cmd_validate pressrig_protocol GTest::gtest_main)
  target_compile_definitions(test_protocol_${name} PRIVATE ${PRESSRIG_PROTOCOL_TEST_DEFINES})
  gtest_discover_tests(test_protocol_${name})
endforeach()
