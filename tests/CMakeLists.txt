include(GoogleTest)

# sail_add_test(name SOURCES ... DEPS ... [LABELS ...]): one gtest executable.
function(sail_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE sail_warnings ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE SAIL_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} PROPERTIES LABELS "${ARG_LABELS}" DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(common)
add_subdirectory(robots)
add_subdirectory(worlds)
add_subdirectory(protocol)
add_subdirectory(controller)
add_subdirectory(client)
add_subdirectory(server)
add_subdirectory(dataset)
add_subdirectory(rollout)
add_subdirectory(eval)
add_subdirectory(policy)
add_subdirectory(cli)
add_subdirectory(integration)

# The checked-in dependency graph is the one the build generates, and the
# README's layout table names every folder in it.
add_test(NAME docs.dependency_graph_is_current
         COMMAND ${CMAKE_COMMAND} -E compare_files ${CMAKE_BINARY_DIR}/dependencies.md
                 ${PROJECT_SOURCE_DIR}/docs/dependencies.md)
add_test(NAME docs.readme_layout_names_every_folder
         COMMAND ${CMAKE_COMMAND} -DREADME=${PROJECT_SOURCE_DIR}/README.md
                 -DGRAPH=${PROJECT_SOURCE_DIR}/docs/dependencies.md
                 -P ${PROJECT_SOURCE_DIR}/cmake/CheckReadmeLayout.cmake)
set_tests_properties(docs.dependency_graph_is_current docs.readme_layout_names_every_folder
                     PROPERTIES LABELS unit)
