// A policy's network as training, loading and packing see it, whatever its
// backbone (PolicyConfig::backbone): the module that holds its parameters
// and its training loss on a batch of windows. Private to policy/src.
//
//   diffusion  DiffusionModel (model.h) and its noise schedule: noise
//              prediction with the future-action condition dropped with
//              probability 1 - p_cond, plus the critical head.
//   act        ActModel (act_model.h): the CVAE's L1 + beta KL loss over the
//              chunk's steps that exist, plus the critical head.
#pragma once

#include <torch/torch.h>

#include <memory>
#include <string>
#include <vector>

#include "act_model.h"
#include "model.h"
#include "sail/policy/config.h"
#include "sail/policy/training_set.h"

namespace sail::policy::detail {

// One batch of training windows as tensors, normalised.
struct Batch {
  torch::Tensor obs, actions, critical;  // (B, T_o, D), (B, H_p, A), (B, H_p)
  // (B, H_p) bool, true where the step lies past its demo's end: the
  // window's actions there repeat the last one (edge padding).
  torch::Tensor pad;
  std::vector<torch::Tensor> images;  // per camera (B, T_o, 3, h, w)
};

struct NetworkLoss {
  torch::Tensor total;  // what a gradient step minimises
  // The learning curve's loss, the critical term left out: the noise MSE
  // (diffusion), L1 + beta KL (ACT).
  torch::Tensor reported;
};

class Network {
 public:
  virtual ~Network() = default;
  virtual torch::nn::Module& module() = 0;
  // The training objective on `batch`. Its random draws (noise, diffusion
  // steps, condition dropout, z) come from LibTorch's global generator.
  virtual NetworkLoss Loss(const Batch& batch) = 0;
};

class DiffusionNetwork : public Network {
 public:
  DiffusionNetwork(const PolicyConfig& c, const PolicyLayout& l);
  torch::nn::Module& module() override { return *model; }
  NetworkLoss Loss(const Batch& batch) override;
  PolicyConfig config;
  DiffusionModel model;
  Diffusion diffusion;
};

class ActNetwork : public Network {
 public:
  ActNetwork(const PolicyConfig& c, const PolicyLayout& l);
  torch::nn::Module& module() override { return *model; }
  NetworkLoss Loss(const Batch& batch) override;
  // ACT sees the T_o observation rows as one vector: (B, T_o, D) -> (B, T_o * D).
  static torch::Tensor FlatObservation(const torch::Tensor& obs);
  PolicyConfig config;
  ActModel model;
};

// The network config.backbone names. Throws sail::Error for a config the
// backbone cannot be built from.
std::unique_ptr<Network> BuildNetwork(const PolicyConfig& config, const PolicyLayout& layout);

// Reads a module archive into `to` through a scratch network built with
// `config` and `layout` (the architecture the archive was saved from), then
// copies parameter by parameter. LibTorch's Module::load would replace a
// parameter of another shape silently (the mismatch surfacing later as an
// obscure shape error, or not at all) and ignores parameters it does not
// know. `stored` is the archive's precision (kHalf for packed checkpoints);
// `to` keeps its own. Throws sail::Error "<where>: ..." when a parameter is
// missing, has another shape or is not finite, or the archive has others.
void LoadParameters(torch::serialize::InputArchive& archive, const PolicyConfig& config,
                    const PolicyLayout& layout, torch::nn::Module& to, const std::string& where,
                    torch::Dtype stored = torch::kFloat);
// The same from the archive file at `path`; also throws when it is unreadable.
void LoadParameters(const std::string& path, const PolicyConfig& config, const PolicyLayout& layout,
                    torch::nn::Module& to, const std::string& where,
                    torch::Dtype stored = torch::kFloat);

}  // namespace sail::policy::detail
