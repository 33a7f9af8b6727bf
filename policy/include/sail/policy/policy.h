// A visuomotor policy as the SAIL runtime uses it: given the last T_o
// observations it predicts a chunk of H_p actions (the first at the
// observation time) and per-step critical-action probabilities; optionally
// guided towards a given start of the chunk (classifier-free guidance on
// future actions: eps = eps_uncond + w (eps_cond - eps_uncond)).
// Implementations: the LibTorch diffusion policy and ACT trained by `sail
// train` (ACT ignores the condition: one deterministic chunk per
// observation), and TorchScript modules exported from Python.
// No simulator and no DDS in here.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sail/dataset/dataset.h"
#include "sail/policy/config.h"
#include "sail/policy/training_set.h"

namespace sail::policy {

struct PolicyInput {
  Eigen::MatrixXd obs;                      // (T_o, obs_dim), raw units, oldest row first
  std::vector<dataset::ImageStack> images;  // per camera of the layout, T_o frames each
};

struct PolicyOutput {
  Eigen::MatrixXd actions;   // (H_p, action_dim), raw units
  Eigen::VectorXd critical;  // (H_p) probabilities (0 when the policy has no critical head)
  bool guided = false;       // whether the condition was used
};

class Policy {
 public:
  virtual ~Policy() = default;
  // `condition`, when given, holds the H_c actions (raw units) the chunk
  // should start with and `guidance` is the weight w (0 ignores it). The
  // same seed gives the same output. Throws sail::Error for inputs of the
  // wrong shape or non-finite values.
  virtual PolicyOutput Predict(const PolicyInput& input, const Eigen::MatrixXd* condition,
                               double guidance, uint64_t seed) = 0;
  virtual const PolicyLayout& layout() const = 0;
  virtual const PolicyConfig& config() const = 0;
};

// Loads a checkpoint directory written by `sail train` (policy.json +
// model.pt), or a TorchScript policy exported elsewhere (policy.json +
// policy.ts, docs/policy.md). Throws sail::Error for a missing, corrupt or
// incompatible checkpoint, saying which. Sets the process's LibTorch threads
// to the checkpoint's `threads` (ConfigureTorchThreads).
std::unique_ptr<Policy> LoadPolicy(const std::string& checkpoint_dir);

// Writes the inference part of the checkpoint in `from_dir` (policy.json and
// model.pt) to `to_dir` with the weights in half precision: half the size,
// for shipping. LoadPolicy reads such weights back into single precision,
// so inference runs as before up to the weights' rounding (about 1e-3
// relative; tests/policy bounds what it changes in predictions). Throws
// sail::Error for a checkpoint that does not load.
void PackPolicy(const std::string& from_dir, const std::string& to_dir);

// Throws sail::Error when a policy trained for `trained` cannot run on
// `expected` (task, observation keys and dimensions, actions, cameras).
void CheckLayoutMatches(const PolicyLayout& trained, const PolicyLayout& expected);

// LibTorch threads and BLAS settings for this machine (see docs/performance.md).
void ConfigureTorchThreads(int threads);

}  // namespace sail::policy
