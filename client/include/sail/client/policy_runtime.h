// The policy runtime: a learned policy driving an episode (robot_episode.h:
// in process, over DDS or on a real robot), run the way a
// method of the paper runs it (client/method.h): DP and DP-Fast start each
// chunk when it arrives and wait for the next one; SAIL schedules chunks
// against their observation time, keeps executing the old plan while
// inference is in flight, guides with the tail of the old plan when the arm
// tracks well (EAG), modulates speed on critical actions and bounds the
// interval below by the delay.
//
// Inference delay is modelled in sim time: a chunk requested at t_obs is
// handed to the scheduler at t_obs + delay while the simulation keeps
// stepping, so results never depend on the CPU. Requests may overlap (the
// modelled delay is sensing-to-action latency; compute is instantaneous in
// sim time).
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "sail/client/action_scheduler.h"
#include "sail/client/method.h"
#include "sail/client/robot_episode.h"
#include "sail/common/latency.h"
#include "sail/policy/policy.h"

namespace sail::client {

struct PolicyRolloutOptions {
  MethodSpec method = MethodByName("dp");
  double inference_delay_s = 0.0;  // modelled sensing-to-action delay, sim time
  // > 0: the paper's simulated delay instead (its appendix: "4 more actions
  // while inference is running"): a chunk arrives once the robot has
  // executed this many more actions of its plan, at whatever intervals they
  // have (past the plan's end, the interval in effect), so the delay
  // scales with the speed. Jitter and a measured delay still add to it.
  int delay_actions = 0;
  // Drawn per inference on top of inference_delay_s, from the episode seed
  // and trial (fixed part, jitter; drops are refused: a late chunk is a
  // delay, not a loss). The scheduler plans with inference_delay_s +
  // LatencyPlanningBound(inference_jitter).
  LatencySpec inference_jitter;
  // Real-time rehearsal: each chunk arrives after the inference's measured
  // wall-clock time plus inference_delay_s (results then depend on the
  // machine; not for lockstep experiments).
  bool measured_delay = false;
  // Real time (against a real-time server or robot): inference runs on a
  // worker thread while the control loop keeps tracking the plan; a chunk
  // arrives when it is done (plus inference_delay_s and jitter injected on
  // top), and the lower bound of the interval follows the slowest inference
  // so far: delta_lb for twice that delay, since with one inference at a
  // time the next request waits for this chunk. Results then depend on the
  // machine.
  bool async_inference = false;
  // Demonstrations command a few gripper widths (open, closed, a task's
  // pre-shape: the checkpoint lists them); predicted widths are snapped to
  // the nearest (as grippers are driven in deployment), so a slightly-closed
  // prediction cannot feed back through the width observation into a
  // premature grasp. Checkpoints without the list snap to open or closed.
  bool discrete_gripper = true;
  // Refuse a policy whose action source or backbone differs from the method's.
  bool check_action_source = true;
  // BID (method.bid.samples >= 2): a weaker policy for the forward contrast,
  // e.g. an early checkpoint of the same training; sampled as often as the
  // policy. Without it the samples are contrasted among themselves only.
  policy::Policy* bid_weak = nullptr;
  // Keep the tool trajectory and every chunk in the result (metrics, plots).
  bool record = false;
  // Trials of one scenario: same world seed, other policy noise.
  uint64_t trial = 0;
  // Called before every control step (e.g. to film an in-process episode).
  std::function<void()> on_step;
  // Called after each inference with the observation time, the input, the
  // predicted chunk and the guidance weight used.
  std::function<void(double t_s, const policy::PolicyInput&, const policy::PolicyOutput&, double)>
      on_chunk;
};

struct ChunkRecord {
  double t_obs_s = 0.0, t_arrive_s = 0.0;
  // The prediction (gripper snapped), all H_p rows, also those a method
  // does not execute (DP's tail after action_steps), at the times the
  // schedule gives them, held time included (the last interval repeated past
  // the executed part; a hold before the next chunk arrived delays that tail
  // by as long, so consecutive chunks line up by motion).
  Eigen::MatrixXd actions;
  std::vector<double> times_s;
  double guidance = 0.0;  // weight used (0: unconditional)
};

struct PolicyRolloutResult {
  bool success = false;
  double time_s = 0.0;  // sim time when the episode ended
  int inferences = 0;
  int guided_inferences = 0;
  // Guided chunks that arrived so late that the action after their H_c
  // conditioned ones was already past: the executed part was unguided.
  // RunPolicyEpisode refuses a planned delay that would do this; a measured
  // (real-time) delay can still, and so can a chunk whose actions run
  // faster than those of the plan it replaces (its critical head disagrees
  // about the actions executed during the delay: times count from t_obs).
  int stale_guided_inferences = 0;
  // Intervals stretched so the target keeps to the tool speed bounds
  // (SpeedConfig::max_tool_speed_m_s, BoundIntervalsByToolSpeed).
  int speed_bounded_intervals = 0;
  double mean_inference_s = 0.0;   // wall clock per Predict
  double mean_speed_factor = 1.0;  // time-average of the executed c_t
  double max_tracking_error_m = 0.0;
  ScheduleStats schedule;
  // With options.record: tool positions of every arm (3 per arm) per control step.
  std::vector<double> t_s;
  std::vector<Eigen::VectorXd> tool_positions_m;
  std::vector<ChunkRecord> chunks;

  double guided_ratio() const {
    return inferences ? static_cast<double>(guided_inferences) / inferences : 0.0;
  }
};

// The policy's layout must match the world (CheckLayoutMatches) and, unless
// disabled, its action source the method's; throws sail::Error otherwise.
// The episode is reset with `seed` first; it may be in this process
// (LocalEpisode) or across the topic contract (DdsEpisode).
PolicyRolloutResult RunPolicyEpisode(RobotEpisode* episode, policy::Policy* policy, uint64_t seed,
                                     const PolicyRolloutOptions& options);

// The checks RunPolicyEpisode makes of `method` and `options` against a
// policy's config before an episode (the delay in actions, and guidance
// that must reach the executed actions: a planned delay of more than H_c
// intervals at the fastest speed is refused). Throws sail::Error saying
// what would do instead.
void CheckRolloutOptions(const MethodSpec& method, const policy::PolicyConfig& config,
                         const PolicyRolloutOptions& options);

// The layout an episode offers a policy trained with `config` (keys and
// their dimensions from a live observation, 10 action values per arm).
policy::PolicyLayout EpisodeLayout(const RobotEpisode& episode, const policy::PolicyConfig& config,
                                   const std::string& task);
// The same from one observation of a world named `world` with `num_arms` arms.
policy::PolicyLayout LayoutFromValues(const ObservationValues& values, const std::string& world,
                                      int num_arms, const policy::PolicyConfig& config,
                                      const std::string& task);

}  // namespace sail::client
