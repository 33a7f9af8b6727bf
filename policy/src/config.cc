#include "sail/policy/config.h"

#include <cmath>

#include "sail/common/check.h"
#include "sail/common/yaml.h"

namespace sail::policy {

void CheckPolicyConfig(const PolicyConfig& c) {
  // Every size that allocates is bounded first, so a corrupt or hostile
  // policy.json or config fails here with its field named instead of asking
  // the allocator for terabytes. The bounds are far above any policy that
  // trains or runs on this class of machine.
  const auto in_range = [](const char* field, long long value, long long lo, long long hi) {
    SAIL_THROW_UNLESS(value >= lo && value <= hi,
                      field << " must be in [" << lo << ", " << hi << "], got " << value);
  };
  in_range("pred_horizon", c.pred_horizon, 4, 256);
  in_range("the number of down_dims levels", static_cast<long long>(c.down_dims.size()), 2, 6);
  for (int d : c.down_dims) in_range("down_dims entries", d, 1, 4096);
  in_range("kernel_size", c.kernel_size, 1, 31);
  in_range("group_norm_groups", c.group_norm_groups, 1, 64);
  in_range("step_embed_dim", c.step_embed_dim, 8, 4096);
  in_range("image_feature_dim", c.image_feature_dim, 1, 4096);
  in_range("the number of cameras", static_cast<long long>(c.cameras.size()), 0, 8);
  in_range("the number of obs_keys", static_cast<long long>(c.obs_keys.size()), 0, 64);
  in_range("train_diffusion_steps", c.train_diffusion_steps, 1, 10000);
  in_range("batch_size", c.batch_size, 1, 65536);
  in_range("gripper_event_window", c.gripper_event_window, 0, 1000);
  SAIL_THROW_UNLESS(!c.obs_keys.empty() || !c.cameras.empty(), "policy observes nothing");
  SAIL_THROW_UNLESS(c.obs_horizon >= 1 && c.obs_horizon <= 16, "obs_horizon must be in [1, 16]");
  SAIL_THROW_UNLESS(c.pred_horizon >= 4 && c.pred_horizon % 4 == 0,
                    "pred_horizon must be a positive multiple of 4 (the UNet halves it twice), got "
                        << c.pred_horizon);
  SAIL_THROW_UNLESS(c.cond_horizon >= 0 && c.cond_horizon < c.pred_horizon,
                    "cond_horizon must be in [0, pred_horizon)");
  CheckActionPositions(c);
  if (c.backbone == Backbone::kAct) {
    CheckActSettings(c.act);
    SAIL_THROW_UNLESS(c.cameras.empty(),
                      "backbone 'act' observes low-dimensional keys only: drop 'cameras' or use "
                      "backbone 'diffusion'");
  }
  SAIL_THROW_UNLESS(c.awe_error_m > 0, "awe_error_m must be positive");
  SAIL_THROW_UNLESS(c.normalizer_min_range >= 0, "normalizer_min_range must be >= 0");
  SAIL_THROW_UNLESS(c.down_dims.size() >= 2, "down_dims needs at least two levels");
  for (int d : c.down_dims)
    SAIL_THROW_UNLESS(d > 0 && d % c.group_norm_groups == 0,
                      "down_dims must be multiples of group_norm_groups (" << c.group_norm_groups
                                                                           << "), got " << d);
  SAIL_THROW_UNLESS(c.kernel_size % 2 == 1 && c.kernel_size >= 1, "kernel_size must be odd");
  SAIL_THROW_UNLESS(c.step_embed_dim >= 8 && c.step_embed_dim % 2 == 0,
                    "step_embed_dim must be even and >= 8");
  SAIL_THROW_UNLESS(c.p_cond >= 0 && c.p_cond <= 1, "p_cond must be in [0, 1]");
  SAIL_THROW_UNLESS(c.inference_steps >= 1 && c.inference_steps <= c.train_diffusion_steps,
                    "need 1 <= inference_steps <= train_diffusion_steps");
  SAIL_THROW_UNLESS(c.batch_size >= 1 && c.train_steps >= 1, "batch_size and train_steps >= 1");
  SAIL_THROW_UNLESS(c.learning_rate > 0 && c.weight_decay >= 0, "bad learning rate or decay");
  SAIL_THROW_UNLESS(c.adam_betas.size() == 2 && c.adam_betas[0] >= 0 && c.adam_betas[0] < 1 &&
                        c.adam_betas[1] >= 0 && c.adam_betas[1] < 1,
                    "adam_betas must be two numbers in [0, 1) (beta1, beta2)");
  SAIL_THROW_UNLESS(c.critical_loss_weight >= 0, "critical_loss_weight must be >= 0");
  SAIL_THROW_UNLESS(c.ema_power > 0, "ema_power must be positive");
  SAIL_THROW_UNLESS(c.ema_max_decay >= 0 && c.ema_max_decay < 1, "ema_max_decay must be in [0, 1)");
  in_range("val_windows", c.val_windows, 1, 65536);
  in_range("log_every", c.log_every, 1, 1000000);
  SAIL_THROW_UNLESS(c.val_fraction >= 0 && c.val_fraction < 1, "val_fraction must be in [0, 1)");
  SAIL_THROW_UNLESS(c.crop_fraction > 0.5 && c.crop_fraction <= 1.0,
                    "crop_fraction must be in (0.5, 1]");
  SAIL_THROW_UNLESS(c.threads >= 1 && c.threads <= 64, "threads must be in [1, 64]");
}

void CheckActSettings(const ActSettings& a) {
  const auto in_range = [](const char* field, long long value, long long lo, long long hi) {
    SAIL_THROW_UNLESS(value >= lo && value <= hi,
                      "act." << field << " must be in [" << lo << ", " << hi << "], got " << value);
  };
  in_range("hidden_dim", a.hidden_dim, 1, 4096);
  in_range("heads", a.heads, 1, 64);
  in_range("encoder_layers", a.encoder_layers, 1, 32);
  in_range("decoder_layers", a.decoder_layers, 1, 32);
  in_range("feedforward_dim", a.feedforward_dim, 1, 16384);
  in_range("latent_dim", a.latent_dim, 1, 1024);
  SAIL_THROW_UNLESS(a.hidden_dim % a.heads == 0, "act.hidden_dim (" << a.hidden_dim
                                                                    << ") must be a multiple of "
                                                                       "act.heads ("
                                                                    << a.heads << ")");
  // The transformers' weights (the CVAE encoder's and the decoder side's
  // encoder, the decoder's self- and cross-attention), bounded before any
  // is allocated: the reference ACT has about 80 M.
  const double h = a.hidden_dim, ff = a.feedforward_dim;
  const double weights = 2.0 * a.encoder_layers * (4 * h * h + 2 * h * ff) +
                         a.decoder_layers * (8 * h * h + 2 * h * ff);
  SAIL_THROW_UNLESS(weights <= 2e8, "act: hidden_dim " << a.hidden_dim << ", feedforward_dim "
                                                       << a.feedforward_dim << " and "
                                                       << a.encoder_layers + a.decoder_layers
                                                       << " layers make about " << weights / 1e6
                                                       << " M weights, more than 200 M");
  SAIL_THROW_UNLESS(a.dropout >= 0 && a.dropout < 1,
                    "act.dropout must be in [0, 1), got " << a.dropout);
  SAIL_THROW_UNLESS(a.kl_weight >= 0 && std::isfinite(a.kl_weight),
                    "act.kl_weight must be >= 0, got " << a.kl_weight);
}

void CheckActionPositions(const PolicyConfig& c) {
  SAIL_THROW_UNLESS(
      c.action_positions == ActionPositions::kWorld || c.action_source != ActionSource::kAggregated,
      "action_positions 'relative' does not apply to 'aggregated' actions (they are "
      "displacements already)");
}

PolicyConfig LoadPolicyConfig(const std::string& path) {
  const YAML::Node n = yaml::LoadFile(path, "policy config");
  yaml::CheckKeys(n,
                  {"backbone",
                   "act",
                   "obs_keys",
                   "cameras",
                   "crop_fraction",
                   "image_feature_dim",
                   "obs_horizon",
                   "pred_horizon",
                   "cond_horizon",
                   "action_source",
                   "action_positions",
                   "awe_error_m",
                   "normalizer_min_range",
                   "down_dims",
                   "kernel_size",
                   "group_norm_groups",
                   "step_embed_dim",
                   "p_cond",
                   "condition_input",
                   "critical_head",
                   "critical_labels",
                   "gripper_event_window",
                   "train_diffusion_steps",
                   "inference_steps",
                   "batch_size",
                   "train_steps",
                   "learning_rate",
                   "weight_decay",
                   "adam_betas",
                   "warmup_steps",
                   "critical_loss_weight",
                   "ema_power",
                   "ema_max_decay",
                   "val_fraction",
                   "val_every",
                   "val_windows",
                   "log_every",
                   "checkpoint_every",
                   "seed",
                   "threads"},
                  path, "policy config");
  PolicyConfig c;
  using yaml::GetOr;
  c.backbone = GetOr(n, "backbone", path, c.backbone);
  if (const YAML::Node a = n["act"]) {
    yaml::CheckKeys(a,
                    {"hidden_dim", "heads", "encoder_layers", "decoder_layers", "feedforward_dim",
                     "latent_dim", "dropout", "kl_weight"},
                    path, "act");
    SAIL_THROW_UNLESS(c.backbone == Backbone::kAct, yaml::Where(path, a)
                                                        << ": 'act' settings need backbone: act");
    c.act.hidden_dim = GetOr(a, "hidden_dim", path, c.act.hidden_dim);
    c.act.heads = GetOr(a, "heads", path, c.act.heads);
    c.act.encoder_layers = GetOr(a, "encoder_layers", path, c.act.encoder_layers);
    c.act.decoder_layers = GetOr(a, "decoder_layers", path, c.act.decoder_layers);
    c.act.feedforward_dim = GetOr(a, "feedforward_dim", path, c.act.feedforward_dim);
    c.act.latent_dim = GetOr(a, "latent_dim", path, c.act.latent_dim);
    c.act.dropout = GetOr(a, "dropout", path, c.act.dropout);
    c.act.kl_weight = GetOr(a, "kl_weight", path, c.act.kl_weight);
  }
  c.obs_keys = GetOr(n, "obs_keys", path, c.obs_keys);
  c.cameras = GetOr(n, "cameras", path, c.cameras);
  c.crop_fraction = GetOr(n, "crop_fraction", path, c.crop_fraction);
  c.image_feature_dim = GetOr(n, "image_feature_dim", path, c.image_feature_dim);
  c.obs_horizon = GetOr(n, "obs_horizon", path, c.obs_horizon);
  c.pred_horizon = GetOr(n, "pred_horizon", path, c.pred_horizon);
  c.cond_horizon = GetOr(n, "cond_horizon", path, c.cond_horizon);
  c.action_source = GetOr(n, "action_source", path, c.action_source);
  c.action_positions = GetOr(n, "action_positions", path, c.action_positions);
  c.awe_error_m = GetOr(n, "awe_error_m", path, c.awe_error_m);
  c.normalizer_min_range = GetOr(n, "normalizer_min_range", path, c.normalizer_min_range);
  c.down_dims = GetOr(n, "down_dims", path, c.down_dims);
  c.kernel_size = GetOr(n, "kernel_size", path, c.kernel_size);
  c.group_norm_groups = GetOr(n, "group_norm_groups", path, c.group_norm_groups);
  c.step_embed_dim = GetOr(n, "step_embed_dim", path, c.step_embed_dim);
  c.p_cond = GetOr(n, "p_cond", path, c.p_cond);
  c.condition_input = GetOr(n, "condition_input", path, c.condition_input);
  c.critical_head = GetOr(n, "critical_head", path, c.critical_head);
  c.critical_labels = GetOr(n, "critical_labels", path, c.critical_labels);
  c.gripper_event_window = GetOr(n, "gripper_event_window", path, c.gripper_event_window);
  c.train_diffusion_steps = GetOr(n, "train_diffusion_steps", path, c.train_diffusion_steps);
  c.inference_steps = GetOr(n, "inference_steps", path, c.inference_steps);
  c.batch_size = GetOr(n, "batch_size", path, c.batch_size);
  c.train_steps = GetOr(n, "train_steps", path, c.train_steps);
  c.learning_rate = GetOr(n, "learning_rate", path, c.learning_rate);
  c.weight_decay = GetOr(n, "weight_decay", path, c.weight_decay);
  c.adam_betas = GetOr(n, "adam_betas", path, c.adam_betas);
  c.warmup_steps = GetOr(n, "warmup_steps", path, c.warmup_steps);
  c.critical_loss_weight = GetOr(n, "critical_loss_weight", path, c.critical_loss_weight);
  c.ema_power = GetOr(n, "ema_power", path, c.ema_power);
  c.ema_max_decay = GetOr(n, "ema_max_decay", path, c.ema_max_decay);
  c.val_fraction = GetOr(n, "val_fraction", path, c.val_fraction);
  c.val_every = GetOr(n, "val_every", path, c.val_every);
  c.val_windows = GetOr(n, "val_windows", path, c.val_windows);
  c.log_every = GetOr(n, "log_every", path, c.log_every);
  c.checkpoint_every = GetOr(n, "checkpoint_every", path, c.checkpoint_every);
  c.seed = GetOr(n, "seed", path, c.seed);
  c.threads = GetOr(n, "threads", path, c.threads);
  try {
    CheckPolicyConfig(c);
  } catch (const Error& e) {
    SAIL_THROW("policy config '" << path << "': " << e.what());
  }
  return c;
}

}  // namespace sail::policy
