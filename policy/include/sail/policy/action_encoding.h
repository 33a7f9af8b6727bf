// How a policy action encodes a tool target, per arm: position (3, m), the
// first two columns of the rotation matrix (6, Zhou et al.'s continuous 6-D
// rotation), gripper width command (1, m). Demonstrations record actions in
// this layout and the runtime decodes them into controller targets.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace sail::policy {

constexpr int kActionDimsPerArm = 10;
constexpr int kGripperIndex = 9;  // within an arm's slice

// Writes one arm's 10 values to out[0..9].
void PackAction(const Eigen::Isometry3d& pose, double gripper_width_m, double* out);
// Re-orthonormalises the 6-D rotation (Gram-Schmidt), so any 10 finite numbers
// with a non-degenerate rotation give a pose. Throws sail::Error otherwise.
Eigen::Isometry3d UnpackPose(const double* action);

}  // namespace sail::policy
