cmake_minimum_required(VERSION 3.22)
project(sail_sim VERSION 0.1.0 LANGUAGES C CXX)

# An unset build type would silently mean -O0: default to Release.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SAIL_WERROR "Treat warnings as errors" OFF)
option(SAIL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SAIL_BUILD_TESTS "Build the tests" ON)
option(SAIL_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(SAIL_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; instruments everything for coverage)" OFF)

include(cmake/SailCompiler.cmake)
include(cmake/SailDependencies.cmake)

# Where the robot descriptions, worlds and other data live at run time. The
# SAIL_DATA_DIR environment variable overrides it.
set(SAIL_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}" CACHE PATH "Root of sail-sim's data files")

# Each folder depends only on the folders docs/dependencies.md lists for it
# (generated from these targets, checked by a test).
add_subdirectory(common)
add_subdirectory(robots)
add_subdirectory(worlds)
add_subdirectory(protocol)
add_subdirectory(controller)
add_subdirectory(server)
add_subdirectory(plot)
add_subdirectory(dataset)
add_subdirectory(policy)
add_subdirectory(client)
add_subdirectory(rollout)
add_subdirectory(eval)
add_subdirectory(cli)
sail_write_dependency_graph("${CMAKE_BINARY_DIR}/dependencies.md")

if(SAIL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(SAIL_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

if(SAIL_FUZZ)
  add_subdirectory(fuzz)
endif()
