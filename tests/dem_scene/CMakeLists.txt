# Scene files, run files and the `pressrig dem` command.
set(DEM_SCENE_TESTS
  test_dem_scene_parse
  test_dem_scene_cli
  test_dem_scene_verification
  test_dem_run_file
  test_dem_state_file
  test_dem_scene_continue
)
foreach(name IN LISTS DEM_SCENE_TESTS)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE pressrig_dem_scene pressrig_cmd_dem pressrig_cmd_inspect GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE PRESSRIG_DEM_SCENES_DIR="${PROJECT_SOURCE_DIR}/sim/dem/scenes")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30 PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=passive")
endforeach()
