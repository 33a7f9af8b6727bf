# The robot-side runtime: everything a robot needs to run SAIL, in the
# simulator's client or on a real robot. sail_runtime has no transport: the
# robot episode interface (robot_episode.h), the two loops that drive it (the
# policy runtime, policy_runtime.h, and the control loop for a given
# reference, control_loop.h, with its trajectories), the control step, the
# action scheduler, error-adaptive guidance, speed modulation and the
# methods. sail_client puts the episode on the topic contract: DdsEpisode on
# the DDS robot and camera.
sail_add_library(sail_runtime
  SOURCES src/control_target.cc src/robot_episode.cc src/policy_runtime.cc src/control_loop.cc
          src/trajectories.cc src/action_scheduler.cc src/guidance.cc src/speed_modulation.cc
          src/method.cc src/temporal_ensemble.cc
  PUBLIC_DEPS sail_controller sail_policy sail_worlds sail_robots)
sail_add_library(sail_client
  SOURCES src/dds_robot.cc src/dds_camera.cc src/dds_episode.cc
  PUBLIC_DEPS sail_protocol sail_controller sail_runtime sail_robots)
