#include "sail/client/speed_modulation.h"

#include <algorithm>
#include <cmath>

#include "sail/common/check.h"
#include "sail/controller/gripper.h"
#include "sail/policy/action_encoding.h"

namespace sail::client {

std::vector<bool> CriticalFlags(CriticalSource source, const Eigen::MatrixXd& actions,
                                const Eigen::VectorXd& p, const std::vector<double>& open_m) {
  const Eigen::Index n = actions.rows();
  std::vector<bool> flags(static_cast<size_t>(n), false);
  switch (source) {
    case CriticalSource::kNone:
      break;
    case CriticalSource::kHead:
      SAIL_THROW_UNLESS(p.size() == n, "critical flags from the head need "
                                           << n << " probabilities (the policy has " << p.size()
                                           << "; was it trained with a head?)");
      for (Eigen::Index j = 0; j < n; ++j) flags[static_cast<size_t>(j)] = p[j] > 0.5;
      break;
    case CriticalSource::kGripperEvent: {
      const int arms = static_cast<int>(open_m.size());
      SAIL_THROW_UNLESS(actions.cols() == policy::kActionDimsPerArm * arms,
                        "gripper-event flags: one open width per arm");
      bool event = false;
      for (int i = 0; i < arms && !event; ++i) {
        const Eigen::Index col = policy::kActionDimsPerArm * i + policy::kGripperIndex;
        const Eigen::VectorXd w = actions.col(col);
        event = controller::HasGripperEvent(std::vector<double>(w.data(), w.data() + w.size()),
                                            open_m[static_cast<size_t>(i)] / 2);
      }
      if (event) flags.assign(flags.size(), true);
      break;
    }
  }
  return flags;
}

Eigen::VectorXd SpeedFactors(const SpeedConfig& c, const std::vector<bool>& flags) {
  SAIL_THROW_UNLESS(c.c_fast > 0 && c.c_slow > 0, "speed factors must be > 0 (c_fast "
                                                      << c.c_fast << ", c_slow " << c.c_slow
                                                      << ")");
  Eigen::VectorXd out(static_cast<Eigen::Index>(flags.size()));
  for (size_t j = 0; j < flags.size(); ++j)
    out[static_cast<Eigen::Index>(j)] = flags[j] ? c.c_slow : c.c_fast;
  return out;
}

namespace {

// The shortest time in which a target may move from `a` to `b` under the
// bounds (0: unbounded).
double ShortestMove(const SpeedConfig& c, const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  double t_s = 0.0;
  if (c.max_tool_speed_m_s > 0)
    t_s = (b.translation() - a.translation()).norm() / c.max_tool_speed_m_s;
  if (c.max_tool_angular_speed_rad_s > 0) {
    const double angle_rad = Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
    t_s = std::max(t_s, angle_rad / c.max_tool_angular_speed_rad_s);
  }
  return t_s;
}

}  // namespace

int BoundIntervalsByToolSpeed(const SpeedConfig& c, const Eigen::MatrixXd& actions,
                              const std::vector<Eigen::Isometry3d>& start_poses,
                              std::vector<double>* intervals_s, double* first_interval_s) {
  SAIL_THROW_UNLESS(
      c.max_tool_speed_m_s >= 0 && c.max_tool_angular_speed_rad_s >= 0 &&
          std::isfinite(c.max_tool_speed_m_s) && std::isfinite(c.max_tool_angular_speed_rad_s),
      "tool speed bounds must be finite and >= 0 (0: unbounded), got "
          << c.max_tool_speed_m_s << " m/s and " << c.max_tool_angular_speed_rad_s << " rad/s");
  if (c.max_tool_speed_m_s == 0 && c.max_tool_angular_speed_rad_s == 0) return 0;
  const Eigen::Index n = actions.rows();
  const int arms = static_cast<int>(start_poses.size());
  SAIL_THROW_UNLESS(arms >= 1 && actions.cols() == policy::kActionDimsPerArm * arms,
                    "tool speed bound: " << actions.cols() << " action values for " << arms
                                         << " arm(s) (10 per arm)");
  SAIL_THROW_UNLESS(
      n >= 1 && static_cast<Eigen::Index>(intervals_s->size()) == n - 1,
      "tool speed bound: " << intervals_s->size() << " intervals for " << n << " actions");
  // Row-major: UnpackPose reads an arm's 10 consecutive values.
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rows = actions;
  const auto pose = [&](Eigen::Index j, int arm) {
    return policy::UnpackPose(rows.row(j).data() + policy::kActionDimsPerArm * arm);
  };
  int stretched = 0;
  // Each interval to the slowest its arms allow.
  const auto bound = [&](double* interval_s, const auto& shortest_of_arm) {
    double shortest_s = 0.0;
    for (int arm = 0; arm < arms; ++arm) shortest_s = std::max(shortest_s, shortest_of_arm(arm));
    if (shortest_s > *interval_s) {
      *interval_s = shortest_s;
      ++stretched;
    }
  };
  if (first_interval_s && *first_interval_s > 0)
    bound(first_interval_s, [&](int arm) {
      return ShortestMove(c, start_poses[static_cast<size_t>(arm)], pose(0, arm));
    });
  for (Eigen::Index j = 0; j + 1 < n; ++j)
    bound(&(*intervals_s)[static_cast<size_t>(j)],
          [&](int arm) { return ShortestMove(c, pose(j, arm), pose(j + 1, arm)); });
  return stretched;
}

}  // namespace sail::client
