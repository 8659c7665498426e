# Recorder, reader and `pressrig inspect` tests. The SWMR and inspect tests fork child writer processes.
foreach(name test_record_round_trip test_record_swmr test_record_failure test_inspect)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE pressrig_record pressrig_cmd_inspect GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30)
endforeach()
