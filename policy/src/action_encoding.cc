#include "sail/policy/action_encoding.h"

#include <algorithm>
#include <cmath>

#include "sail/common/check.h"

namespace sail::policy {

std::vector<double> GripperLevels(const Eigen::MatrixXd& actions, Eigen::Index arm) {
  const Eigen::Index col = arm * kActionDimsPerArm + kGripperIndex;
  SAIL_THROW_UNLESS(col < actions.cols(), "gripper levels: arm " << arm << " has no columns in "
                                                                 << actions.cols()
                                                                 << "-column actions");
  std::vector<double> levels;
  for (Eigen::Index t = 0; t < actions.rows(); ++t) {
    const double w = actions(t, col);
    const bool known = std::any_of(levels.begin(), levels.end(),
                                   [w](double l) { return std::abs(w - l) <= kGripperChange_m; });
    if (!known && std::isfinite(w)) levels.push_back(w);
  }
  std::sort(levels.begin(), levels.end());
  return levels;
}

double NearestGripperLevel(double width_m, const std::vector<double>& levels) {
  SAIL_THROW_UNLESS(!levels.empty(), "gripper levels: none to snap to");
  double best = levels.front();
  for (double l : levels)
    if (std::abs(width_m - l) < std::abs(width_m - best)) best = l;
  return best;
}

void PackAction(const Eigen::Isometry3d& pose, double gripper_width_m, double* out) {
  const Eigen::Vector3d t = pose.translation();
  const Eigen::Matrix3d& r = pose.linear();
  out[0] = t.x(), out[1] = t.y(), out[2] = t.z();
  for (int k = 0; k < 3; ++k) out[3 + k] = r(k, 0);
  for (int k = 0; k < 3; ++k) out[6 + k] = r(k, 1);
  out[9] = gripper_width_m;
}

Eigen::Isometry3d UnpackPose(const double* a) {
  SAIL_THROW_UNLESS(!HasDegenerateRotation(a, 1e-9), "action has a degenerate rotation");
  const Eigen::Vector3d c0 = Eigen::Vector3d(a[3], a[4], a[5]).normalized();
  const Eigen::Vector3d c1 = Eigen::Vector3d(a[6], a[7], a[8]);
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear().col(0) = c0;
  p.linear().col(1) = (c1 - c0.dot(c1) * c0).normalized();
  p.linear().col(2) = c0.cross(p.linear().col(1));
  p.translation() = Eigen::Vector3d(a[0], a[1], a[2]);
  return p;
}

bool HasDegenerateRotation(const double* a, double min_norm) {
  const Eigen::Vector3d c0(a[3], a[4], a[5]), c1(a[6], a[7], a[8]);
  const double n0 = c0.norm();
  if (!std::isfinite(n0) || !std::isfinite(c1.norm()) || !(n0 > min_norm)) return true;
  const Eigen::Vector3d u0 = c0 / n0;
  return !((c1 - u0.dot(c1) * u0).norm() > min_norm);
}

}  // namespace sail::policy
