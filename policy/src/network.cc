#include "network.h"

#include "sail/common/check.h"

namespace sail::policy::detail {

DiffusionNetwork::DiffusionNetwork(const PolicyConfig& c, const PolicyLayout& l)
    : config(c), model(c, l), diffusion(c) {}

NetworkLoss DiffusionNetwork::Loss(const Batch& batch) {
  const PolicyConfig& c = config;
  const int64_t b = batch.actions.size(0);
  const torch::Tensor features = model->Features(batch.obs, batch.images);
  const torch::Tensor flag = torch::bernoulli(torch::full({b, 1}, c.p_cond));
  const torch::Tensor cond =
      batch.actions.slice(1, 0, c.cond_horizon).reshape({b, -1}) * flag;  // zeros: the null token
  const torch::Tensor global = model->GlobalCondition(features, cond, flag);
  const torch::Tensor noise = torch::randn_like(batch.actions);
  const torch::Tensor t = torch::randint(0, c.train_diffusion_steps, {b}, torch::kInt64);
  const torch::Tensor eps = model->unet->forward(diffusion.AddNoise(batch.actions, noise, t), t,
                                                 global, model->LocalCondition(cond, flag));
  NetworkLoss out;
  out.reported = torch::mse_loss(eps, noise);
  out.total = out.reported;
  if (c.critical_head)
    out.total = out.total +
                c.critical_loss_weight * torch::binary_cross_entropy_with_logits(
                                             model->critical->forward(features), batch.critical);
  return out;
}

ActNetwork::ActNetwork(const PolicyConfig& c, const PolicyLayout& l)
    : config(c), model(ActConfigFor(c), c.obs_horizon * l.obs_dim, l.action_dim) {
  SAIL_THROW_UNLESS(l.cameras.empty(), "backbone 'act' observes low-dimensional keys only");
}

torch::Tensor ActNetwork::FlatObservation(const torch::Tensor& obs) {
  return obs.reshape({obs.size(0), -1});
}

NetworkLoss ActNetwork::Loss(const Batch& batch) {
  const ActOutput out = model->forward(FlatObservation(batch.obs), batch.actions, batch.pad);
  const ActConfig& c = model->config;
  const ActLoss l = ComputeActLoss(out, batch.actions, batch.pad,
                                   config.critical_head ? batch.critical : torch::Tensor(), c);
  NetworkLoss loss;
  loss.total = l.total;
  loss.reported = l.l1 + c.kl_weight * l.kl;
  return loss;
}

std::unique_ptr<Network> BuildNetwork(const PolicyConfig& config, const PolicyLayout& layout) {
  switch (config.backbone) {
    case Backbone::kAct:
      return std::make_unique<ActNetwork>(config, layout);
    case Backbone::kDiffusion:
      break;
  }
  return std::make_unique<DiffusionNetwork>(config, layout);
}

void LoadParameters(torch::serialize::InputArchive& archive, const PolicyConfig& config,
                    const PolicyLayout& layout, torch::nn::Module& to, const std::string& where,
                    torch::Dtype stored) {
  // Load into the archive's own architecture and precision first (Module's
  // load reuses a parameter's storage: another precision would be read as
  // garbage).
  const std::unique_ptr<Network> scratch = BuildNetwork(config, layout);
  torch::nn::Module& source = scratch->module();
  source.to(stored);
  try {
    source.load(archive);
  } catch (const c10::Error& e) {
    SAIL_THROW(where << ": " << e.what_without_backtrace());
  } catch (const std::exception& e) {
    // TorchScript's own errors (a corrupt archive's code) are not c10::Error.
    SAIL_THROW(where << ": " << e.what());
  }
  // Then copy, every parameter present with its shape.
  const auto from = source.named_parameters();
  auto into = to.named_parameters();
  torch::NoGradGuard no_grad;
  for (auto& p : into) {
    const torch::Tensor* f = from.find(p.key());
    SAIL_THROW_UNLESS(f != nullptr, where << ": parameter " << p.key()
                                          << " is missing there (another architecture)");
    SAIL_THROW_UNLESS(f->sizes() == p.value().sizes(),
                      where << ": parameter " << p.key() << " is " << f->sizes() << " there, "
                            << p.value().sizes() << " here (another architecture)");
    SAIL_THROW_UNLESS(f->dtype() == stored, where << ": parameter " << p.key() << " is stored as "
                                                  << f->dtype() << ", expected " << stored);
    p.value().copy_(*f);
    SAIL_THROW_UNLESS(torch::isfinite(p.value()).all().item<bool>(),
                      where << ": parameter " << p.key() << " has non-finite values");
  }
  SAIL_THROW_UNLESS(from.size() == into.size(), where << ": it has " << from.size()
                                                      << " parameters, this model " << into.size()
                                                      << " (another architecture)");
}

void LoadParameters(const std::string& path, const PolicyConfig& config, const PolicyLayout& layout,
                    torch::nn::Module& to, const std::string& where, torch::Dtype stored) {
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path);
  } catch (const c10::Error& e) {
    SAIL_THROW(where << ": " << e.what_without_backtrace());
  } catch (const std::exception& e) {
    SAIL_THROW(where << ": " << e.what());
  }
  LoadParameters(archive, config, layout, to, where, stored);
}

}  // namespace sail::policy::detail
