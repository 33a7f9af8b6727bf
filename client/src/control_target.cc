#include "sail/client/control_target.h"

#include <algorithm>

namespace sail::client {

controller::OscTarget ToBaseFrame(const Eigen::Isometry3d& base, const ControlTarget& target) {
  controller::OscTarget local;
  local.pose = base.inverse() * target.pose;
  local.twist.head<3>() = base.linear().transpose() * target.twist.head<3>();
  local.twist.tail<3>() = base.linear().transpose() * target.twist.tail<3>();
  return local;
}

controller::GripperTarget WithinGripperLimits(const controller::GripperTarget& g,
                                              const robots::GripperDescription& gripper) {
  if (gripper.joints.empty()) return g;
  controller::GripperTarget out = g;
  out.width_m = std::clamp(g.width_m, 0.0, gripper.max_width_m);
  out.speed_m_s = std::clamp(g.speed_m_s, 0.0, gripper.max_speed_m_s);
  out.force_n = std::clamp(g.force_n, 0.0, gripper.max_force_n);
  return out;
}

ArmCommand ControlStep(controller::OperationalSpaceController& osc, const Eigen::Isometry3d& base,
                       const Eigen::VectorXd& q_rad, const Eigen::VectorXd& qd_rad_s,
                       const ControlTarget& target, const robots::GripperDescription& gripper,
                       double dt_s) {
  return {osc.Compute(q_rad, qd_rad_s, ToBaseFrame(base, target), dt_s),
          WithinGripperLimits(target.gripper, gripper)};
}

}  // namespace sail::client
