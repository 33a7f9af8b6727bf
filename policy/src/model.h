// The LibTorch modules of the diffusion policy (private: only policy/src
// includes LibTorch). ConditionalUnet1D after Chi et al. 2023: Conv1d
// residual blocks with GroupNorm and Mish, FiLM conditioning from the
// global condition (diffusion-step embedding, observation features, the
// future-action condition and its presence flag), a down/up path with skips.
// With condition_input "sequence" the future-action condition also enters
// as input channels at the time steps it describes: FiLM modulates channels
// uniformly over time, so through FiLM alone the network learns only slowly
// to start a chunk at given actions (measured with `sail probe`).
#pragma once

#include <torch/torch.h>

#include <vector>

#include "sail/policy/config.h"
#include "sail/policy/noise_schedule.h"
#include "sail/policy/training_set.h"

namespace sail::policy::detail {

// Sinusoidal embedding of the diffusion step (B) -> (B, dim).
torch::Tensor SinusoidalEmbedding(const torch::Tensor& t, int dim);

struct Conv1dBlockImpl : torch::nn::Module {
  Conv1dBlockImpl(int in, int out, int kernel, int groups);
  torch::Tensor forward(const torch::Tensor& x);
  torch::nn::Conv1d conv{nullptr};
  torch::nn::GroupNorm norm{nullptr};
};
TORCH_MODULE(Conv1dBlock);

struct ResBlock1dImpl : torch::nn::Module {
  ResBlock1dImpl(int in, int out, int cond_dim, int kernel, int groups);
  // FiLM parameters from the condition (B, cond_dim) -> (B, 2, out, 1):
  // scale at [:, 0], bias at [:, 1].
  torch::Tensor Film(const torch::Tensor& cond);
  // The block with FiLM parameters computed beforehand.
  torch::Tensor Apply(const torch::Tensor& x, const torch::Tensor& film);
  Conv1dBlock block0{nullptr}, block1{nullptr};
  torch::nn::Linear film{nullptr};  // cond -> per-channel scale and bias
  torch::nn::Conv1d residual{nullptr};
  int out_channels;
};
TORCH_MODULE(ResBlock1d);

struct UnetImpl : torch::nn::Module {
  // local_dim: channels of a per-time-step condition concatenated to the
  // sample (0: none).
  UnetImpl(int action_dim, int global_cond_dim, int local_dim, const PolicyConfig& c);
  // sample (B, T, A), step (B) int64, global_cond (B, G), local (B, T, L)
  // or undefined when local_dim is 0 -> eps (B, T, A).
  torch::Tensor forward(const torch::Tensor& sample, const torch::Tensor& step,
                        const torch::Tensor& global_cond, const torch::Tensor& local = {});
  // Sampling evaluates the network at a few fixed steps with one global
  // condition, so the FiLM parameters of every block (which depend on
  // nothing else) are computed for all of them at once: step (S*B) with
  // global_cond (S*B, G) -> one (S*B, 2, C, 1) tensor per block, in the
  // order ForwardWithFilms uses them.
  std::vector<torch::Tensor> Films(const torch::Tensor& step, const torch::Tensor& global_cond);
  // The network with `films` for this batch (rows of Films' output);
  // forward() is this with Films(step, global_cond).
  torch::Tensor ForwardWithFilms(const torch::Tensor& sample,
                                 const std::vector<torch::Tensor>& films,
                                 const torch::Tensor& local = {});
  int step_dim;
  torch::nn::Linear step_fc0{nullptr}, step_fc1{nullptr};
  struct Level {
    ResBlock1d a{nullptr}, b{nullptr};
    torch::nn::AnyModule resample;  // Conv1d stride 2 / ConvTranspose1d; empty at the last level
    bool has_resample = false;
  };
  std::vector<Level> down, up;
  ResBlock1d mid0{nullptr}, mid1{nullptr};
  Conv1dBlock final_block{nullptr};
  torch::nn::Conv1d final_conv{nullptr};

 private:
  // The residual blocks in the order the network runs them.
  std::vector<ResBlock1d> Blocks() const;
  // The global condition of every block: step embedding and global_cond.
  torch::Tensor Condition(const torch::Tensor& step, const torch::Tensor& global_cond);
};
TORCH_MODULE(Unet);

// Per-camera image encoder: a small ResNet-style CNN with GroupNorm and a
// spatial softmax over keypoint maps, (B, 3, H, W) in [0, 1] -> (B, feature_dim).
struct ImageEncoderImpl : torch::nn::Module {
  ImageEncoderImpl(int feature_dim, int groups);
  torch::Tensor forward(const torch::Tensor& x);
  torch::nn::Sequential trunk{nullptr};
  torch::nn::Conv2d keypoints{nullptr};
  torch::nn::Linear project{nullptr};
};
TORCH_MODULE(ImageEncoder);

// Everything one checkpoint holds.
struct DiffusionModelImpl : torch::nn::Module {
  DiffusionModelImpl(const PolicyConfig& c, const PolicyLayout& layout);
  // Observation features (B, F) from normalised low-dim obs (B, T_o, D) and
  // images (B, T_o, 3, h, w) per camera (already cropped, in [0, 1]).
  torch::Tensor Features(const torch::Tensor& obs, const std::vector<torch::Tensor>& images);
  // The UNet's global condition: features, flattened condition (B, H_c*A) and flag (B, 1).
  torch::Tensor GlobalCondition(const torch::Tensor& features, const torch::Tensor& condition,
                                const torch::Tensor& flag);
  // With condition_input "sequence": the condition as UNet input channels at
  // the time steps it describes, (B, H_p, A + 1): actions 0..H_c-1 and a
  // presence channel (the flag there, 0 elsewhere). Undefined for "global".
  torch::Tensor LocalCondition(const torch::Tensor& condition, const torch::Tensor& flag) const;
  PolicyConfig config;
  PolicyLayout layout;
  int feature_dim = 0, condition_dim = 0;
  Unet unet{nullptr};
  std::vector<ImageEncoder> encoders;
  torch::nn::Sequential critical{nullptr};  // features -> H_p logits
};
TORCH_MODULE(DiffusionModel);

// DDPM forward noising, DDIM sampling with classifier-free guidance.
class Diffusion {
 public:
  explicit Diffusion(const PolicyConfig& c);
  // x_t = sqrt(abar_t) x0 + sqrt(1 - abar_t) noise, t per batch row.
  torch::Tensor AddNoise(const torch::Tensor& x0, const torch::Tensor& noise,
                         const torch::Tensor& t) const;
  // Samples (B, H_p, A) normalised actions. With `condition` (B, H_c*A),
  // runs the conditional and unconditional estimate in one batch and
  // combines them with weight w.
  torch::Tensor Sample(DiffusionModel& model, const torch::Tensor& features,
                       const torch::Tensor* condition, double w, at::Generator& gen) const;
  const NoiseSchedule& schedule() const { return schedule_; }

 private:
  NoiseSchedule schedule_;
  std::vector<int> timesteps_;
  torch::Tensor sqrt_abar_, sqrt_one_minus_abar_;
  int horizon_ = 0;
};

// Images of one camera for a batch: (B, T_o, H, W, 3) uint8 -> (B, T_o, 3, h, w)
// float in [0, 1], cropped to crop_fraction at (top, left) offsets per batch
// row (random in training, centred at inference).
torch::Tensor CropImages(const torch::Tensor& frames_u8, int crop_h, int crop_w,
                         const std::vector<std::pair<int, int>>& offsets);

}  // namespace sail::policy::detail
