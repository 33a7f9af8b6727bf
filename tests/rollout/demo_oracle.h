// A stand-in for a trained policy, shared by the runtime tests (in process
// and over DDS).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

#include "sail/dataset/dataset.h"
#include "sail/policy/policy.h"

namespace sail::rollout {

// A stand-in for a trained policy that knows the demo: it finds the demo
// sample whose recorded tool position is nearest the observed one (searching
// forward from the last match, the demo's progress) and returns the
// recorded reached actions from there, with critical flags around the
// demo's gripper events. It tests the runtime (observation rows, chunk
// timing, scheduling, execution), not learning.
class DemoOracle : public policy::Policy {
 public:
  DemoOracle(dataset::Demo demo, policy::PolicyLayout layout, policy::PolicyConfig config)
      : demo_(std::move(demo)), layout_(std::move(layout)), config_(std::move(config)) {
    const int n = demo_.num_samples();
    critical_ = Eigen::VectorXd::Zero(n);
    for (int k = 1; k < n; ++k)
      if (std::abs(demo_.actions(k, 9) - demo_.actions(k - 1, 9)) > 0.01)
        for (int j = std::max(0, k - 10); j < std::min(n, k + 10); ++j) critical_[j] = 1.0;
  }
  policy::PolicyOutput Predict(const policy::PolicyInput& in, const Eigen::MatrixXd* condition,
                               double w, uint64_t) override {
    EXPECT_EQ(in.obs.rows(), config_.obs_horizon);
    if (condition) {
      EXPECT_GT(w, 0.0);
      EXPECT_EQ(condition->rows(), config_.cond_horizon);
      ++guided;
    }
    // Progress: the nearest recorded tool position ahead of the last match.
    const Eigen::Vector3d pos = in.obs.row(in.obs.rows() - 1).head<3>().transpose();
    const dataset::RowMatrix& eef = demo_.obs.at("robot0_eef_pos");
    // (Of samples within 2 mm of the nearest, the latest: through pauses.)
    const int end = std::min(demo_.num_samples(), next_ + 40);
    double nearest = 1e9;
    for (int k = next_; k < end; ++k)
      nearest = std::min(nearest, (eef.row(k).transpose() - pos).norm());
    for (int k = next_; k < end; ++k)
      if ((eef.row(k).transpose() - pos).norm() <= nearest + 0.002) next_ = k;
    policy::PolicyOutput out;
    out.actions.resize(config_.pred_horizon, layout_.action_dim);
    out.critical.resize(config_.pred_horizon);
    for (int k = 0; k < config_.pred_horizon; ++k) {
      const int row = std::min(next_ + k, demo_.num_samples() - 1);
      out.actions.row(k) = demo_.actions_reached.row(row);
      out.critical[k] = critical_[row];
    }
    ++calls;
    if (sleep_s > 0)  // as long as a real inference would take
      std::this_thread::sleep_for(std::chrono::duration<double>(sleep_s));
    return out;
  }
  const policy::PolicyLayout& layout() const override { return layout_; }
  const policy::PolicyConfig& config() const override { return config_; }
  int calls = 0, guided = 0;
  double sleep_s = 0.0;  // wall time each prediction takes

 private:
  dataset::Demo demo_;
  policy::PolicyLayout layout_;
  policy::PolicyConfig config_;
  Eigen::VectorXd critical_;
  int next_ = 0;
};

}  // namespace sail::rollout
