// Training a policy of either backbone (config.backbone): the diffusion
// policy by DDPM (epsilon prediction) with the future-action condition
// dropped to a null token with probability 1 - p_cond, or ACT by its CVAE
// loss (L1 + beta KL, padded steps masked; docs/policy.md); for both a
// critical-action head (binary cross-entropy), AdamW with a
// cosine learning rate after linear warm-up, an EMA of the weights (power
// 0.75), a validation loss on held-out demos, resumable checkpoints, and a
// learning curve (CSV and PNG): the losses and, when the caller evaluates
// the checkpoint (TrainEvaluation), the success of short rollouts.
#pragma once

#include <atomic>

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
  double success = -1;  // latest rollout success rate (< 0: none yet)
};

// Rollouts of the checkpoint in training, for the learning curve. This
// library has no simulator: the caller (sail train) runs them. Every
// `every_steps` steps (and at the last) the checkpoint is written and
// `success(dir, step)` returns the success rate of its model.pt in [0, 1].
// The checkpoint with the highest rate so far (the later one of equal
// rates) is kept in <dir>/best/ (policy.json, model.pt, best.json).
struct TrainEvaluation {
  int every_steps = 0;  // 0: no rollouts
  std::function<double(const std::string& checkpoint_dir, int step)> success;
};

struct TrainResult {
  int steps = 0;         // the steps done, the last one included
  bool stopped = false;  // ended early by `stop`, its state saved
  double final_loss = 0.0, final_val_loss = -1.0;
  double mean_step_s = 0.0;
  long long parameters = 0;
  std::string checkpoint_dir;
  double best_success = -1;  // with a TrainEvaluation: the best rate, at best_step
  int best_step = 0;
};

// Trains on `data` and writes checkpoints into `out_dir` (policy.json,
// model.pt with the EMA weights, train_state.pt for resuming, loss.csv,
// loss.png, and with `evaluation` the success column and best/). With
// `resume`, continues from out_dir's train_state.pt (the same model: the
// check of a warm start below; other settings, e.g. train_steps, may change).
// `progress` is called every few steps. A fresh run with
// `init_dir` starts from that checkpoint's EMA weights (a fine-tune: new
// optimiser, warm-up and cosine schedule over config.train_steps) and keeps
// its normalisers; it must have the dataset's layout and architecture, and
// the dataset must lie within about its ranges. Throws sail::Error otherwise.
// `stop`, once true (set from a signal handler: SIGTERM of a preempted Slurm
// job, Ctrl-C), ends the run after the current step with its state saved,
// so that a resume repeats no step.
TrainResult TrainPolicy(const TrainingSet& data, const PolicyConfig& config,
                        const std::string& out_dir, bool resume,
                        const std::function<void(const TrainProgress&)>& progress = {},
                        const std::string& init_dir = {}, const TrainEvaluation& evaluation = {},
                        const std::atomic<bool>* stop = nullptr);

// Parameters of the model a config and layout build.
long long CountParameters(const PolicyConfig& config, const PolicyLayout& layout);

}  // namespace sail::policy
