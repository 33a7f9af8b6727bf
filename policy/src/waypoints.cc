#include "sail/policy/waypoints.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "sail/common/check.h"
#include "sail/policy/action_encoding.h"

namespace sail::policy {
namespace {

// Largest distance of samples i..j from the line interpolated in time between
// samples i and j; stops early once above `budget`.
double SegmentError(const Eigen::MatrixXd& p, int i, int j, double budget) {
  double worst = 0.0;
  for (int k = i + 1; k < j; ++k) {
    const double s = static_cast<double>(k - i) / (j - i);
    const Eigen::VectorXd on_line = (1 - s) * p.row(i) + s * p.row(j);
    worst = std::max(worst, (p.row(k).transpose() - on_line).norm());
    if (worst > budget) break;
  }
  return worst;
}

}  // namespace

std::vector<int> AweWaypoints(const Eigen::MatrixXd& p, double max_error_m) {
  SAIL_THROW_UNLESS(
      p.rows() >= 1 && p.cols() == 3 && p.allFinite(),
      "AWE needs a finite N x 3 trajectory (got " << p.rows() << " x " << p.cols() << ")");
  SAIL_THROW_UNLESS(max_error_m > 0, "AWE error budget must be > 0");
  const int n = static_cast<int>(p.rows());
  if (n == 1) return {0};
  // cost[j]: fewest waypoints covering samples 0..j with j a waypoint.
  std::vector<int> cost(static_cast<size_t>(n), std::numeric_limits<int>::max()),
      from(static_cast<size_t>(n), -1);
  cost[0] = 1;
  for (int j = 1; j < n; ++j)
    for (int i = j - 1; i >= 0; --i) {
      if (cost[static_cast<size_t>(i)] + 1 >= cost[static_cast<size_t>(j)]) continue;
      if (SegmentError(p, i, j, max_error_m) <= max_error_m) {
        cost[static_cast<size_t>(j)] = cost[static_cast<size_t>(i)] + 1;
        from[static_cast<size_t>(j)] = i;
      }
    }
  std::vector<int> out;
  for (int k = n - 1; k >= 0; k = from[static_cast<size_t>(k)]) out.push_back(k);
  std::reverse(out.begin(), out.end());
  return out;
}

std::vector<int> Dbscan(const Eigen::MatrixXd& x, double eps, int min_points) {
  SAIL_THROW_UNLESS(eps > 0 && min_points >= 1, "DBSCAN needs eps > 0 and min_points >= 1");
  const int m = static_cast<int>(x.rows());
  auto neighbours = [&](int i) {
    std::vector<int> out;
    for (int j = 0; j < m; ++j)
      if ((x.row(i) - x.row(j)).norm() <= eps) out.push_back(j);
    return out;
  };
  constexpr int kUnvisited = -2, kNoise = -1;
  std::vector<int> label(static_cast<size_t>(m), kUnvisited);
  int cluster = 0;
  for (int i = 0; i < m; ++i) {
    if (label[static_cast<size_t>(i)] != kUnvisited) continue;
    std::vector<int> seeds = neighbours(i);
    if (static_cast<int>(seeds.size()) < min_points) {
      label[static_cast<size_t>(i)] = kNoise;
      continue;
    }
    // Grow the cluster from the core point i.
    label[static_cast<size_t>(i)] = cluster;
    for (size_t s = 0; s < seeds.size(); ++s) {
      const int q = seeds[s];
      int& lq = label[static_cast<size_t>(q)];
      if (lq == kNoise) lq = cluster;  // a border point
      if (lq != kUnvisited) continue;
      lq = cluster;
      const std::vector<int> more = neighbours(q);
      if (static_cast<int>(more.size()) >= min_points)
        seeds.insert(seeds.end(), more.begin(), more.end());
    }
    ++cluster;
  }
  return label;
}

Eigen::VectorXd MotionCriticalLabels(const Eigen::MatrixXd& positions, const MotionLabelConfig& c) {
  const std::vector<int> w = AweWaypoints(positions, c.awe_error_m);
  Eigen::MatrixXd points(static_cast<Eigen::Index>(w.size()), 3);
  for (size_t k = 0; k < w.size(); ++k)
    points.row(static_cast<Eigen::Index>(k)) = positions.row(w[k]);
  const std::vector<int> cluster = Dbscan(points, c.cluster_eps_m, c.cluster_min_points);
  // Steps between two clustered waypoints are critical.
  Eigen::VectorXd s = Eigen::VectorXd::Zero(positions.rows());
  for (size_t k = 0; k + 1 < w.size(); ++k)
    if (cluster[k] >= 0 && cluster[k + 1] >= 0) s.segment(w[k], w[k + 1] - w[k] + 1).setOnes();
  return s;
}

Eigen::MatrixXd AweWaypointActions(const Eigen::MatrixXd& actions, double max_error_m) {
  constexpr Eigen::Index kArmCols = kActionDimsPerArm;
  SAIL_THROW_UNLESS(actions.cols() > 0 && actions.cols() % kArmCols == 0,
                    "AWE labels need 10 action columns per arm, got " << actions.cols());
  SAIL_THROW_UNLESS(actions.rows() >= 1, "AWE labels need at least one action");
  const Eigen::Index n = actions.rows();
  Eigen::MatrixXd out(n, actions.cols());
  for (Eigen::Index arm = 0; arm * kArmCols < actions.cols(); ++arm) {
    const Eigen::Index c0 = arm * kArmCols;
    // Waypoints: AWE on the positions, and every gripper change.
    std::vector<int> w = AweWaypoints(actions.middleCols(c0, 3), max_error_m);
    for (Eigen::Index t = 1; t < n; ++t)
      if (GripperChangesAt(actions, arm, t)) w.push_back(static_cast<int>(t));
    std::sort(w.begin(), w.end());
    w.erase(std::unique(w.begin(), w.end()), w.end());
    // Each step aims at the first waypoint after it.
    size_t next = 0;
    for (Eigen::Index t = 0; t < n; ++t) {
      while (next < w.size() && w[next] <= t) ++next;
      const Eigen::Index target = next < w.size() ? w[next] : n - 1;
      out.block(t, c0, 1, kArmCols) = actions.block(target, c0, 1, kArmCols);
    }
  }
  return out;
}

Eigen::MatrixXd AggregateActions(const Eigen::MatrixXd& a, double max_norm_m, double min_cosine,
                                 std::vector<int>* counts) {
  SAIL_THROW_UNLESS(a.rows() >= 1 && a.allFinite(), "AggregateActions needs finite deltas");
  std::vector<Eigen::VectorXd> out;
  std::vector<int> n;
  Eigen::VectorXd curr = a.row(0).transpose();
  int held = 1;
  for (Eigen::Index k = 1; k < a.rows(); ++k) {
    const Eigen::VectorXd next = a.row(k).transpose();
    const double norms = curr.norm() * next.norm();
    const double cosine = norms > 0 ? curr.dot(next) / norms : 1.0;
    // Start a new merged action once the merged one is long enough or turns.
    if (curr.norm() > max_norm_m || cosine < min_cosine) {
      out.push_back(curr);
      n.push_back(held);
      curr = next;
      held = 1;
    } else {
      curr += next;
      ++held;
    }
  }
  out.push_back(curr);
  n.push_back(held);
  Eigen::MatrixXd m(static_cast<Eigen::Index>(out.size()), a.cols());
  for (size_t k = 0; k < out.size(); ++k) m.row(static_cast<Eigen::Index>(k)) = out[k].transpose();
  if (counts) *counts = n;
  return m;
}

std::vector<int> AggregatedActionLabels(const Eigen::MatrixXd& actions, double max_norm_m,
                                        double min_cosine, Eigen::MatrixXd* labels) {
  constexpr Eigen::Index kArm = kActionDimsPerArm;
  SAIL_THROW_UNLESS(actions.rows() >= 1 && actions.cols() > 0 && actions.cols() % kArm == 0,
                    "aggregated labels need 10 action columns per arm, got " << actions.cols());
  const Eigen::Index n = actions.rows(), arms = actions.cols() / kArm;
  // Step-to-step displacements of every arm's commanded position.
  Eigen::MatrixXd deltas(std::max<Eigen::Index>(n - 1, 0), 3 * arms);
  for (Eigen::Index t = 0; t + 1 < n; ++t)
    for (Eigen::Index a = 0; a < arms; ++a)
      deltas.block(t, 3 * a, 1, 3) =
          actions.block(t + 1, a * kArm, 1, 3) - actions.block(t, a * kArm, 1, 3);
  // Pieces between gripper changes, each merged on its own.
  std::vector<int> starts, counts;
  Eigen::Index piece = 0;
  for (Eigen::Index t = 0; t <= deltas.rows(); ++t) {
    bool change = t == deltas.rows();
    for (Eigen::Index a = 0; !change && t > piece && a < arms; ++a)
      change = GripperChangesAt(actions, a, t + 1);
    if (!change) continue;
    if (t > piece) {
      std::vector<int> c;
      AggregateActions(deltas.middleRows(piece, t - piece), max_norm_m, min_cosine, &c);
      int at = static_cast<int>(piece);
      for (int k : c) {
        starts.push_back(at);
        counts.push_back(k);
        at += k;
      }
    }
    piece = t;
  }
  if (starts.empty()) {  // a single sample: one action that stays put
    starts.push_back(0);
    counts.push_back(0);
  }
  // Labels: the merged displacement, rotation and gripper at the end.
  labels->resize(static_cast<Eigen::Index>(starts.size()), actions.cols());
  for (size_t j = 0; j < starts.size(); ++j) {
    const Eigen::Index s = starts[j], e = s + counts[j], row = static_cast<Eigen::Index>(j);
    labels->row(row) = actions.row(e);
    for (Eigen::Index a = 0; a < arms; ++a)
      labels->block(row, a * kArm, 1, 3) =
          actions.block(e, a * kArm, 1, 3) - actions.block(s, a * kArm, 1, 3);
  }
  return starts;
}

Eigen::MatrixXd AccumulateAggregatedActions(const Eigen::MatrixXd& labels,
                                            const Eigen::VectorXd& start_positions) {
  constexpr Eigen::Index kArm = kActionDimsPerArm;
  SAIL_THROW_UNLESS(
      labels.cols() % kArm == 0 && start_positions.size() == 3 * (labels.cols() / kArm),
      "aggregated actions: " << labels.cols() << " columns need " << 3 * (labels.cols() / kArm)
                             << " start positions, got " << start_positions.size());
  Eigen::MatrixXd out = labels;
  for (Eigen::Index a = 0; a * kArm < labels.cols(); ++a) {
    Eigen::Vector3d p = start_positions.segment<3>(3 * a);
    for (Eigen::Index j = 0; j < labels.rows(); ++j) {
      p += labels.block(j, a * kArm, 1, 3).transpose();
      out.block(j, a * kArm, 1, 3) = p.transpose();
    }
  }
  return out;
}

}  // namespace sail::policy
