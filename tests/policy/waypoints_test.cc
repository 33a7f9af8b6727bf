// AWE waypoints on analytic trajectories, DBSCAN on constructed point sets,
// motion-complexity labels and Aggregated Actions on hand-made sequences.
#include "sail/policy/waypoints.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "sail/common/check.h"

namespace sail::policy {
namespace {

// Samples every `step` metres along straight segments through `corners`.
Eigen::MatrixXd Polyline(const std::vector<Eigen::Vector3d>& corners, int samples_per_segment) {
  const int n = static_cast<int>(corners.size() - 1) * samples_per_segment + 1;
  Eigen::MatrixXd p(n, 3);
  int row = 0;
  for (size_t s = 0; s + 1 < corners.size(); ++s)
    for (int k = 0; k < samples_per_segment; ++k, ++row)
      p.row(row) =
          (corners[s] + (corners[s + 1] - corners[s]) * k / samples_per_segment).transpose();
  p.row(row) = corners.back().transpose();
  return p;
}

TEST(Awe, AStraightLineNeedsTwoWaypoints) {
  const Eigen::MatrixXd line = Polyline({{0, 0, 0}, {0.3, 0.2, 0.1}}, 50);
  EXPECT_EQ(AweWaypoints(line, 0.001), (std::vector<int>{0, 50}));
}

TEST(Awe, APolylineNeedsItsCorners) {
  const Eigen::MatrixXd p = Polyline({{0, 0, 0}, {0.2, 0, 0}, {0.2, 0.2, 0}, {0.2, 0.2, 0.2}}, 20);
  EXPECT_EQ(AweWaypoints(p, 0.002), (std::vector<int>{0, 20, 40, 60}));
  // A generous budget cuts corners: fewer waypoints.
  EXPECT_LT(AweWaypoints(p, 0.1).size(), 4u);
  EXPECT_THROW(AweWaypoints(p, 0.0), Error);
  EXPECT_THROW(AweWaypoints(Eigen::MatrixXd(3, 2), 0.01), Error);
}

TEST(Awe, PausesInTimeAreWaypointsEvenOnAStraightPath) {
  // Moving, standing still for 10 samples, moving on along the same line:
  // time-interpolation needs the pause's ends.
  Eigen::MatrixXd p(31, 3);
  for (int k = 0; k < 31; ++k) {
    const double x = k < 10 ? 0.01 * k : k < 20 ? 0.1 : 0.1 + 0.01 * (k - 20);
    p.row(k) << x, 0, 0;
  }
  const std::vector<int> w = AweWaypoints(p, 0.001);
  EXPECT_EQ(w, (std::vector<int>{0, 10, 20, 30}));
}

// The AWE baseline's labels: every step aims at the next corner, and a
// gripper change is a waypoint of its own.
TEST(Awe, WaypointActionsAimAtTheNextWaypoint) {
  const Eigen::MatrixXd p = Polyline({{0, 0, 0}, {0.2, 0, 0}, {0.2, 0.2, 0}}, 20);  // 41 steps
  Eigen::MatrixXd actions = Eigen::MatrixXd::Zero(p.rows(), 10);
  actions.leftCols(3) = p;
  for (Eigen::Index t = 0; t < p.rows(); ++t) actions(t, 3) = 0.01 * static_cast<double>(t);
  actions.col(9).setConstant(0.08);
  actions.col(9).tail(11).setZero();  // the gripper closes at step 30
  const Eigen::MatrixXd labels = AweWaypointActions(actions, 0.002);
  ASSERT_EQ(labels.rows(), actions.rows());
  ASSERT_EQ(labels.cols(), 10);
  // Waypoints 0, 20, 30 (gripper), 40: the whole row of the next one.
  for (Eigen::Index t = 0; t < 41; ++t) {
    const Eigen::Index target = t < 20 ? 20 : t < 30 ? 30 : 40;
    EXPECT_EQ(labels.row(t), actions.row(target)) << "step " << t;
  }
  // Two arms are labelled each with its own waypoints.
  Eigen::MatrixXd two(actions.rows(), 20);
  two << actions, actions.colwise().reverse();
  const Eigen::MatrixXd both = AweWaypointActions(two, 0.002);
  EXPECT_EQ(both.leftCols(10), labels);
  EXPECT_THROW(AweWaypointActions(Eigen::MatrixXd::Zero(5, 7), 0.01), Error);
  EXPECT_THROW(AweWaypointActions(actions, 0.0), Error);
}

TEST(Dbscan, FindsClustersAndNoise) {
  Eigen::MatrixXd x(9, 3);
  x << 0, 0, 0, 0.01, 0, 0, 0, 0.01, 0,             // cluster A
      1, 1, 1, 1.01, 1, 1, 1, 1.01, 1, 1, 1, 1.01,  // cluster B
      0.5, 0.5, 0.5,                                // noise
      3, 0, 0;                                      // noise
  const std::vector<int> c = Dbscan(x, 0.05, 3);
  EXPECT_EQ(c[0], c[1]);
  EXPECT_EQ(c[1], c[2]);
  EXPECT_EQ(c[3], c[4]);
  EXPECT_EQ(c[5], c[6]);
  EXPECT_NE(c[0], c[3]);
  EXPECT_GE(c[0], 0);
  EXPECT_GE(c[3], 0);
  EXPECT_EQ(c[7], -1);
  EXPECT_EQ(c[8], -1);
  // A chain of points each within eps of the next is one cluster.
  Eigen::MatrixXd chain(6, 3);
  for (int k = 0; k < 6; ++k) chain.row(k) << 0.04 * k, 0, 0;
  const std::vector<int> one = Dbscan(chain, 0.05, 2);
  for (int k = 0; k < 6; ++k) EXPECT_EQ(one[k], 0);
  // minPts above every neighbourhood: all noise.
  for (int v : Dbscan(chain, 0.05, 4)) EXPECT_EQ(v, -1);
}

TEST(MotionLabels, TheFiddlyPartOfAReachIsCritical) {
  // A long straight reach (few waypoints, far apart), then small zig-zag
  // corrections near the goal (many waypoints close together).
  std::vector<Eigen::Vector3d> corners{{0, 0, 0.4}, {0.4, 0, 0.1}};
  for (int k = 0; k < 6; ++k)
    corners.push_back({0.4 + (k % 2 ? 0.01 : -0.01), 0.005 * k, 0.1 - 0.01 * k});
  const Eigen::MatrixXd p = Polyline(corners, 10);
  const Eigen::VectorXd s = MotionCriticalLabels(p, {0.002, 0.03, 3});
  ASSERT_EQ(s.size(), p.rows());
  EXPECT_EQ(s.head(5).sum(), 0.0);    // the reach is not critical
  EXPECT_EQ(s.tail(20).sum(), 20.0);  // the corrections are
}

TEST(AggregateActions, MergesSmallAlignedDeltas) {
  Eigen::MatrixXd a(6, 3);
  a << 0.0001, 0, 0,  //
      0.0001, 0, 0,   //
      0.0001, 0, 0,   //
      0.0001, 0, 0,   // merged so far: 0.0004
      0.0002, 0, 0,   // 0.0006 > 0.0005 after this one
      0, 0.0001, 0;   // turns: a new action
  std::vector<int> n;
  const Eigen::MatrixXd m = AggregateActions(a, 0.0005, 0.25, &n);
  ASSERT_EQ(m.rows(), 2);
  EXPECT_NEAR(m(0, 0), 0.0006, 1e-12);
  EXPECT_NEAR(m(1, 1), 0.0001, 1e-12);
  EXPECT_EQ(n, (std::vector<int>{5, 1}));
  // A long delta is never merged with the next.
  Eigen::MatrixXd big(2, 3);
  big << 0.01, 0, 0, 0.01, 0, 0;
  EXPECT_EQ(AggregateActions(big, 0.0005, 0.25).rows(), 2);
}

// Aggregated Actions labels: slow aligned steps merge, a turn or a gripper
// change starts a new merged action, and accumulating the labels from the
// first position gives back the commanded positions at the merged ends.
TEST(AggregateActions, LabelsMergeSlowStepsAndKeepGripperChanges) {
  // 0.1 mm steps along x for 10 steps, a 5 mm step, then along y; the
  // gripper closes at step 14.
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(20, 10);
  Eigen::Vector3d p(0.3, 0, 0.2);
  for (int t = 0; t < 20; ++t) {
    a.block<1, 3>(t, 0) = p.transpose();
    a(t, 3) = 1.0;  // rotation columns carried along
    a(t, 9) = t >= 14 ? 0.0 : 0.08;
    p += t < 10    ? Eigen::Vector3d(0.0001, 0, 0)
         : t == 10 ? Eigen::Vector3d(0.005, 0, 0)
                   : Eigen::Vector3d(0, 0.0001, 0);
  }
  Eigen::MatrixXd labels;
  const std::vector<int> starts =
      AggregatedActionLabels(a, kAggregateMaxNorm_m, kAggregateMinCosine, &labels);
  ASSERT_EQ(static_cast<Eigen::Index>(starts.size()), labels.rows());
  EXPECT_EQ(starts.front(), 0);
  EXPECT_LT(starts.size(), 19u) << "slow aligned steps are merged";
  EXPECT_GT(starts.size(), 3u);
  for (size_t j = 1; j < starts.size(); ++j) EXPECT_GT(starts[j], starts[j - 1]);
  // The gripper change starts a merged action of its own.
  EXPECT_NE(std::find(starts.begin(), starts.end(), 13), starts.end());
  // No merged displacement beyond the budget plus one step.
  for (Eigen::Index j = 0; j < labels.rows(); ++j)
    EXPECT_LE((labels.block<1, 3>(j, 0).norm()), kAggregateMaxNorm_m + 0.005 + 1e-12);
  // Accumulated from the first commanded position: the commanded position at
  // the end of each merged action, and its gripper.
  const Eigen::MatrixXd abs = AccumulateAggregatedActions(labels, a.block<1, 3>(0, 0).transpose());
  for (size_t j = 0; j < starts.size(); ++j) {
    const int end = j + 1 < starts.size() ? starts[j + 1] : 19;
    const Eigen::Index row = static_cast<Eigen::Index>(j);
    EXPECT_LT(((abs.block<1, 3>(row, 0) - a.block<1, 3>(end, 0)).norm()), 1e-12) << "action " << j;
    EXPECT_EQ(abs(row, 9), a(end, 9));
    EXPECT_EQ(abs(row, 3), 1.0);
  }
  EXPECT_THROW(AccumulateAggregatedActions(labels, Eigen::VectorXd::Zero(6)), Error);
  EXPECT_THROW(AggregatedActionLabels(Eigen::MatrixXd::Zero(4, 7), 0.001, 0.25, &labels), Error);
}

}  // namespace
}  // namespace sail::policy
