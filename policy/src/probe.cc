#include "sail/policy/probe.h"

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "sail/common/check.h"
#include "sail/policy/action_encoding.h"

namespace sail::policy {
namespace {

// Mean over rows [from, to) of the first arm's position error.
double MeanPositionError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, int from, int to) {
  double sum = 0.0;
  for (int r = from; r < to; ++r) sum += (a.row(r).head<3>() - b.row(r).head<3>()).norm();
  return to > from ? sum / (to - from) : 0.0;
}

// The window's observation rows with key `k`'s columns shifted by
// kSensitivityShift in the units of `norm`.
Eigen::MatrixXd ShiftKey(const Eigen::MatrixXd& obs, const PolicyLayout& layout, size_t k,
                         const LimitsNormalizer& norm) {
  Eigen::MatrixXd shifted = obs;
  const int col = ObsKeyColumn(layout, k);
  for (int d = col; d < col + layout.obs_key_dims[k]; ++d)
    shifted.col(d).array() += kSensitivityShift / norm.scale()[d];
  return shifted;
}

}  // namespace

ProbeResult ProbePolicy(Policy& policy, const TrainingSet& set, const ProbeConfig& config) {
  const PolicyConfig& c = policy.config();
  CheckLayoutMatches(policy.layout(), set.layout());
  SAIL_THROW_UNLESS(
      c.cond_horizon > 0 && c.cond_horizon < c.pred_horizon,
      "probe: the policy has no future-action condition (cond_horizon " << c.cond_horizon << ")");
  SAIL_THROW_UNLESS(policy.layout().cameras.empty(),
                    "probe: runs low-dimensional policies (this one has cameras)");
  std::vector<std::pair<int, int>> all;
  for (const auto& w : config.use_training_demos ? set.train_windows() : set.val_windows())
    if (config.max_start_sample <= 0 || w.second < config.max_start_sample) all.push_back(w);
  SAIL_THROW_UNLESS(
      !all.empty() && config.windows > 0,
      "probe: no " << (config.use_training_demos ? "training" : "validation") << " windows to probe"
                   << (config.max_start_sample > 0
                           ? " starting before sample " + std::to_string(config.max_start_sample)
                           : std::string()));
  const int n = std::min<int>(config.windows, static_cast<int>(all.size()));
  const int hp = c.pred_horizon, hc = c.cond_horizon;

  ProbeResult r;
  r.windows = n;
  r.unguided_error_m = Eigen::VectorXd::Zero(hp);
  const PolicyLayout& layout = set.layout();
  r.key_sensitivity_m.assign(layout.obs_keys.size(), 0.0);
  for (int k = 0; k < n; ++k) {
    // Evenly spread windows, the same ones for a given set and count.
    const auto& [demo, t] = all[static_cast<size_t>(k) * all.size() / static_cast<size_t>(n)];
    PolicyInput in;
    Eigen::MatrixXd truth;
    Eigen::VectorXd critical;
    set.Window(demo, t, &in.obs, &truth, &critical);
    const Eigen::MatrixXd condition = truth.topRows(hc);
    const uint64_t seed = config.seed * 1000003 + static_cast<uint64_t>(k);
    const Eigen::MatrixXd free = policy.Predict(in, nullptr, 0.0, seed).actions;
    const Eigen::MatrixXd guided = policy.Predict(in, &condition, config.guidance, seed).actions;
    for (int j = 0; j < hp; ++j)
      r.unguided_error_m[j] += (free.row(j).head<3>() - truth.row(j).head<3>()).norm() / n;
    r.unguided_head_error_m += MeanPositionError(free, truth, 0, hc) / n;
    r.guided_head_error_m += MeanPositionError(guided, truth, 0, hc) / n;
    r.unguided_tail_error_m += MeanPositionError(free, truth, hc, hp) / n;
    r.guided_tail_error_m += MeanPositionError(guided, truth, hc, hp) / n;
    // Shift one key at a time; the same seed, so only the input differs.
    for (size_t key = 0; key < layout.obs_keys.size(); ++key) {
      PolicyInput moved = in;
      moved.obs = ShiftKey(in.obs, layout, key, set.obs_normalizer());
      const Eigen::MatrixXd out = policy.Predict(moved, nullptr, 0.0, seed).actions;
      r.key_sensitivity_m[key] +=
          (out.row(hp - 1).head<3>() - free.row(hp - 1).head<3>()).norm() / n;
    }
  }
  return r;
}

}  // namespace sail::policy
