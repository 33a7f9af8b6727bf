# Evaluation. sail_metrics: the paper's metrics (no simulator). sail_eval:
# the runner (episodes of methods on tasks, JSON lines, resumable with the
# same settings), tables and evaluation protocols (protocols/*.yaml).
sail_add_library(sail_metrics
  SOURCES src/metrics.cc
  PUBLIC_DEPS sail_common Eigen3::Eigen
  PRIVATE_DEPS opencv_core)
sail_add_library(sail_eval
  SOURCES src/runner.cc src/tables.cc src/report.cc src/worker.cc src/remote.cc src/protocol.cc
    src/slurm.cc src/sweep.cc
  PUBLIC_DEPS sail_metrics sail_rollout sail_client nlohmann_json::nlohmann_json
  PRIVATE_DEPS sail_plot)
