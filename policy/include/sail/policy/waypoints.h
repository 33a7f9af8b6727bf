// Offline analysis of demonstrations for SAIL's adaptive speed and for the
// AWE and Aggregated Actions baselines (paper appendix "Adaptive Speed
// Modulation", algorithms "Identify Critical Actions via Motion Complexity"
// and "Aggregate Actions"). Positions in metres; no LibTorch in here.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace sail::policy {

// Automatic waypoint extraction (Shi et al. 2023, AWE): the fewest samples
// of the 3-D trajectory `positions` (N x 3, one row per time step) such that
// linear interpolation in time between consecutive chosen samples stays
// within `max_error_m` of every sample. Dynamic programming over segment
// end points; the first and last samples are always waypoints. Returns
// sample indices, increasing.
std::vector<int> AweWaypoints(const Eigen::MatrixXd& positions, double max_error_m);

// The AWE baseline's action labels: per arm (blocks of 10 columns: position,
// 6-D rotation, gripper width), the AWE waypoints of the commanded positions
// within max_error_m, plus every step where the gripper command changes (by
// more than 5 mm); each step's action becomes that arm's action at its next
// waypoint after the step (the last step keeps its own). Same shape as
// `actions`.
Eigen::MatrixXd AweWaypointActions(const Eigen::MatrixXd& actions, double max_error_m);

// DBSCAN (Ester et al. 1996) on points (M x d): a point with at least
// min_points points (itself included) within eps is a core point; clusters
// are the core points reachable from each other plus their neighbours.
// Returns a cluster id per point (0, 1, ...) or -1 for noise.
std::vector<int> Dbscan(const Eigen::MatrixXd& points, double eps, int min_points);

struct MotionLabelConfig {
  double awe_error_m = 0.005;   // AWE error budget tau
  double cluster_eps_m = 0.02;  // DBSCAN eps
  int cluster_min_points = 3;   // DBSCAN minPts
};

// Critical-action flags per time step (0/1, N values): AWE waypoints of the
// trajectory, DBSCAN on the waypoints, then every step between two
// consecutive waypoints that are both in clusters is critical.
Eigen::VectorXd MotionCriticalLabels(const Eigen::MatrixXd& positions,
                                     const MotionLabelConfig& config);

// Aggregated Actions baseline: consecutive delta actions (rows of `deltas`)
// are merged while the merged one stays within max_norm_m and each new delta
// points the same way (cosine similarity with the merged one >= min_cosine).
// The paper's constants: 0.05 cm and 0.25. Returns the merged deltas and,
// per merged delta, how many inputs it holds (sum = input rows).
Eigen::MatrixXd AggregateActions(const Eigen::MatrixXd& deltas, double max_norm_m,
                                 double min_cosine, std::vector<int>* counts = nullptr);

}  // namespace sail::policy
