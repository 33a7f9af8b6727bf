#include "sail/policy/action_encoding.h"

#include <cmath>

#include "sail/common/check.h"

namespace sail::policy {

void PackAction(const Eigen::Isometry3d& pose, double gripper_width_m, double* out) {
  const Eigen::Vector3d t = pose.translation();
  const Eigen::Matrix3d& r = pose.linear();
  out[0] = t.x(), out[1] = t.y(), out[2] = t.z();
  for (int k = 0; k < 3; ++k) out[3 + k] = r(k, 0);
  for (int k = 0; k < 3; ++k) out[6 + k] = r(k, 1);
  out[9] = gripper_width_m;
}

Eigen::Isometry3d UnpackPose(const double* a) {
  Eigen::Vector3d c0(a[3], a[4], a[5]), c1(a[6], a[7], a[8]);
  SAIL_THROW_UNLESS(c0.norm() > 1e-9 && std::isfinite(c0.norm()) && std::isfinite(c1.norm()),
                    "action has a degenerate rotation");
  c0.normalize();
  c1 = (c1 - c0.dot(c1) * c0);
  SAIL_THROW_UNLESS(c1.norm() > 1e-9, "action has a degenerate rotation");
  c1.normalize();
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear().col(0) = c0;
  p.linear().col(1) = c1;
  p.linear().col(2) = c0.cross(c1);
  p.translation() = Eigen::Vector3d(a[0], a[1], a[2]);
  return p;
}

bool HasDegenerateRotation(const double* a, double min_norm) {
  const Eigen::Vector3d c0(a[3], a[4], a[5]), c1(a[6], a[7], a[8]);
  const double n0 = c0.norm();
  if (!(n0 >= min_norm) || !std::isfinite(c1.norm())) return true;
  const Eigen::Vector3d u0 = c0 / n0;
  return !((c1 - u0.dot(c1) * u0).norm() >= min_norm);
}

}  // namespace sail::policy
