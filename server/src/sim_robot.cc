#include "sail/server/sim_robot.h"

#include <algorithm>
#include <cmath>

#include "sail/common/check.h"
#include "sail/worlds/world_spec.h"

namespace sail::server {
namespace {

// Safe-stop damping: a joint-space damper scaled by the mass matrix, so light
// distal links stay stable at 1 ms (2 zeta omega with omega = 10 rad/s).
constexpr double kSafeStopDamping_1_s = 20.0;

robots::RobotModel MakeModel(const robots::Urdf& urdf, const robots::RobotDescription& d,
                             const Eigen::Isometry3d& base_pose,
                             const Eigen::Vector3d& gravity_world) {
  robots::RobotModel model(urdf, d.base_link, d.ee_link);
  model.SetGravity(worlds::GravityInBase(base_pose, gravity_world));
  return model;
}

}  // namespace

SimRobot::SimRobot(std::string name, const std::string& robot, const Eigen::Isometry3d& base_pose,
                   PhysicsWorld* world)
    : name_(std::move(name)),
      description_(robots::LoadRobotDescription(robot)),
      urdf_(robots::LoadUrdf(description_.urdf_path)),
      model_(MakeModel(urdf_, description_, base_pose, world->config().gravity_m_s2)),
      base_pose_(base_pose) {
  UrdfMultibodyOptions options;
  options.base_pose = base_pose;
  body_ = std::make_unique<UrdfMultibody>(urdf_, world->world(), options);
  for (const auto& j : model_.joint_names()) arm_joint_.push_back(body_->JointIndex(j));
  for (const auto& j : description_.gripper.joints) finger_joint_.push_back(body_->JointIndex(j));
  // The fingers move together, as a gripper's rack or linkage makes them.
  for (size_t k = 1; k < finger_joint_.size(); ++k)
    body_->CoupleJoints(finger_joint_[0], finger_joint_[k], 20.0 * description_.gripper.max_force_n,
                        world->config().dt_s);
  gripper_limits_.max_width_m = description_.gripper.max_width_m;
  gripper_limits_.max_force_n = description_.gripper.max_force_n;
  gripper_limits_.max_speed_m_s = description_.gripper.max_speed_m_s;
  tau_command_ = Eigen::VectorXd::Zero(dof());
  tau_applied_ = Eigen::VectorXd::Zero(dof());
  Reset(description_.home_q_rad, description_.gripper.max_width_m);
}

SimRobot::~SimRobot() = default;

void SimRobot::Reset(const Eigen::VectorXd& q_rad, double gripper_width_m) {
  SAIL_THROW_UNLESS(q_rad.size() == dof(), "robot '" << name_ << "': initial q has " << q_rad.size()
                                                     << " values, the arm has " << dof()
                                                     << " joints");
  const auto& l = model_.limits();
  for (int i = 0; i < dof(); ++i) {
    SAIL_THROW_UNLESS(q_rad[i] >= l.lower_rad[i] && q_rad[i] <= l.upper_rad[i],
                      "robot '" << name_ << "': initial q[" << i << "] = " << q_rad[i]
                                << " is outside [" << l.lower_rad[i] << ", " << l.upper_rad[i]
                                << "]");
  }
  const double width = std::clamp(gripper_width_m, 0.0, gripper_limits_.max_width_m);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(body_->num_joints());
  for (int i = 0; i < dof(); ++i) q[arm_joint_[static_cast<size_t>(i)]] = q_rad[i];
  for (int f : finger_joint_) q[f] = width / static_cast<double>(finger_joint_.size());
  body_->SetJointPositions(q);
  gripper_servo_ = {width, 0.0};
  gripper_command_ = {width, gripper_limits_.max_speed_m_s, gripper_limits_.max_force_n};
  tau_command_.setZero();
  tau_applied_.setZero();
  // A robot that has not been commanded yet holds itself, like a real one.
  safe_stop_ = true;
}

CommandCheck SimRobot::SetCommand(const RobotCommand& command) {
  CommandCheck check;
  if (command.tau_nm.size() != dof()) {
    check.reason = "torque vector has " + std::to_string(command.tau_nm.size()) +
                   " values, robot '" + name_ + "' has " + std::to_string(dof()) + " joints";
    return check;
  }
  if (!command.tau_nm.allFinite()) {
    check.reason = "torque vector contains NaN or inf";
    return check;
  }
  const Eigen::VectorXd& effort = model_.limits().effort_nm;
  for (int i = 0; i < dof(); ++i) {
    if (std::abs(command.tau_nm[i]) > effort[i]) ++check.clamped_joints;
    tau_command_[i] = std::clamp(command.tau_nm[i], -effort[i], effort[i]);
  }
  gripper_command_ =
      ClampGripperCommand(command.gripper, gripper_limits_, gripper_servo_.setpoint_width_m);
  safe_stop_ = false;
  check.accepted = true;
  return check;
}

void SimRobot::SetGripperCommand(const GripperCommand& gripper) {
  gripper_command_ = ClampGripperCommand(gripper, gripper_limits_, gripper_servo_.setpoint_width_m);
}

void SimRobot::EngageSafeStop() { safe_stop_ = true; }

Eigen::VectorXd SimRobot::ArmPositions() const {
  const Eigen::VectorXd all = body_->JointPositions();
  Eigen::VectorXd q(dof());
  for (int i = 0; i < dof(); ++i) q[i] = all[arm_joint_[static_cast<size_t>(i)]];
  return q;
}

Eigen::VectorXd SimRobot::ArmVelocities() const {
  const Eigen::VectorXd all = body_->JointVelocities();
  Eigen::VectorXd qd(dof());
  for (int i = 0; i < dof(); ++i) qd[i] = all[arm_joint_[static_cast<size_t>(i)]];
  return qd;
}

std::vector<std::string> SimRobot::FingerLinks() const {
  std::vector<std::string> links;
  for (const auto& j : description_.gripper.joints)
    links.push_back(urdf_.model->getJoint(j)->child_link_name);
  return links;
}

double SimRobot::finger_gap_m() const {
  const Eigen::VectorXd q = body_->JointPositions();
  double gap = 0.0;
  for (int f : finger_joint_) gap += q[f];
  return gap;
}

void SimRobot::PreStep(double dt_s) {
  const Eigen::VectorXd q = ArmPositions(), qd = ArmVelocities();
  // Arm torques: the command, or the safe stop's gravity compensation + damping.
  if (safe_stop_) {
    const Eigen::VectorXd effort = model_.limits().effort_nm;
    const Eigen::VectorXd hold =
        model_.GravityTorques(q) - model_.MassMatrix(q) * (kSafeStopDamping_1_s * qd);
    tau_applied_ = hold.cwiseMax(-effort).cwiseMin(effort);
  } else {
    tau_applied_ = tau_command_;
  }
  // Joint damping from the URDF acts on top (friction is a velocity motor).
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(body_->num_joints());
  const Eigen::VectorXd all_qd = body_->JointVelocities();
  for (int i = 0; i < body_->num_joints(); ++i) tau[i] = -body_->joint_damping()[i] * all_qd[i];
  for (int i = 0; i < dof(); ++i) tau[arm_joint_[static_cast<size_t>(i)]] += tau_applied_[i];
  body_->AddJointTorques(tau);
  for (int i = 0; i < dof(); ++i) {
    const int j = arm_joint_[static_cast<size_t>(i)];
    if (body_->joint_friction()[j] > 0)
      body_->SetJointMotor(j, 0.0, 0.0, body_->joint_friction()[j], dt_s, 0.0);
  }
  // Gripper servo: both fingers follow half the set-point width.
  gripper_servo_ = StepGripperServo(gripper_servo_, gripper_command_, dt_s);
  const double n = static_cast<double>(finger_joint_.size());
  for (int f : finger_joint_) {
    body_->SetJointMotor(f, gripper_servo_.setpoint_width_m / n,
                         gripper_servo_.setpoint_speed_m_s / n, gripper_command_.force_n, dt_s);
  }
}

RobotState SimRobot::State() const {
  RobotState s;
  s.q_rad = ArmPositions();
  s.qd_rad_s = ArmVelocities();
  s.tau_nm = tau_applied_;
  const robots::RobotModel::PoseTwist tip = model_.TipPoseAndTwist(s.q_rad, s.qd_rad_s);
  s.ee_pose = base_pose_ * tip.pose;
  s.ee_twist.head<3>() = base_pose_.linear() * tip.twist.head<3>();
  s.ee_twist.tail<3>() = base_pose_.linear() * tip.twist.tail<3>();
  const Eigen::VectorXd all = body_->JointPositions();
  for (int f : finger_joint_) s.gripper_width_m += all[f];
  s.gripper_setpoint_m = gripper_servo_.setpoint_width_m;
  s.safe_stop = safe_stop_;
  return s;
}

Eigen::Isometry3d SimRobot::LinkPose(const std::string& link) const {
  return body_->LinkPose(link);
}

}  // namespace sail::server
