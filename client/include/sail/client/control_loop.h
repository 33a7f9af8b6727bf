// The control loop for a given reference (hold, step, circle, a trajectory
// file): every control period it asks each arm's target provider for the
// world-frame target at the episode's time since the loop started, and steps
// the episode with those targets (RobotEpisode::Step turns them into torques
// with the operational-space controller, client::ControlStep), recording how
// well the arms track. It runs on any RobotEpisode: a served world over DDS
// (DdsEpisode), one stepped in process (rollout::LocalEpisode) or a
// real-robot bridge, the same interface the policy runtime drives. The robot
// sets the pace: the loop answers every state, in lockstep and in real time.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "sail/client/control_target.h"
#include "sail/client/robot_episode.h"
#include "sail/controller/gripper.h"
#include "sail/controller/osc.h"
#include "sail/controller/pose_spline.h"
#include "sail/robots/robot_model.h"

namespace sail::client {

// Where `sail client`'s targets come from: a fixed pose or a trajectory
// (client/trajectories.h). The policy runtime drives a RobotEpisode directly.
class TargetProvider {
 public:
  virtual ~TargetProvider() = default;
  // Called once with the robot's first state (world-frame tool pose).
  virtual void Start(const Eigen::Isometry3d& initial_pose) { (void)initial_pose; }
  // The target at `t_s` seconds after the loop started.
  virtual ControlTarget At(double t_s) = 0;
};

class FixedTarget : public TargetProvider {
 public:
  explicit FixedTarget(ControlTarget target) : target_(std::move(target)) {}
  ControlTarget At(double) override { return target_; }

 private:
  ControlTarget target_;
};

// Timed waypoints (world frame) through a PoseSpline, gripper widths held
// piecewise constant; times scale by `speed_factor` (the paper's c: the
// interval between waypoints becomes c times the recorded one, c < 1 is faster).
// `feed_forward` false gives zero twists (a pose-only controller, like teleop).
// Width k takes effect at gripper_times_s[k] (the waypoints' clock, ascending)
// or, when that is empty, at waypoint k's time: a reached pose is where the
// robot was one sample after its gripper command was sent.
class TrajectoryTarget : public TargetProvider {
 public:
  TrajectoryTarget(std::vector<controller::TimedPose> waypoints,
                   std::vector<double> gripper_widths_m, double speed_factor, bool feed_forward,
                   std::vector<double> gripper_times_s = {});
  ControlTarget At(double t_s) override;
  double duration_s() const { return spline_.end_s(); }

 private:
  controller::PoseSpline spline_;
  std::vector<double> times_s_, widths_m_;
  bool feed_forward_;
};

// Loads a trajectory CSV: header then rows "t_s,x,y,z,qx,qy,qz,qw[,gripper_width_m]"
// (world frame). Throws sail::Error naming the file and line for bad rows.
void LoadTrajectoryCsv(const std::string& path, std::vector<controller::TimedPose>* poses,
                       std::vector<double>* gripper_widths_m);

struct TrackingStats {
  long long samples = 0;  // arm-periods recorded (every arm, every control period)
  double sum_sq_pos_m2 = 0.0, max_pos_m = 0.0;
  double sum_sq_rot_rad2 = 0.0, max_rot_rad = 0.0;
  std::vector<double> periods_s;  // with ControlLoopOptions::measure_periods: wall time per period
  int joint_limit_hits = 0;       // arm-periods within 2 mrad of a joint limit
  void Add(const controller::Vector6d& error);
  double rms_pos_m() const;
  double rms_rot_rad() const;
};

struct ControlLoopOptions {
  // Per arm (empty: not checked): the joint limits TrackingStats counts
  // near-contacts with, read from the episode's joint positions.
  std::vector<robots::JointLimits> joint_limits;
  // Run on a thread of its own at real-time priority (SCHED_FIFO where the
  // process may have it) and record the wall-clock period of every control
  // step: for a robot or server on the wall clock.
  bool measure_periods = false;
};

class ControlLoop {
 public:
  // `episode` has been reset or joined (its arms at their first state);
  // `targets` holds one provider per arm of it. All outlive the loop.
  ControlLoop(RobotEpisode* episode, std::vector<TargetProvider*> targets,
              ControlLoopOptions options = {});

  // Runs for duration_s of the episode's time, or until it is done. Returns
  // the tracking statistics; throws sail::Error when the robot stops
  // answering (as the episode reports it).
  TrackingStats Run(double duration_s);

  // Per control period and arm, of the last run: the time since the start,
  // the arm's target and reached positions and its gripper width.
  struct Sample {
    double t_s;
    int arm;
    Eigen::Vector3d target_m, reached_m;
    double gripper_width_m;
  };
  const std::vector<Sample>& log() const { return log_; }

 private:
  TrackingStats RunHere(double duration_s);

  RobotEpisode* episode_;
  std::vector<TargetProvider*> targets_;
  ControlLoopOptions options_;
  std::vector<Sample> log_;
};

}  // namespace sail::client
