// A learned policy driving an in-process episode the way Diffusion Policy
// is deployed (the "DP" baseline when run at speed 1 with the teleop
// controller): observe, predict a chunk, execute its first `action_steps`
// actions spaced c * 50 ms through a spline, observe again. In lockstep the
// simulation waits for each inference, so results do not depend on the CPU.
// The SAIL runtime (scheduling, guidance, adaptive speed) builds on this.
#pragma once

#include <cstdint>
#include <functional>

#include "sail/policy/policy.h"
#include "sail/rollout/local_episode.h"

namespace sail::rollout {

struct PolicyRolloutOptions {
  double speed = 1.0;    // c: actions are c * 50 ms apart
  int action_steps = 8;  // actions executed per chunk before predicting again
  controller::OscGains gains = controller::TeleopGains();
  bool feed_forward = false;  // spline velocity as feed-forward (high-gain tracking)
  // Demonstrations command the gripper open or closed; predicted widths are
  // snapped to the nearer of the two (as grippers are driven in deployment),
  // so a slightly-closed prediction cannot feed back through the width
  // observation into a premature grasp.
  bool discrete_gripper = true;
  // Called after each inference with the time, the observation and the
  // predicted chunk (diagnostics, `sail rollout --trace`).
  std::function<void(double t_s, const policy::PolicyInput&, const policy::PolicyOutput&)> on_chunk;
};

struct PolicyRolloutResult {
  bool success = false;
  double time_s = 0.0;  // sim time when the episode ended
  int inferences = 0;
  double mean_inference_s = 0.0;  // wall clock per Predict
};

// The policy's layout must match the world (CheckLayoutMatches); throws
// sail::Error otherwise.
PolicyRolloutResult RunPolicyEpisode(LocalEpisode* episode, policy::Policy* policy, uint64_t seed,
                                     const PolicyRolloutOptions& options);

// The layout a world offers a policy trained with `config` (keys and their
// dimensions from a live observation, 10 action values per arm).
policy::PolicyLayout WorldLayout(const server::SimWorld& world, const policy::PolicyConfig& config,
                                 const std::string& task);

}  // namespace sail::rollout
