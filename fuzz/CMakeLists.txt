# libFuzzer targets: one per reader of untrusted input (docs/fuzzing.md).
# Configured only with -DSAIL_FUZZ=ON under clang; scripts/fuzz.sh builds and
# runs them.
add_library(sail_fuzz_support STATIC fuzz_support.cc)
target_link_libraries(sail_fuzz_support PUBLIC sail_common PRIVATE sail_policy sail_warnings)

set(SAIL_FUZZERS world urdf dataset checkpoint_json checkpoint_weights latency_config
                 latency_histogram joint_command served_command)
foreach(name ${SAIL_FUZZERS})
  add_executable(${name}_fuzzer ${name}_fuzzer.cc)
  target_link_libraries(${name}_fuzzer PRIVATE sail_fuzz_support sail_warnings sail_server
                        sail_policy sail_dataset sail_protocol nlohmann_json::nlohmann_json)
  target_link_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer)
  list(APPEND SAIL_FUZZER_TARGETS ${name}_fuzzer)
endforeach()

add_executable(sail_fuzz_seeds make_seeds.cc)
target_link_libraries(sail_fuzz_seeds PRIVATE sail_fuzz_support sail_warnings sail_dataset
                      sail_protocol)

add_custom_target(sail_fuzzers DEPENDS ${SAIL_FUZZER_TARGETS} sail_fuzz_seeds)
