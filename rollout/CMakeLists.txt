# Episodes a runtime drives, in process (LocalEpisode: demonstration
# collection, replay, fast lockstep rollouts) or over DDS (DdsEpisode), and
# the policy runtime on top of either.
sail_add_library(sail_rollout
  SOURCES src/robot_episode.cc src/local_episode.cc src/dds_episode.cc src/demos.cc
          src/policy_rollout.cc
  PUBLIC_DEPS sail_server sail_client sail_worlds sail_dataset sail_policy
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
