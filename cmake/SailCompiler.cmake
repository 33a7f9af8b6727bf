# Compiler settings shared by every target: warnings, ccache, sanitizers.

find_program(SAIL_CCACHE ccache)
if(SAIL_CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${SAIL_CCACHE}")
endif()

add_library(sail_warnings INTERFACE)
target_compile_options(sail_warnings INTERFACE -Wall -Wextra -Wpedantic -Wnon-virtual-dtor)
# A local that shadows another local; clang spells the same check differently.
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  target_compile_options(sail_warnings INTERFACE -Wshadow-uncaptured-local)
else()
  target_compile_options(sail_warnings INTERFACE -Wshadow=local)
endif()
if(SAIL_WERROR)
  target_compile_options(sail_warnings INTERFACE -Werror)
endif()

# Fuzzing: every translation unit carries libFuzzer's coverage hooks and the
# sanitizers; only the fuzz targets link libFuzzer's main (fuzz/CMakeLists.txt).
if(SAIL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SAIL_FUZZ needs clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}: "
                        "configure with -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(SAIL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# sail_add_library(name SOURCES ... DEPS ...): a project library whose public
# headers live in <folder>/include/sail/<folder>/.
include(${CMAKE_CURRENT_LIST_DIR}/SailDependencyGraph.cmake)

function(sail_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE sail_warnings ${ARG_PRIVATE_DEPS})
  sail_record_library(${name})
endfunction()
