# Fuzz targets, one per way bytes from outside come in: protocol text (read, and run on the in-process
# simulated press), a host's wire commands to the simulated frame, the wire codec's message grammar, scene
# text, particle files. Each target is built twice:
#  - always, with fuzz_replay_main.cpp, as a ctest test that runs it over corpus/TARGET (seeds, and every
#    input that once broke an invariant, kept so that it stays mended) and over the shipped files it reads
#    (protocols/, sim/dem/scenes/), which are its seeds without a copy that could drift from them;
#  - with -DPRESSRIG_FUZZ=ON and clang, as a libFuzzer executable fuzz_TARGET (README, "Fuzzing").
option(PRESSRIG_FUZZ "build the libFuzzer executables (clang only)" OFF)
if(PRESSRIG_FUZZ AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "PRESSRIG_FUZZ needs clang (libFuzzer): configure with CXX=clang++-14, as .ci/fuzz does")
endif()

set(fuzz_targets protocol protocol_run frame_session wire_codec dem_scene packing)
set(fuzz_libraries_protocol pressrig_protocol)
set(fuzz_libraries_protocol_run pressrig_engine pressrig_drivers pressrig_protocol)
set(fuzz_libraries_frame_session pressrig_sim_server pressrig_wire_codec)
set(fuzz_libraries_wire_codec pressrig_wire_codec)
set(fuzz_libraries_dem_scene pressrig_dem_scene pressrig_dem)
set(fuzz_libraries_packing pressrig_dem)
set(fuzz_shipped_protocol ${PROJECT_SOURCE_DIR}/protocols)
set(fuzz_shipped_protocol_run ${PROJECT_SOURCE_DIR}/protocols)
set(fuzz_shipped_dem_scene ${PROJECT_SOURCE_DIR}/sim/dem/scenes)

foreach(target IN LISTS fuzz_targets)
  add_executable(fuzz_replay_${target} fuzz_${target}.cpp fuzz_replay_main.cpp)
  target_link_libraries(fuzz_replay_${target} PRIVATE ${fuzz_libraries_${target}})
  target_compile_definitions(fuzz_replay_${target} PRIVATE PRESSRIG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set(corpus "")
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})  # none yet where the shipped files are the seeds
    set(corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
  endif()
  add_test(NAME fuzz_corpus.${target} COMMAND fuzz_replay_${target} ${corpus} ${fuzz_shipped_${target}})
  if(PRESSRIG_FUZZ)
    add_executable(fuzz_${target} fuzz_${target}.cpp)
    target_link_libraries(fuzz_${target} PRIVATE ${fuzz_libraries_${target}})
    target_compile_definitions(fuzz_${target} PRIVATE PRESSRIG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()
