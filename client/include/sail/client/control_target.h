// What one arm should do at an instant, and the one control step that turns
// it into joint torques: the part of the robot-side runtime that every
// RobotEpisode shares (DdsEpisode over the topics, rollout::LocalEpisode in
// process, a real-robot bridge). No transport here.
#pragma once

#include <Eigen/Geometry>

#include "sail/controller/gripper.h"
#include "sail/controller/osc.h"
#include "sail/robots/robot_description.h"

namespace sail::client {

// What the arm should do at one instant, in the world frame.
struct ControlTarget {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  controller::Vector6d twist = controller::Vector6d::Zero();  // feed-forward [v; w]
  controller::GripperTarget gripper;
};

// The pose and twist of a world-frame target in the frame of a robot base at
// `base` (world pose), as the controller works.
controller::OscTarget ToBaseFrame(const Eigen::Isometry3d& base, const ControlTarget& target);

// One arm's command: joint torques (N m, base to tip) and the gripper's.
struct ArmCommand {
  Eigen::VectorXd tau_nm;
  controller::GripperTarget gripper;
};

// A gripper command within `gripper`'s limits, as a robot accepts it (a
// server rejects a command beyond them): the width within [0, max_width_m],
// the speed within [0, max_speed_m_s] (0 stays 0: the maximum) and the
// force within [0, max_force_n]. A policy's predicted width can fall a
// little outside the stroke. An arm without a gripper (no joints) gets `g`
// unchanged.
controller::GripperTarget WithinGripperLimits(const controller::GripperTarget& g,
                                              const robots::GripperDescription& gripper);

// The control step: the operational-space controller's torques that track
// `target` (world frame) from the joint state (q_rad, qd_rad_s), for an arm
// whose base is at `base` (world pose), over a control period of dt_s (> 0),
// with the target's gripper command within `gripper`'s limits. The torques
// are within the model's effort limits (the controller saturates them).
ArmCommand ControlStep(controller::OperationalSpaceController& osc, const Eigen::Isometry3d& base,
                       const Eigen::VectorXd& q_rad, const Eigen::VectorXd& qd_rad_s,
                       const ControlTarget& target, const robots::GripperDescription& gripper,
                       double dt_s);

}  // namespace sail::client
