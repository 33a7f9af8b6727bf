#include "sail/client/speed_modulation.h"

#include "sail/common/check.h"
#include "sail/controller/gripper.h"
#include "sail/policy/action_encoding.h"

namespace sail::client {

CriticalSource ParseCriticalSource(const std::string& name) {
  if (name == "none") return CriticalSource::kNone;
  if (name == "head") return CriticalSource::kHead;
  if (name == "gripper") return CriticalSource::kGripperEvent;
  SAIL_THROW("unknown critical-action source '" << name << "' (none, head, gripper)");
}

std::string ToString(CriticalSource s) {
  switch (s) {
    case CriticalSource::kNone:
      return "none";
    case CriticalSource::kHead:
      return "head";
    case CriticalSource::kGripperEvent:
      return "gripper";
  }
  return "?";
}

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

}  // namespace sail::client
