// Rigid-body model of a fixed-base arm: forward kinematics, geometric
// Jacobians, joint-space mass matrix, gravity and Coriolis torques.
//
// Units: metres, radians, kilograms, newtons, seconds. All poses and
// Jacobians are expressed in the frame of the model's base link.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sail/common/gravity.h"
#include "sail/robots/robot_description.h"
#include "sail/robots/urdf.h"

namespace sail::robots {

using Jacobian = Eigen::Matrix<double, 6, Eigen::Dynamic>;

struct JointLimits {
  Eigen::VectorXd lower_rad;  // position limits (m for prismatic joints)
  Eigen::VectorXd upper_rad;
  Eigen::VectorXd velocity_rad_s;  // |qd| bound
  Eigen::VectorXd effort_nm;       // |tau| bound
};

// The model of the chain base_link -> tip_link of a URDF tree. Its degrees of
// freedom are the movable joints on that chain, ordered base to tip. Links off
// the chain (gripper fingers) are lumped rigidly onto the chain link they hang
// from, at the zero position of their own joints, so mass properties match a
// simulation with the fingers closed (the fingers weigh grams).
//
// Not thread-safe: the solvers keep scratch buffers. Use one model per thread.
class RobotModel {
 public:
  // Throws sail::Error when a link is unknown or tip is not below base.
  RobotModel(const Urdf& urdf, const std::string& base_link, const std::string& tip_link);
  static RobotModel FromDescription(const RobotDescription& description);

  RobotModel(RobotModel&&) noexcept;
  RobotModel& operator=(RobotModel&&) noexcept;
  ~RobotModel();

  const std::string& name() const;
  const std::string& base_link() const;
  const std::string& tip_link() const;
  int dof() const;
  const std::vector<std::string>& joint_names() const;
  const JointLimits& limits() const;
  // Every link reachable from the base (the base included), in tree order.
  const std::vector<std::string>& link_names() const;
  bool HasLink(const std::string& link) const;

  // Gravity as seen in the base frame, m/s^2; default (0, 0,
  // -kStandardGravity_m_s2), a base upright in a world of standard gravity.
  void SetGravity(const Eigen::Vector3d& gravity_m_s2);
  const Eigen::Vector3d& gravity() const;

  // Pose of `link`'s frame in the base frame. Joints off the arm chain (the
  // fingers) are taken at zero. Precondition: q.size() == dof(), finite.
  Eigen::Isometry3d LinkPose(const Eigen::VectorXd& q, const std::string& link) const;
  Eigen::Isometry3d TipPose(const Eigen::VectorXd& q) const;

  // Geometric Jacobian of `link`'s frame origin, base-frame aligned: rows 0-2
  // map qd to the origin's linear velocity, rows 3-5 to the angular velocity.
  Jacobian LinkJacobian(const Eigen::VectorXd& q, const std::string& link) const;
  Jacobian TipJacobian(const Eigen::VectorXd& q) const;

  // The tip's pose and twist (TipPose(q) and TipJacobian(q) * qd: linear
  // velocity of the tip frame's origin, then angular velocity, base frame) in
  // one pass down the chain, without forming the Jacobian: what a robot's
  // state report needs every control period. Preconditions: q.size() ==
  // qd.size() == dof(), both finite.
  struct PoseTwist {
    Eigen::Isometry3d pose;
    Eigen::Matrix<double, 6, 1> twist;
  };
  PoseTwist TipPoseAndTwist(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) const;

  // M(q): symmetric positive definite, dof x dof.
  Eigen::MatrixXd MassMatrix(const Eigen::VectorXd& q) const;
  // g(q): the joint torques that hold the arm still against gravity.
  Eigen::VectorXd GravityTorques(const Eigen::VectorXd& q) const;
  // C(q, qd) qd: Coriolis and centrifugal torques.
  Eigen::VectorXd CoriolisTorques(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sail::robots
