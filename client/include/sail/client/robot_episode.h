// An episode as the robot-side runtime sees it, whichever side of the topic
// contract the robot is on: reset with a seed, observe, send one control
// period of targets, ask whether the task is done. DdsEpisode drives a
// served world (or a real robot speaking the same topics) over DDS;
// rollout::LocalEpisode steps a SimWorld in this process. Both loops of the
// robot-side runtime, the policy runtime (policy_runtime.h) and the control
// loop for a given reference (control_loop.h), are written against this
// interface only, so the same code runs in process, as a client of the
// simulator and on a real robot: a bridge to another robot implements this
// interface (docs/dds.md, "On a real robot").
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sail/client/control_target.h"
#include "sail/controller/osc.h"
#include "sail/worlds/demonstrator.h"

namespace sail::client {

// The period of the demonstrations' actions (delta*, 20 Hz): what speed
// factors scale and what policies were trained at.
inline constexpr double kDemoPeriodS = 0.05;

// One sample of every low-dimensional observation, by the key datasets store it under:
// robot<i>_eef_pos, _eef_quat (xyzw), _gripper_width, _joint_pos,
// _joint_vel, object (x y z qx qy qz qw per object), in a world with
// articulated fixtures articulation_q (their joints' positions, m or rad),
// in a world with cloth cloth_corners (x y z of each corner), and in a world
// with marks marks (start x y, end x y, fraction left, per strip).
using ObservationValues = std::map<std::string, Eigen::VectorXd>;

// What one arm reports (world frame, SI).
struct ArmReading {
  Eigen::Isometry3d ee_pose = Eigen::Isometry3d::Identity();
  double gripper_width_m = 0.0;
  Eigen::VectorXd q_rad, qd_rad_s;
};

// The observation values of arm readings and what the scene shows: its
// object poses, articulated joint positions (none: no articulation_q key),
// cloth corners (none: no cloth_corners key) and strips of marks (none: no
// marks key); its arms are not read. `previous` (may be null) keeps
// quaternion signs continuous from sample to sample.
ObservationValues MakeObservationValues(const std::vector<ArmReading>& arms,
                                        const worlds::DemoObservation& scene,
                                        const ObservationValues* previous);

class RobotEpisode {
 public:
  virtual ~RobotEpisode() = default;

  // A new episode of the world from `seed`, controllers reset.
  virtual void Reset(uint64_t seed) = 0;
  virtual void set_gains(const controller::OscGains& gains) = 0;
  // One control period: arm i tracks targets[i] (world frame).
  // Precondition: one target per arm.
  virtual void Step(const std::vector<ControlTarget>& targets) = 0;

  // What an operator sees now (tool poses, gripper widths, object poses).
  virtual worlds::DemoObservation Observe() const = 0;
  // The same by dataset key (see MakeObservationValues).
  virtual ObservationValues ObserveValues(const ObservationValues* previous) const = 0;

  virtual std::string world_name() const = 0;
  virtual int num_arms() const = 0;
  virtual double control_dt_s() const = 0;
  virtual double time_s() const = 0;
  // Fully open gripper width of arm i (m).
  virtual double gripper_open_m(int arm) const = 0;
  // The task judged done (success or time limit), and whether it succeeded.
  virtual bool done() const = 0;
  virtual bool success() const = 0;
  // Largest position tracking error (m) since the reset, per arm.
  virtual const std::vector<double>& max_tracking_error_m() const = 0;
  // True when the world steps in this process (it waits for the policy, so
  // asynchronous inference is refused).
  virtual bool in_process() const { return false; }
  // Told the wall-clock time of each policy inference, for an episode that
  // reports what its client experienced (over DDS).
  virtual void RecordInference(double /*wall_s*/) {}
};

}  // namespace sail::client
