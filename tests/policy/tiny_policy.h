// A small, fast diffusion-policy configuration and synthetic layouts shared
// by the policy tests.
#pragma once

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

}  // namespace sail::policy::test_support
