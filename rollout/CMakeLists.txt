# What needs the simulator in this process: LocalEpisode (a SimWorld behind
# client::RobotEpisode, for fast lockstep rollouts), demonstration collection
# and replay.
sail_add_library(sail_rollout
  SOURCES src/local_episode.cc src/demos.cc
  PUBLIC_DEPS sail_server sail_runtime sail_worlds sail_dataset sail_policy
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
