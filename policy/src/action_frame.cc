#include "sail/policy/action_frame.h"

#include <algorithm>
#include <string>

#include "sail/common/check.h"
#include "sail/policy/action_encoding.h"
#include "sail/policy/observation_keys.h"

namespace sail::policy {

ActionFrame::ActionFrame(const PolicyConfig& c, const PolicyLayout& l) {
  CheckActionPositions(c);
  if (c.action_positions == ActionPositions::kWorld) return;
  SAIL_THROW_UNLESS(l.action_dim > 0 && l.action_dim % kActionDimsPerArm == 0,
                    "action_positions 'relative' needs tool-pose actions (10 per arm), the "
                    "policy has "
                        << l.action_dim);
  SAIL_THROW_UNLESS(l.obs_keys.size() == l.obs_key_dims.size(),
                    "policy layout: " << l.obs_keys.size() << " observation keys and "
                                      << l.obs_key_dims.size() << " dimensions");
  // Each arm's tool position among the observation columns.
  for (int arm = 0; arm < l.action_dim / kActionDimsPerArm; ++arm) {
    const std::string key = ArmKeyPrefix(static_cast<size_t>(arm)) + "eef_pos";
    const auto it = std::find(l.obs_keys.begin(), l.obs_keys.end(), key);
    SAIL_THROW_UNLESS(it != l.obs_keys.end(), "action_positions 'relative' measures arm "
                                                  << arm << "'s actions from its tool position: "
                                                  << "add '" << key << "' to obs_keys");
    const size_t k = static_cast<size_t>(it - l.obs_keys.begin());
    SAIL_THROW_UNLESS(l.obs_key_dims[k] == 3,
                      "observation '" << key << "' has " << l.obs_key_dims[k] << " values, not 3");
    tool_columns_.push_back(ObsKeyColumn(l, k));
  }
}

void ActionFrame::ToPolicy(const Eigen::MatrixXd& obs, Eigen::MatrixXd* actions) const {
  Shift(obs, -1.0, actions);
}

void ActionFrame::ToWorld(const Eigen::MatrixXd& obs, Eigen::MatrixXd* actions) const {
  Shift(obs, 1.0, actions);
}

void ActionFrame::Shift(const Eigen::MatrixXd& obs, double sign, Eigen::MatrixXd* a) const {
  if (tool_columns_.empty()) return;
  SAIL_THROW_UNLESS(obs.rows() > 0, "action frame: no observation rows");
  SAIL_THROW_UNLESS(
      a->cols() == static_cast<Eigen::Index>(tool_columns_.size()) * kActionDimsPerArm,
      "action frame: " << a->cols() << " action columns for " << tool_columns_.size() << " arms");
  // Every step of arm i's slice moves by its tool position in the last row.
  for (size_t arm = 0; arm < tool_columns_.size(); ++arm) {
    SAIL_THROW_UNLESS(tool_columns_[arm] + 3 <= obs.cols(),
                      "action frame: observation rows have " << obs.cols() << " columns");
    const Eigen::RowVector3d tool = obs.row(obs.rows() - 1).segment<3>(tool_columns_[arm]);
    a->middleCols<3>(static_cast<Eigen::Index>(arm) * kActionDimsPerArm).rowwise() += sign * tool;
  }
}

}  // namespace sail::policy
