# Benchmarks: speed is measured here, never asserted in tests.

# sail_add_benchmark(name SOURCE file DEPS ... [GOOGLE]): GOOGLE links
# Google Benchmark's main.
function(sail_add_benchmark name)
  cmake_parse_arguments(ARG "GOOGLE" "SOURCE" "DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCE})
  target_link_libraries(${name} PRIVATE sail_warnings ${ARG_DEPS})
  if(ARG_GOOGLE)
    target_link_libraries(${name} PRIVATE benchmark::benchmark_main)
  endif()
  target_compile_definitions(${name} PRIVATE SAIL_BENCH_DATA_DIR="${PROJECT_SOURCE_DIR}")
endfunction()

sail_add_benchmark(sail_bench_model SOURCE robot_model_bench.cc DEPS sail_robots GOOGLE)
sail_add_benchmark(sail_bench_physics SOURCE physics_bench.cc DEPS sail_server GOOGLE)
sail_add_benchmark(sail_bench_world SOURCE world_bench.cc DEPS sail_server GOOGLE)
sail_add_benchmark(sail_bench_controller SOURCE controller_bench.cc DEPS sail_controller GOOGLE)
sail_add_benchmark(sail_bench_render SOURCE render_bench.cc DEPS sail_server GOOGLE)

# Lockstep over DDS with a client process (tests/integration/gravity_client.cc).
sail_add_benchmark(sail_bench_lockstep_dds SOURCE dds_lockstep_bench.cc DEPS sail_server)
target_compile_definitions(sail_bench_lockstep_dds PRIVATE SAIL_GRAVITY_CLIENT="$<TARGET_FILE:sail_gravity_client>")
add_dependencies(sail_bench_lockstep_dds sail_gravity_client)

sail_add_benchmark(sail_bench_frame_latency SOURCE frame_latency_bench.cc DEPS sail_protocol)

sail_add_benchmark(sail_bench_policy SOURCE policy_bench.cc DEPS sail_policy sail_runtime benchmark::benchmark)
