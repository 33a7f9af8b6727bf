// A policy's configuration: what it observes, what it predicts, the model
// and its training. Plain struct loaded from YAML (unknown keys are errors);
// stored inside every checkpoint. Defaults: the paper's hyperparameter table
// with the small [64, 128, 256] UNet that trains on a 2-core CPU. The model
// fields below apply to the diffusion backbone; `act` to ACT's.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sail/common/enum_names.h"

namespace sail::policy {

// Which poses the actions are: "reached" (the poses the robot reached,
// SAIL), "commanded", "awe" (the commanded actions relabelled as the next
// AWE waypoint: the AWE baseline) or "aggregated" (merged commanded
// displacements: the Aggregated Actions baseline, delta poses).
enum class ActionSource { kReached, kCommanded, kAwe, kAggregated };
// "world" (absolute tool positions) or "relative" (each arm's positions as
// offsets from its tool position in the latest observation; needs
// robot<i>_eef_pos observed). See action_frame.h.
enum class ActionPositions { kWorld, kRelative };
// How the future-action condition enters the UNet: "global" (with the
// observation features, through FiLM) or "sequence" (also as input channels
// at the time steps of the actions it gives; follows the condition far
// closer).
enum class ConditionInput { kGlobal, kSequence };
// Where the critical head's labels come from: "gripper" events, or
// "dataset" (obs/critical, written by `sail label`).
enum class CriticalLabels { kGripper, kDataset };

// The network that predicts the chunks: "diffusion" (Diffusion Policy's
// ConditionalUnet1D with DDIM sampling and classifier-free guidance on
// future actions) or "act" (ACT, Zhao et al. 2023: a CVAE transformer that
// predicts one deterministic chunk per call, z = 0; runtimes keep its
// consecutive chunks consistent by temporal ensembling, not by guidance).
enum class Backbone { kDiffusion, kAct };

// ACT's architecture and loss (backbone "act"). The transformers are
// post-norm with ReLU feed-forward layers, as in ACT's reference code; the
// defaults are ACT's halved in width, for 2-core CPUs.
struct ActSettings {
  int hidden_dim = 256;  // d_model of every transformer
  int heads = 8;
  int encoder_layers = 4;  // the CVAE encoder's and the decoder side's encoder
  int decoder_layers = 4;
  int feedforward_dim = 1024;
  int latent_dim = 32;  // the style variable z
  double dropout = 0.1;
  double kl_weight = 10.0;  // beta of the KL term
};

struct PolicyConfig {
  Backbone backbone = Backbone::kDiffusion;
  ActSettings act;  // backbone "act" only

  // Observation: low-dimensional keys (dataset obs/<key>, concatenated) and cameras.
  std::vector<std::string> obs_keys = {"robot0_eef_pos", "robot0_eef_quat", "robot0_gripper_width",
                                       "object"};
  std::vector<std::string> cameras;  // obs/<camera>_image; empty: low-dim policy
  double crop_fraction = 0.9;        // random crop (training) / centre crop (inference)
  int image_feature_dim = 64;        // per camera, from spatial-softmax keypoints
  int obs_horizon = 2;               // T_o: frames stacked
  int pred_horizon = 16;             // H_p: actions per chunk, the first at the observation time
  int cond_horizon = 4;              // H_c: future actions given as the CFG condition
  ActionSource action_source = ActionSource::kReached;
  ActionPositions action_positions = ActionPositions::kWorld;
  double awe_error_m = 0.005;          // AWE's error budget for "awe" labels
  double normalizer_min_range = 0.05;  // see LimitsNormalizer

  // Model: ConditionalUnet1D.
  std::vector<int> down_dims = {64, 128, 256};
  int kernel_size = 5;
  int group_norm_groups = 8;
  int step_embed_dim = 128;
  double p_cond = 0.3;  // probability of training with the future-action condition
  ConditionInput condition_input = ConditionInput::kGlobal;
  bool critical_head = true;  // predict per-step critical flags
  CriticalLabels critical_labels = CriticalLabels::kGripper;
  int gripper_event_window = 3;  // samples either side of a gripper change labelled critical

  // Diffusion.
  int train_diffusion_steps = 100;
  int inference_steps = 10;  // DDIM

  // Training.
  int batch_size = 64;
  int train_steps = 5000;
  double learning_rate = 1e-4;
  double weight_decay = 1e-6;
  std::vector<double> adam_betas = {0.95, 0.999};  // AdamW's beta1, beta2
  int warmup_steps = 500;
  // Loss = diffusion loss + critical_loss_weight * the critical head's
  // binary cross-entropy.
  double critical_loss_weight = 0.1;
  // EMA of the weights: decay 1 - (1 + step)^-ema_power, at most ema_max_decay.
  double ema_power = 0.75;
  double ema_max_decay = 0.9999;
  double val_fraction = 0.1;  // held-out demos for the validation loss
  int val_every = 250;
  int val_windows = 256;  // held-out windows in the fixed validation batch (at most)
  int log_every = 10;     // steps per learning-curve row and progress report
  int checkpoint_every = 1000;
  uint64_t seed = 0;
  int threads = 2;  // LibTorch intra-op threads
};

// Throws sail::Error naming the file, field and line for bad values.
PolicyConfig LoadPolicyConfig(const std::string& path);
// Validates ranges (horizons, dims, probabilities); throws sail::Error.
void CheckPolicyConfig(const PolicyConfig& c);
// The part of CheckPolicyConfig about ACT's settings (sizes, heads that
// divide hidden_dim, dropout in [0, 1), weights >= 0).
void CheckActSettings(const ActSettings& a);
// The part of CheckPolicyConfig about action_positions (not "relative"
// with "aggregated" actions).
void CheckActionPositions(const PolicyConfig& c);

}  // namespace sail::policy

namespace sail {
template <>
struct EnumNames<policy::Backbone> {
  static constexpr const char* kWhat = "backbone";
  static constexpr std::array<std::pair<policy::Backbone, const char*>, 2> kNames = {
      {{policy::Backbone::kDiffusion, "diffusion"}, {policy::Backbone::kAct, "act"}}};
};
template <>
struct EnumNames<policy::ActionSource> {
  static constexpr const char* kWhat = "action_source";
  static constexpr std::array<std::pair<policy::ActionSource, const char*>, 4> kNames = {
      {{policy::ActionSource::kReached, "reached"},
       {policy::ActionSource::kCommanded, "commanded"},
       {policy::ActionSource::kAwe, "awe"},
       {policy::ActionSource::kAggregated, "aggregated"}}};
};
template <>
struct EnumNames<policy::ActionPositions> {
  static constexpr const char* kWhat = "action_positions";
  static constexpr std::array<std::pair<policy::ActionPositions, const char*>, 2> kNames = {
      {{policy::ActionPositions::kWorld, "world"},
       {policy::ActionPositions::kRelative, "relative"}}};
};
template <>
struct EnumNames<policy::ConditionInput> {
  static constexpr const char* kWhat = "condition_input";
  static constexpr std::array<std::pair<policy::ConditionInput, const char*>, 2> kNames = {
      {{policy::ConditionInput::kGlobal, "global"},
       {policy::ConditionInput::kSequence, "sequence"}}};
};
template <>
struct EnumNames<policy::CriticalLabels> {
  static constexpr const char* kWhat = "critical_labels";
  static constexpr std::array<std::pair<policy::CriticalLabels, const char*>, 2> kNames = {
      {{policy::CriticalLabels::kGripper, "gripper"},
       {policy::CriticalLabels::kDataset, "dataset"}}};
};
}  // namespace sail
