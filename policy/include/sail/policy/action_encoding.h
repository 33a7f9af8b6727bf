// How a policy action encodes a tool target, per arm: position (3, m), the
// first two columns of the rotation matrix (6, Zhou et al.'s continuous 6-D
// rotation), gripper width command (1, m). Demonstrations record actions in
// this layout and the runtime decodes them into controller targets.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <vector>

namespace sail::policy {

constexpr int kActionDimsPerArm = 10;
constexpr int kGripperIndex = 9;  // within an arm's slice

// A commanded gripper width that moves by more than this between two steps
// opens or closes the gripper (an event for labels and waypoints), metres.
constexpr double kGripperChange_m = 0.005;

// Whether arm `arm`'s gripper command changes between rows t - 1 and t of
// `actions` (rows: steps; kActionDimsPerArm columns per arm). Precondition:
// 1 <= t < rows, the arm's columns exist.
inline bool GripperChangesAt(const Eigen::MatrixXd& actions, Eigen::Index arm, Eigen::Index t) {
  const Eigen::Index col = arm * kActionDimsPerArm + kGripperIndex;
  return std::abs(actions(t, col) - actions(t - 1, col)) > kGripperChange_m;
}

// The distinct gripper widths commanded to arm `arm` in `actions`, ascending
// (a value within kGripperChange_m of a level already found is that level).
// Demos command a few widths: closed, open, and task-specific ones such as a
// pre-shape before a rim grasp.
std::vector<double> GripperLevels(const Eigen::MatrixXd& actions, Eigen::Index arm);
// The level nearest to `width_m`. Precondition: `levels` is not empty.
double NearestGripperLevel(double width_m, const std::vector<double>& levels);

// Writes one arm's 10 values to out[0..9].
void PackAction(const Eigen::Isometry3d& pose, double gripper_width_m, double* out);
// Re-orthonormalises the 6-D rotation (Gram-Schmidt), so any 10 finite numbers
// with a non-degenerate rotation give a pose. Throws sail::Error otherwise.
Eigen::Isometry3d UnpackPose(const double* action);
// Whether an arm's 6-D rotation is too degenerate to mean an orientation:
// not finite, its first column no longer than `min_norm`, or its second
// column's part orthogonal to the first no longer than that (demonstrations hold unit,
// orthogonal columns; Gram-Schmidt turns a shrunken pair into an arbitrary
// orientation).
bool HasDegenerateRotation(const double* action, double min_norm = 0.5);

}  // namespace sail::policy
