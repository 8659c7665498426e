include(GoogleTest)
# Test suites by area; set PRESSRIG_TEST_AREAS to build a subset (e.g. -DPRESSRIG_TEST_AREAS="engine;cli").
set(PRESSRIG_TEST_AREAS protocol sim record analysis engine dem dem_scene cli wire fuzz CACHE STRING "test areas to build")
foreach(area IN LISTS PRESSRIG_TEST_AREAS)
  add_subdirectory(${area})
endforeach()
add_subdirectory(bench)
