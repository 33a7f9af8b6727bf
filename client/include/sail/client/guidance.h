// Error-adaptive guidance (paper Sec. 4.1, appendix algorithm "Error Adaptive
// Guidance"): the next chunk is guided towards the tail of the previous plan
// only while the arm tracks its target well; a large tracking error means
// the robot is off the states the condition assumed, and guidance is off.
#pragma once

#include <vector>

#include <Eigen/Geometry>

namespace sail::client {

struct TrackingError {
  double pos_m = 0.0;
  double rot_rad = 0.0;  // geodesic angle between the two orientations
};

// e_pos = |a_pos - x_pos|, e_ori = arccos((tr(R_a^T R_x) - 1) / 2).
TrackingError PoseError(const Eigen::Isometry3d& desired, const Eigen::Isometry3d& current);

struct GuidanceConfig {
  double weight = 1.0;      // w when guiding (the paper's CFG weight); 0 disables guidance
  double max_pos_m = 0.02;  // tracking-error bounds (paper defaults)
  double max_rot_rad = 0.05;
  bool error_adaptive = true;  // false: guide whenever a condition exists (plain CFG)
};

// The weight for the next inference: config.weight when a full condition
// exists and (unless error_adaptive is off) every arm's error is within both
// bounds, else 0 (unconditional).
double GuidanceWeight(const GuidanceConfig& config, const std::vector<TrackingError>& errors,
                      bool have_condition);

}  // namespace sail::client
