// Collecting demonstrations with the scripted operators, recording them in
// the dataset layout, and replaying them open loop at a speed factor and a
// controller gain (the paper's appendix experiment "demo replay at
// different speeds and controller gains").
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "sail/dataset/dataset.h"
#include "sail/policy/action_encoding.h"
#include "sail/policy/policy.h"
#include "sail/rollout/local_episode.h"

namespace sail::rollout {

// Demonstrations are sampled at 20 Hz (delta* = 50 ms), as in the paper.
using client::kDemoPeriodS;

// The action layout per arm (policy/action_encoding.h).
using policy::kActionDimsPerArm;
using policy::PackAction;
using policy::UnpackPose;

// What an operator sees of a world now: tool poses, gripper widths, object
// poses, articulated joints, cloth corners and strips of marks.
worlds::DemoObservation ObserveScene(const server::SimWorld& world);

// One sample of every observation of a world by key (client/robot_episode.h);
// `previous` (may be null) keeps quaternion signs continuous.
client::ObservationValues ObserveValues(const server::SimWorld& world,
                                        const client::ObservationValues* previous);

// The layout a world offers a policy trained with `config` (keys and their
// dimensions from a live observation, 10 action values per arm).
policy::PolicyLayout WorldLayout(const server::SimWorld& world, const policy::PolicyConfig& config,
                                 const std::string& task);

struct CollectOptions {
  std::vector<std::string> cameras;    // rendered at 20 Hz into obs/<camera>_image
  double settle_after_script_s = 2.0;  // how long to wait for success once the script ends
  // Once the server judges success, go on recording the operator for this
  // long, or until its script ends (0: the demo ends at success). A demo that
  // ends at success ends mid-motion (Lift: the cube still rising); a policy
  // run faster than the demos runs past that end into states no demo showed,
  // where one that saw the script finish (the lift held) stops.
  double record_after_success_s = 0.0;
};

// Cameras need a renderer; collection without cameras never creates one.
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // RGB of `camera` at the world's current state.
  virtual void Render(const server::SimWorld& world, const std::string& camera,
                      dataset::ImageStack* append_to) = 0;
};
std::unique_ptr<FrameSource> MakeFrameSource(const server::SimWorld& world);

// Runs one demo of `task` from `seed`: the scripted operator commands the
// low-gain teleop controller at 20 Hz (held between samples), until the
// server judges success (plus options.record_after_success_s), the script
// ends (plus settle_after_script_s), or t_max. Observations, commanded and reached actions go into
// the Demo.
dataset::Demo CollectDemo(LocalEpisode* episode, const std::string& task, uint64_t seed,
                          const CollectOptions& options, FrameSource* frames = nullptr);

// The JSON written to data.attrs["env_args"] for a task's dataset.
std::string EnvArgsJson(const server::SimWorld& world, const std::string& task,
                        const CollectOptions& options);

enum class ReplayTarget { kCommanded, kReached };

struct ReplayResult {
  bool success = false;
  double time_s = 0.0;          // when the episode ended
  double rms_tracking_m = 0.0;  // position error against the replayed reference
  // When the replay first changed a gripper command (-1: never); it follows
  // the demo's command times, scaled by the speed factor, for either target.
  double first_gripper_change_s = -1.0;
};

// Replays a demo's actions open loop through a spline at speed factor
// `speed` (intervals scaled by it; < 1 is faster) with `gains`, from the
// demo's seed. Feed-forward velocities from the spline; gripper commands held.
ReplayResult ReplayDemo(LocalEpisode* episode, const dataset::Demo& demo, ReplayTarget target,
                        double speed, const controller::OscGains& gains);

}  // namespace sail::rollout
