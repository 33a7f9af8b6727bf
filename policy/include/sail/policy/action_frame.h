// Where a policy's predicted tool positions are measured from
// (PolicyConfig::action_positions). "world": absolute positions, as the
// demos record them. "relative": per arm, the offset (world axes, m) from
// that arm's tool position in the latest observation row, so that a chunk
// says "10 cm towards the peach from where the tool is" rather than "at
// x = -0.337": the network's output range shrinks from the workspace to one
// chunk's travel, and an observed object offset maps onto the action almost
// unchanged. Rotations (6-D) and gripper widths stay absolute either way.
// Everything outside the policy sees world positions: the training targets
// and the policy's condition and output are converted here.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "sail/policy/config.h"
#include "sail/policy/training_set.h"

namespace sail::policy {

class ActionFrame {
 public:
  // Throws sail::Error for an unknown `action_positions`, or when it is
  // "relative" and an arm's tool position (robot<i>_eef_pos, 3 values) is not
  // among the observation keys, or the actions are not 10 per arm.
  ActionFrame(const PolicyConfig& config, const PolicyLayout& layout);

  bool relative() const { return !tool_columns_.empty(); }
  // Per arm, the observation column where its tool position starts (empty
  // for "world").
  const std::vector<Eigen::Index>& tool_columns() const { return tool_columns_; }

  // World actions (rows: steps, 10 columns per arm) into the policy's frame,
  // and back, given the raw observation rows the chunk is predicted from
  // (T_o x obs_dim; the last row is used). Identity for "world".
  void ToPolicy(const Eigen::MatrixXd& obs, Eigen::MatrixXd* actions) const;
  void ToWorld(const Eigen::MatrixXd& obs, Eigen::MatrixXd* actions) const;

 private:
  void Shift(const Eigen::MatrixXd& obs, double sign, Eigen::MatrixXd* actions) const;
  std::vector<Eigen::Index> tool_columns_;
};

}  // namespace sail::policy
