# Episodes in one process (no DDS): demonstration collection and replay.
sail_add_library(sail_rollout
  SOURCES src/local_episode.cc src/demos.cc src/policy_rollout.cc
  PUBLIC_DEPS sail_server sail_client sail_worlds sail_dataset sail_policy
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
