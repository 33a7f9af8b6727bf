# Line plots as PNG (OpenCV drawing): loss curves, sweeps.
sail_add_library(sail_plot
  SOURCES src/line_plot.cc
  PUBLIC_DEPS sail_common
  PRIVATE_DEPS opencv_core opencv_imgproc opencv_imgcodecs)
