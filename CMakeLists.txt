cmake_minimum_required(VERSION 3.25)
project(pressrig VERSION 0.1.0 LANGUAGES C CXX)  # C: FindHDF5 probes with a C compile

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

add_compile_options(-Wall -Wextra -Wpedantic)

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(GTest REQUIRED)

# Every header is included from the repository root ("drivers/press.hpp", "sim/frame/...") or from src/
# ("protocol/stage_plan.hpp").
include_directories(${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)

add_subdirectory(drivers)
add_subdirectory(sim)
add_subdirectory(sim/dem)
add_subdirectory(src)

enable_testing()
add_subdirectory(tests)
