// Adaptive speed (paper Sec. 4.3, appendix "Adaptive Speed Modulation"):
// each action of a chunk is flagged critical or not, and runs at
// c_t = s_t c_slow + (1 - s_t) c_fast (c < 1 is faster than the demos).
// Flags come from the policy's critical-action head (trained on AWE + DBSCAN
// or gripper-event labels) or, at run time, from gripper events in the
// predicted chunk.
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sail/common/enum_names.h"

namespace sail::client {

enum class CriticalSource {
  kNone,          // every action at c_fast (fixed speed)
  kHead,          // the policy's critical-action probabilities > 0.5
  kGripperEvent,  // the chunk's predicted gripper opens or closes somewhere
};

struct SpeedConfig {
  double c_fast = 1.0;
  double c_slow = 1.0;
  CriticalSource source = CriticalSource::kNone;
  // The fastest a scheduled tool target may move between two consecutive
  // actions, m/s and rad/s (0: unbounded). A speed factor that would ask
  // for more stretches that interval (BoundIntervalsByToolSpeed): the arm
  // cannot follow a target faster than its own Cartesian limits
  // (controller::OscLimits), and a policy fed states that lag its plan sees
  // what it was never shown.
  double max_tool_speed_m_s = 0.0;
  double max_tool_angular_speed_rad_s = 0.0;
};

// Per-action flags for a chunk (n rows, num_arms * 10 values) and its critical
// probabilities (n values, or empty when the policy has no head). Gripper
// events: a change of the snapped width command between consecutive actions
// of any arm flags the whole chunk (open_widths_m: each arm's open width).
std::vector<bool> CriticalFlags(CriticalSource source, const Eigen::MatrixXd& actions,
                                const Eigen::VectorXd& critical_probability,
                                const std::vector<double>& open_widths_m);

// c_j for each action from its flag.
Eigen::VectorXd SpeedFactors(const SpeedConfig& config, const std::vector<bool>& flags);

// Stretches the intervals of a chunk (n rows, num_arms * 10 values, tool
// poses in the world frame) so that no arm's target moves faster than
// config's bounds: intervals_s[j] (action j to j + 1, n - 1 of them) to at
// least the distance and the rotation between the two actions over the
// bounds, and *first_interval_s, when > 0 (reached poses: the interval that
// ends at action 0), to at least the motion from `start_poses` (each arm's
// target at the observation) to action 0. Unbounded (0) bounds leave them
// as they are. Returns how many intervals were stretched.
int BoundIntervalsByToolSpeed(const SpeedConfig& config, const Eigen::MatrixXd& actions,
                              const std::vector<Eigen::Isometry3d>& start_poses,
                              std::vector<double>* intervals_s, double* first_interval_s);

}  // namespace sail::client

namespace sail {
template <>
struct EnumNames<client::CriticalSource> {
  static constexpr const char* kWhat = "critical-action source";
  static constexpr std::array<std::pair<client::CriticalSource, const char*>, 3> kNames = {
      {{client::CriticalSource::kNone, "none"},
       {client::CriticalSource::kHead, "head"},
       {client::CriticalSource::kGripperEvent, "gripper"}}};
};
}  // namespace sail
