# The client runtime. sail_runtime: the SAIL stack without transport (action
# scheduler, error-adaptive guidance, speed modulation, the methods), used by
# in-process rollouts and by the DDS client. sail_client: the robot interface
# over DDS, the control loop and trajectories.
sail_add_library(sail_runtime
  SOURCES src/action_scheduler.cc src/guidance.cc src/speed_modulation.cc src/method.cc
  PUBLIC_DEPS sail_controller sail_policy)
sail_add_library(sail_client
  SOURCES src/dds_robot.cc src/dds_camera.cc src/control_loop.cc src/trajectories.cc
  PUBLIC_DEPS sail_protocol sail_controller sail_runtime)
