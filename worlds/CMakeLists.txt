# World files (*.yaml), their loader, and the tasks' scripted demonstrators.
sail_add_library(sail_worlds
  SOURCES src/world_spec.cc src/operator_script.cc src/demonstrators.cc
  PUBLIC_DEPS sail_common Eigen3::Eigen
  PRIVATE_DEPS sail_robots)
