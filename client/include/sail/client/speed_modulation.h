// Adaptive speed (paper Sec. 4.3, appendix "Adaptive Speed Modulation"):
// each action of a chunk is flagged critical or not, and runs at
// c_t = s_t c_slow + (1 - s_t) c_fast (c < 1 is faster than the demos).
// Flags come from the policy's critical-action head (trained on AWE + DBSCAN
// or gripper-event labels) or, at run time, from gripper events in the
// predicted chunk.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace sail::client {

enum class CriticalSource {
  kNone,          // every action at c_fast (fixed speed)
  kHead,          // the policy's critical-action probabilities > 0.5
  kGripperEvent,  // the chunk's predicted gripper opens or closes somewhere
};
CriticalSource ParseCriticalSource(const std::string& name);  // none | head | gripper
std::string ToString(CriticalSource source);

struct SpeedConfig {
  double c_fast = 1.0;
  double c_slow = 1.0;
  CriticalSource source = CriticalSource::kNone;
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

}  // namespace sail::client
