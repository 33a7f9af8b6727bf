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

// The paper's constants for Aggregated Actions (appendix, "Aggregate
// Actions"): merge while the merged displacement is at most 0.05 cm and the
// next one points the same way.
constexpr double kAggregateMaxNorm_m = 0.0005;
constexpr double kAggregateMinCosine = 0.25;

// The Aggregated Actions baseline's labels for a demo's commanded actions
// (N x 10 per arm): the step-to-step displacements of the commanded
// positions (all arms together) merged by AggregateActions, a new merged
// action starting at every gripper change. Returns the first step of each
// merged action (0, increasing) and writes its label to `labels` (one row
// per merged action): per arm the merged displacement (3, m), then the 6-D
// rotation and gripper command at the step where it ends.
std::vector<int> AggregatedActionLabels(const Eigen::MatrixXd& actions, double max_norm_m,
                                        double min_cosine, Eigen::MatrixXd* labels);

// The absolute actions a chunk of aggregated labels stands for: each arm's
// position starts at `start_positions` (3 per arm, the target in effect when
// the chunk was observed) and moves by the displacements in turn; rotation
// and gripper are taken as they are.
Eigen::MatrixXd AccumulateAggregatedActions(const Eigen::MatrixXd& labels,
                                            const Eigen::VectorXd& start_positions);

}  // namespace sail::policy
