sail_add_library(sail_common
  SOURCES src/check.cc src/data_paths.cc src/files.cc src/yaml.cc src/process.cc src/child_process.cc src/latency.cc src/latency_stats.cc src/progress.cc src/strings.cc
  PUBLIC_DEPS Eigen3::Eigen yaml-cpp)
target_compile_definitions(sail_common PRIVATE SAIL_DEFAULT_DATA_DIR="${SAIL_DATA_DIR}")
