// The client's control loop: read the robot state, ask the current target
// provider for the tool pose and twist at that time, compute torques with the
// operational-space controller, write them. In lockstep it answers every
// state the server publishes; in real time it runs at its own rate and
// reports its measured period.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "sail/client/control_target.h"
#include "sail/client/robot_interface.h"
#include "sail/controller/gripper.h"
#include "sail/controller/osc.h"
#include "sail/controller/pose_spline.h"

namespace sail::client {

// The world-frame tool pose a state reports.
Eigen::Isometry3d ToolPose(const protocol::RobotStateMsg& state);
// A message's joint values (q_rad, qd_rad_s, tau_nm) as a vector.
Eigen::VectorXd ToVector(const std::vector<double>& values);

// An arm's command as the answer to the state of `tick` measured at `stamp_s`.
protocol::JointCommandMsg ToJointCommand(const ArmCommand& command, int64_t tick, double stamp_s);

// Where targets come from: a fixed pose, a trajectory or the SAIL runtime's scheduler.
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
  long long samples = 0;
  double sum_sq_pos_m2 = 0.0, max_pos_m = 0.0;
  double sum_sq_rot_rad2 = 0.0, max_rot_rad = 0.0;
  std::vector<double> periods_s;  // real time: measured loop periods
  int joint_limit_hits = 0;       // states within 2 mrad of a joint limit
  int safe_stop_states = 0;       // states (after the first) in which the server held the robot
  void Add(const controller::Vector6d& error);
  double rms_pos_m() const;
  double rms_rot_rad() const;
};

class ControlLoop {
 public:
  // All references must outlive the loop.
  ControlLoop(RobotInterface* robot, const robots::RobotModel* model,
              controller::OperationalSpaceController* osc, TargetProvider* targets);

  // Lockstep: answers every state for `duration_s` of sim time. Returns the
  // tracking statistics; throws sail::Error when the robot stops answering.
  TrackingStats RunLockstep(double duration_s);
  // Real time: runs at rate_hz against the wall clock for duration_s, on a
  // thread of its own; the measured periods are in the statistics.
  TrackingStats RunRealTime(double duration_s, double rate_hz);

  // Per-tick record of the last run: time, target and reached positions.
  struct Sample {
    double t_s;
    Eigen::Vector3d target_m, reached_m;
    double gripper_width_m;
  };
  const std::vector<Sample>& log() const { return log_; }

 private:
  // One control step on `state` (ControlStep, with the tracking statistics).
  protocol::JointCommandMsg Step(const protocol::RobotStateMsg& state, double dt_s,
                                 TrackingStats* stats);

  RobotInterface* robot_;
  const robots::RobotModel* model_;
  controller::OperationalSpaceController* osc_;
  TargetProvider* targets_;
  bool started_ = false;
  double t0_s_ = 0.0;
  Eigen::Isometry3d base_ = Eigen::Isometry3d::Identity();  // robot base in the world
  std::vector<Sample> log_;
};

}  // namespace sail::client
