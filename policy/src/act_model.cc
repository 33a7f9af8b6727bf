#include "act_model.h"

#include <cmath>

#include "sail/common/check.h"

namespace sail::policy::detail {
namespace {

namespace nn = torch::nn;

// The fixed sinusoidal position table of the transformer paper, (n, 1, dim).
torch::Tensor SinusoidTable(int n, int dim) {
  torch::Tensor table = torch::zeros({n, dim});
  for (int p = 0; p < n; ++p)
    for (int i = 0; i < dim; ++i) {
      const double angle = p / std::pow(10000.0, 2.0 * (i / 2) / dim);
      table[p][i] = i % 2 == 0 ? std::sin(angle) : std::cos(angle);
    }
  return table.unsqueeze(1);
}

nn::TransformerEncoder Encoder(const ActConfig& c, int layers) {
  return nn::TransformerEncoder(nn::TransformerEncoderOptions(
      nn::TransformerEncoderLayer(nn::TransformerEncoderLayerOptions(c.hidden_dim, c.heads)
                                      .dim_feedforward(c.feedforward_dim)
                                      .dropout(c.dropout)),
      layers));
}

}  // namespace

ActConfig ActConfigFor(const PolicyConfig& c) {
  ActConfig a;
  static_cast<ActSettings&>(a) = c.act;
  a.chunk = c.pred_horizon;
  a.critical_loss_weight = c.critical_loss_weight;  // without a head, no labels and no term
  return a;
}

void CheckActConfig(const ActConfig& c) {
  SAIL_THROW_UNLESS(c.chunk >= 1, "act: chunk must be >= 1, got " << c.chunk);
  CheckActSettings(c);
  SAIL_THROW_UNLESS(c.critical_loss_weight >= 0, "act: critical_loss_weight must be >= 0");
}

ActModelImpl::ActModelImpl(const ActConfig& c, int obs_dim_, int action_dim_)
    : config(c), obs_dim(obs_dim_), action_dim(action_dim_) {
  CheckActConfig(c);
  SAIL_THROW_UNLESS(obs_dim >= 1 && action_dim >= 1,
                    "act: observation and action dimensions must be >= 1, got "
                        << obs_dim << " and " << action_dim);
  const int h = c.hidden_dim;
  cls = register_module("cls", nn::Embedding(1, h));
  encoder_obs = register_module("encoder_obs", nn::Linear(obs_dim, h));
  encoder_action = register_module("encoder_action", nn::Linear(action_dim, h));
  posterior = register_module("posterior", Encoder(c, c.encoder_layers));
  latent_out = register_module("latent_out", nn::Linear(h, 2 * c.latent_dim));
  encoder_positions = register_buffer("encoder_positions", SinusoidTable(2 + c.chunk, h));
  latent_in = register_module("latent_in", nn::Linear(c.latent_dim, h));
  decoder_obs = register_module("decoder_obs", nn::Linear(obs_dim, h));
  memory_positions = register_module("memory_positions", nn::Embedding(2, h));
  queries = register_module("queries", nn::Embedding(c.chunk, h));
  memory_encoder = register_module("memory_encoder", Encoder(c, c.encoder_layers));
  decoder = register_module(
      "decoder", nn::TransformerDecoder(nn::TransformerDecoderOptions(
                     nn::TransformerDecoderLayer(nn::TransformerDecoderLayerOptions(h, c.heads)
                                                     .dim_feedforward(c.feedforward_dim)
                                                     .dropout(c.dropout)),
                     c.decoder_layers)));
  action_head = register_module("action_head", nn::Linear(h, action_dim));
  critical_head = register_module("critical_head", nn::Linear(h, 1));
}

ActOutput ActModelImpl::forward(const torch::Tensor& obs, const torch::Tensor& actions,
                                const torch::Tensor& pad, at::Generator* gen) {
  SAIL_THROW_UNLESS(obs.dim() == 2 && obs.size(1) == obs_dim,
                    "act: observations must be (B, " << obs_dim << "), got " << obs.sizes());
  const int64_t b = obs.size(0), k = config.chunk;
  ActOutput out;
  torch::Tensor z;
  if (actions.defined()) {
    // The posterior of z given the demonstrated chunk (CLS token's output).
    SAIL_THROW_UNLESS(actions.dim() == 3 && actions.size(0) == b && actions.size(1) == k &&
                          actions.size(2) == action_dim,
                      "act: actions must be (" << b << ", " << k << ", " << action_dim << "), got "
                                               << actions.sizes());
    SAIL_THROW_UNLESS(pad.defined() && pad.sizes() == torch::IntArrayRef({b, k}),
                      "act: the padding mask must be (" << b << ", " << k << ")");
    const torch::Tensor tokens =
        torch::cat({cls->weight.unsqueeze(0).expand({b, 1, config.hidden_dim}),
                    encoder_obs(obs).unsqueeze(1), encoder_action(actions)},
                   1)
            .transpose(0, 1) +
        encoder_positions;
    const torch::Tensor mask = torch::cat(
        {torch::zeros({b, 2}, pad.options().dtype(torch::kBool)), pad.to(torch::kBool)}, 1);
    const torch::Tensor latent = latent_out(posterior->forward(tokens, torch::Tensor(), mask)[0]);
    out.mu = latent.narrow(1, 0, config.latent_dim);
    out.logvar = latent.narrow(1, config.latent_dim, config.latent_dim);
    const torch::Tensor eps =
        gen ? torch::randn(out.mu.sizes(), *gen, out.mu.options()) : torch::randn_like(out.mu);
    z = out.mu + torch::exp(0.5 * out.logvar) * eps;
  } else {
    z = torch::zeros({b, config.latent_dim}, obs.options());
  }
  // The decoder side: [z, observation] tokens, K queries attending to them.
  const torch::Tensor memory_tokens =
      torch::stack({latent_in(z), decoder_obs(obs)}, 0) + memory_positions->weight.unsqueeze(1);
  const torch::Tensor memory = memory_encoder(memory_tokens);
  const torch::Tensor tgt = queries->weight.unsqueeze(1).expand({k, b, config.hidden_dim});
  const torch::Tensor decoded = decoder(tgt, memory).transpose(0, 1);  // (B, K, H)
  out.actions = action_head(decoded);
  out.critical = critical_head(decoded).squeeze(-1);
  return out;
}

torch::Tensor GaussianKl(const torch::Tensor& mu, const torch::Tensor& logvar) {
  return (-0.5 * (1 + logvar - mu.pow(2) - logvar.exp())).sum(-1).mean();
}

ActLoss ComputeActLoss(const ActOutput& out, const torch::Tensor& target, const torch::Tensor& pad,
                       const torch::Tensor& critical_labels, const ActConfig& c) {
  SAIL_THROW_UNLESS(
      out.mu.defined() && out.logvar.defined(),
      "act: the loss needs the posterior (a forward pass with the demonstrated chunk)");
  const torch::Tensor valid = pad.logical_not().to(out.actions.dtype());  // (B, K)
  const torch::Tensor count = valid.sum().clamp_min(1.0);
  ActLoss l;
  l.l1 = ((out.actions - target).abs() * valid.unsqueeze(-1)).sum() / (count * target.size(2));
  l.kl = GaussianKl(out.mu, out.logvar);
  l.total = l.l1 + c.kl_weight * l.kl;
  if (critical_labels.defined()) {
    l.critical = (torch::binary_cross_entropy_with_logits(out.critical, critical_labels, {}, {},
                                                          at::Reduction::None) *
                  valid)
                     .sum() /
                 count;
    l.total = l.total + c.critical_loss_weight * l.critical;
  } else {
    l.critical = torch::zeros({}, out.actions.options());
  }
  return l;
}

}  // namespace sail::policy::detail
