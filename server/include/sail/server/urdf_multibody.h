// A URDF robot as a Bullet btMultiBody (double precision): fixed base, one
// multibody link per movable joint, links attached by fixed joints merged
// into their parent body, collision shapes from the URDF's primitives.
//
// Joints are torque-controlled: no motors, no implicit damping. Units: SI.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sail/robots/urdf.h"

class btMultiBody;
class btMultiBodyDynamicsWorld;
class btMultiBodyLinkCollider;

namespace sail::server {

struct UrdfMultibodyOptions {
  Eigen::Isometry3d base_pose = Eigen::Isometry3d::Identity();  // base link in world
  double collision_margin_m = 0.001;  // small margins: Bullet's 4 cm default launches small objects
  bool self_collision = false;
  bool joint_limits = true;       // enforce the URDF position limits with limit constraints
  double contact_friction = 0.5;  // of every link collider (Bullet's default)
  // The fixed base's collider as a static object: it never collides with
  // other static bodies (the table it stands on), which cost contacts every
  // tick and move nothing. For fixtures; robots keep theirs as they were.
  bool static_base = false;
};

class UrdfMultibody {
 public:
  // Adds the robot to `world`; it is removed again on destruction. `world`
  // must outlive this object.
  UrdfMultibody(const robots::Urdf& urdf, btMultiBodyDynamicsWorld* world,
                const UrdfMultibodyOptions& options = {});
  ~UrdfMultibody();
  UrdfMultibody(const UrdfMultibody&) = delete;
  UrdfMultibody& operator=(const UrdfMultibody&) = delete;

  // Movable joints, in URDF tree (depth-first) order.
  int num_joints() const;
  const std::vector<std::string>& joint_names() const;
  // Index of `joint` in joint_names(); throws sail::Error when unknown.
  int JointIndex(const std::string& joint) const;

  // Teleports the joints (velocities set to zero) and updates link poses.
  void SetJointPositions(const Eigen::VectorXd& q);
  Eigen::VectorXd JointPositions() const;
  Eigen::VectorXd JointVelocities() const;
  // Adds torques (forces for prismatic joints) for the next step only.
  void AddJointTorques(const Eigen::VectorXd& tau);

  // Drives `joint` with Bullet's implicit joint motor (solved with the
  // contacts, so stiff position holds stay stable at 1 ms): it pulls towards
  // target_q / target_qd with at most max_effort (N or N m) per step of dt_s.
  // Used for grippers, whose real controllers are position/force servos.
  // position_gain = 0 makes a pure velocity motor: with target_qd = 0 it is
  // Coulomb joint friction of max_effort.
  void SetJointMotor(int joint, double target_q, double target_qd, double max_effort, double dt_s,
                     double position_gain = 1.0);

  // Couples two prismatic/revolute joints so that q_b = q_a, as a gear or
  // rack couples a parallel gripper's fingers (Bullet's gear constraint,
  // solved with the contacts, at most max_effort per step of dt_s).
  void CoupleJoints(int joint_a, int joint_b, double max_effort, double dt_s);

  // URDF <dynamics> of each movable joint (0 where absent).
  const Eigen::VectorXd& joint_damping() const;
  const Eigen::VectorXd& joint_friction() const;

  // World pose of any URDF link's frame, from the last step or set.
  Eigen::Isometry3d LinkPose(const std::string& link) const;

  btMultiBody* multibody();
  // The collider of the body `link` belongs to (links on fixed joints share
  // their parent's); nullptr when that body has no collision geometry.
  // Throws sail::Error for an unknown link.
  btMultiBodyLinkCollider* LinkCollider(const std::string& link);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sail::server
