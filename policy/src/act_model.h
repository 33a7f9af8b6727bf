// The LibTorch modules of ACT, Action Chunking with Transformers (Zhao et
// al. 2023), for low-dimensional observations (private: only policy/src
// and its tests include LibTorch):
//
//   training   a CVAE. Its encoder, a transformer encoder over
//              [CLS, observation, action_1..action_K], maps the demonstrated
//              chunk to the posterior N(mu, sigma^2) of a style variable z;
//              z = mu + sigma * eps.
//   both       the decoder: a transformer encoder over [z, observation]
//              tokens and a transformer decoder whose K learned queries
//              attend to them give the chunk (K actions) and, per action, a
//              critical-action logit (SAIL's adaptive speed).
//   inference  z = 0 (the prior's mean), so a prediction is a deterministic
//              function of the observation.
//
// Loss: L1 between predicted and demonstrated actions over the steps that
// exist (a chunk running past the episode's end is padded and masked), plus
// kl_weight * KL(N(mu, sigma^2) || N(0, I)) summed over z's dimensions and
// averaged over the batch, plus critical_loss_weight * the critical head's
// binary cross-entropy.
//
// Tensors are batch first: observations (B, D), actions (B, K, A), masks
// (B, K) with true where a step is padding. Inputs are normalised.
#pragma once

#include <torch/torch.h>

#include "sail/policy/config.h"

namespace sail::policy::detail {

// ACT's settings with the chunk length and the critical head's weight,
// which a PolicyConfig keeps elsewhere (pred_horizon, critical_loss_weight).
struct ActConfig : ActSettings {
  int chunk = 16;  // K: actions per chunk
  double critical_loss_weight = 0.1;
};

// The ActConfig of a policy with backbone "act".
ActConfig ActConfigFor(const PolicyConfig& c);

// Throws sail::Error naming the field for a configuration the modules
// cannot be built from (CheckActSettings, and chunk < 1 or a negative
// critical weight).
void CheckActConfig(const ActConfig& c);

struct ActOutput {
  torch::Tensor actions;     // (B, K, A)
  torch::Tensor critical;    // (B, K) logits
  torch::Tensor mu, logvar;  // (B, latent) of the posterior; undefined at inference
};

struct ActModelImpl : torch::nn::Module {
  ActModelImpl(const ActConfig& c, int obs_dim, int action_dim);
  // Training (`actions` defined, with `pad`): z drawn from the posterior of
  // the demonstrated chunk with `gen`. Inference (`actions` undefined): z = 0.
  ActOutput forward(const torch::Tensor& obs, const torch::Tensor& actions = {},
                    const torch::Tensor& pad = {}, at::Generator* gen = nullptr);

  ActConfig config;
  int obs_dim, action_dim;
  // CVAE encoder.
  torch::nn::Embedding cls{nullptr};
  torch::nn::Linear encoder_obs{nullptr}, encoder_action{nullptr}, latent_out{nullptr};
  torch::nn::TransformerEncoder posterior{nullptr};
  torch::Tensor encoder_positions;  // (1 + 1 + K, 1, hidden) sinusoidal, a buffer
  // Decoder side.
  torch::nn::Linear latent_in{nullptr}, decoder_obs{nullptr};
  torch::nn::Embedding memory_positions{nullptr}, queries{nullptr};
  torch::nn::TransformerEncoder memory_encoder{nullptr};
  torch::nn::TransformerDecoder decoder{nullptr};
  torch::nn::Linear action_head{nullptr}, critical_head{nullptr};
};
TORCH_MODULE(ActModel);

struct ActLoss {
  torch::Tensor total, l1, kl, critical;  // scalars
};

// The training loss of `out` against the demonstrated chunk `target`
// (B, K, A), its padding `pad` (B, K) and critical labels (B, K) in {0, 1}
// (undefined: no critical term). Preconditions: out.mu and out.logvar defined.
ActLoss ComputeActLoss(const ActOutput& out, const torch::Tensor& target, const torch::Tensor& pad,
                       const torch::Tensor& critical_labels, const ActConfig& c);

// KL(N(mu, exp(logvar)) || N(0, I)), summed over the last dimension and
// averaged over the batch.
torch::Tensor GaussianKl(const torch::Tensor& mu, const torch::Tensor& logvar);

}  // namespace sail::policy::detail
