# Evaluation: the paper's metrics, and (eval runner) episodes of methods on
# tasks written as JSON lines, summarised into tables, plots and a report.
sail_add_library(sail_eval
  SOURCES src/metrics.cc
  PUBLIC_DEPS sail_common Eigen3::Eigen
  PRIVATE_DEPS opencv_core)
