// What the policy tests share: a small, fast diffusion-policy configuration,
// synthetic layouts, a curve demo and fresh temporary directories.
#pragma once

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "sail/policy/config.h"
#include "sail/policy/training_set.h"

namespace sail::policy::test_support {

// One observation row, 8-step chunks, a two-level 32/64 U-Net, one thread,
// no validation and no intermediate checkpoints.
inline PolicyConfig TinyConfig() {
  PolicyConfig c;
  c.obs_keys = {"o"};
  c.obs_horizon = 1;
  c.pred_horizon = 8;
  c.cond_horizon = 2;
  c.down_dims = {32, 64};
  c.step_embed_dim = 32;
  c.kernel_size = 3;
  c.batch_size = 32;
  c.learning_rate = 3e-3;
  c.warmup_steps = 20;
  c.val_fraction = 0.0;
  c.val_every = 0;
  c.checkpoint_every = 0;
  c.threads = 1;
  return c;
}

// A low-dimensional layout with the given observation keys (and their
// widths) and action width, reached-pose actions.
inline PolicyLayout SyntheticLayout(std::vector<std::string> keys, std::vector<int> dims,
                                    int action_dim) {
  PolicyLayout l;
  l.task = "synthetic";
  l.obs_keys = std::move(keys);
  l.obs_key_dims = std::move(dims);
  l.obs_dim = 0;
  for (int d : l.obs_key_dims) l.obs_dim += d;
  l.action_dim = action_dim;
  l.action_source = policy::ActionSource::kReached;
  return l;
}

// A fresh, empty path under the temporary directory, unique to this process.
inline std::string TempDir(const std::string& name) {
  const std::filesystem::path p = std::filesystem::temp_directory_path() /
                                  ("sail_policy_" + std::to_string(getpid()) + "_" + name);
  std::filesystem::remove_all(p);
  return p.string();
}

// One demo: obs = phase, actions trace a smooth 2-D curve; sample n / 2 is
// critical.
inline DemoArrays CurveDemo(int n) {
  DemoArrays d;
  d.obs.resize(n, 1);
  d.actions.resize(n, 2);
  for (int t = 0; t < n; ++t) {
    const double s = static_cast<double>(t) / (n - 1);
    d.obs(t, 0) = s;
    d.actions(t, 0) = std::sin(3 * s);
    d.actions(t, 1) = s * s;
  }
  d.critical = Eigen::VectorXd::Zero(n);
  d.critical[n / 2] = 1;
  return d;
}

}  // namespace sail::policy::test_support
