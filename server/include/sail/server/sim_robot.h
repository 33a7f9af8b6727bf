// One simulated robot arm with its gripper in a PhysicsWorld: applies joint
// torque commands (validated, clamped to the URDF effort limits), URDF joint
// damping and friction, joint position limits, the gripper servo, and the
// safe stop (gravity compensation + damping) used when commands stop.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sail/robots/robot_model.h"
#include "sail/server/gripper_servo.h"
#include "sail/server/physics_world.h"
#include "sail/server/urdf_multibody.h"

namespace sail::server {

struct RobotCommand {
  Eigen::VectorXd tau_nm;  // one torque per arm joint, base to tip
  GripperCommand gripper;
};

// What the robot reports, as a real robot's state stream would.
struct RobotState {
  Eigen::VectorXd q_rad, qd_rad_s;
  Eigen::VectorXd tau_nm;  // torques actually applied to the arm joints last tick
  Eigen::Isometry3d ee_pose = Eigen::Isometry3d::Identity();  // tool frame in the world
  Eigen::Matrix<double, 6, 1> ee_twist = Eigen::Matrix<double, 6, 1>::Zero();  // [v; w], world
  double gripper_width_m = 0.0;
  double gripper_setpoint_m = 0.0;
  bool safe_stop = false;
};

// Outcome of handing a command to the robot.
struct CommandCheck {
  bool accepted = false;
  int clamped_joints = 0;  // joints whose torque exceeded the effort limit
  std::string reason;      // why a command was rejected
};

class SimRobot {
 public:
  // `name` is the robot's namespace in its world; `robot` a built-in robot or
  // robot.yaml path. Throws sail::Error for unknown robots or bad poses.
  SimRobot(std::string name, const std::string& robot, const Eigen::Isometry3d& base_pose,
           PhysicsWorld* world);
  ~SimRobot();

  const std::string& name() const { return name_; }
  const robots::RobotModel& model() const { return model_; }
  const robots::RobotDescription& description() const { return description_; }
  const robots::Urdf& urdf() const { return urdf_; }
  int dof() const { return model_.dof(); }

  // Teleports the arm and fingers; clears commands and the safe stop.
  void Reset(const Eigen::VectorXd& q_rad, double gripper_width_m);

  // Validates and stores the command to apply from the next tick on. A
  // rejected command (wrong size, NaN or inf) leaves the previous one.
  CommandCheck SetCommand(const RobotCommand& command);
  // Replaces only the gripper command (for a gripper stream delayed apart
  // from the torques); leaves the torques and the safe stop as they are.
  void SetGripperCommand(const GripperCommand& gripper);
  // The gripper command in effect (clamped to the gripper's limits).
  const GripperCommand& gripper_command() const { return gripper_command_; }
  // Replaces torque control by the safe stop until the next accepted command.
  void EngageSafeStop();
  bool safe_stop() const { return safe_stop_; }

  // Applies torques and servo targets for one physics step (call before the
  // world steps).
  void PreStep(double dt_s);

  RobotState State() const;
  Eigen::Isometry3d LinkPose(const std::string& link) const;  // world frame
  UrdfMultibody& multibody() { return *body_; }
  // The links the finger joints move (the URDF's children of the gripper's
  // joints), and the distance between the fingers now.
  std::vector<std::string> FingerLinks() const;
  double finger_gap_m() const;

 private:
  Eigen::VectorXd ArmPositions() const;
  Eigen::VectorXd ArmVelocities() const;

  std::string name_;
  robots::RobotDescription description_;
  robots::Urdf urdf_;
  robots::RobotModel model_;
  Eigen::Isometry3d base_pose_;
  std::unique_ptr<UrdfMultibody> body_;
  std::vector<int> arm_joint_, finger_joint_;
  Eigen::VectorXd damping_, friction_;  // per multibody joint, from the URDF
  GripperLimits gripper_limits_;
  GripperCommand gripper_command_;
  GripperServoState gripper_servo_;
  Eigen::VectorXd tau_command_, tau_applied_;
  bool safe_stop_ = false;
};

}  // namespace sail::server
