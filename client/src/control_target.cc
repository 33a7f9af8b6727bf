#include "sail/client/control_target.h"

namespace sail::client {

controller::OscTarget ToBaseFrame(const Eigen::Isometry3d& base, const ControlTarget& target) {
  controller::OscTarget local;
  local.pose = base.inverse() * target.pose;
  local.twist.head<3>() = base.linear().transpose() * target.twist.head<3>();
  local.twist.tail<3>() = base.linear().transpose() * target.twist.tail<3>();
  return local;
}

ArmCommand ControlStep(controller::OperationalSpaceController& osc, const Eigen::Isometry3d& base,
                       const Eigen::VectorXd& q_rad, const Eigen::VectorXd& qd_rad_s,
                       const ControlTarget& target, double dt_s) {
  return {osc.Compute(q_rad, qd_rad_s, ToBaseFrame(base, target), dt_s), target.gripper};
}

}  // namespace sail::client
