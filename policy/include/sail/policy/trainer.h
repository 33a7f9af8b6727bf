// Training a diffusion policy: DDPM (epsilon prediction) with the
// future-action condition dropped to a null token with probability
// 1 - p_cond, a critical-action head (binary cross-entropy), AdamW with a
// cosine learning rate after linear warm-up, an EMA of the weights (power
// 0.75), a validation loss on held-out demos, resumable checkpoints, and a
// loss curve (CSV and PNG).
#pragma once

#include <functional>
#include <string>

#include "sail/policy/config.h"
#include "sail/policy/training_set.h"

namespace sail::policy {

struct TrainProgress {
  int step = 0, total = 0;
  double loss = 0.0;     // running mean of the training loss
  double val_loss = -1;  // latest validation loss (< 0: none yet)
  double learning_rate = 0.0;
};

struct TrainResult {
  int steps = 0;
  double final_loss = 0.0, final_val_loss = -1.0;
  double mean_step_s = 0.0;
  long long parameters = 0;
  std::string checkpoint_dir;
};

// Trains on `data` and writes checkpoints into `out_dir` (policy.json,
// model.pt with the EMA weights, train_state.pt for resuming, loss.csv,
// loss.png). With `resume`, continues from out_dir's train_state.pt (same
// config required). `progress` is called every few steps. A fresh run with
// `init_dir` starts from that checkpoint's EMA weights (a fine-tune: new
// optimiser, warm-up and cosine schedule over config.train_steps) and keeps
// its normalisers; it must have the dataset's layout and architecture, and
// the dataset must lie within about its ranges. Throws sail::Error otherwise.
TrainResult TrainPolicy(const TrainingSet& data, const PolicyConfig& config,
                        const std::string& out_dir, bool resume,
                        const std::function<void(const TrainProgress&)>& progress = {},
                        const std::string& init_dir = {});

// Parameters of the model a config and layout build.
long long CountParameters(const PolicyConfig& config, const PolicyLayout& layout);

}  // namespace sail::policy
