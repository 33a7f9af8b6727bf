#include "sail/client/guidance.h"

#include <algorithm>
#include <cmath>

#include "sail/common/check.h"

namespace sail::client {

TrackingError PoseError(const Eigen::Isometry3d& desired, const Eigen::Isometry3d& current) {
  TrackingError e;
  e.pos_m = (desired.translation() - current.translation()).norm();
  const Eigen::Matrix3d delta = desired.linear().transpose() * current.linear();
  e.rot_rad = std::acos(std::clamp((delta.trace() - 1.0) / 2.0, -1.0, 1.0));
  return e;
}

double GuidanceWeight(const GuidanceConfig& c, const std::vector<TrackingError>& errors,
                      bool have_condition) {
  SAIL_THROW_UNLESS(c.weight >= 0 && c.max_pos_m >= 0 && c.max_rot_rad >= 0,
                    "guidance: weight and error bounds must be >= 0");
  if (c.weight == 0.0 || !have_condition) return 0.0;
  if (!c.error_adaptive) return c.weight;
  for (const TrackingError& e : errors)
    if (!(e.pos_m <= c.max_pos_m) || !(e.rot_rad <= c.max_rot_rad)) return 0.0;
  return c.weight;
}

}  // namespace sail::client
