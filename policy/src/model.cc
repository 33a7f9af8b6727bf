#include "model.h"

#include "tensor_convert.h"

#include <cmath>

#include "sail/common/check.h"

namespace sail::policy::detail {

namespace F = torch::nn::functional;

at::Tensor MatrixToTensor(const Eigen::MatrixXd& m) {
  torch::Tensor t = torch::empty({m.rows(), m.cols()}, torch::kFloat32);
  float* p = t.data_ptr<float>();
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index k = 0; k < m.cols(); ++k) p[r * m.cols() + k] = static_cast<float>(m(r, k));
  return t;
}

Eigen::MatrixXd TensorToMatrix(const at::Tensor& t2d) {
  const torch::Tensor c = t2d.to(torch::kFloat64).contiguous();
  Eigen::MatrixXd m(c.size(0), c.size(1));
  const double* p = c.data_ptr<double>();
  for (int64_t r = 0; r < c.size(0); ++r)
    for (int64_t k = 0; k < c.size(1); ++k) m(r, k) = p[r * c.size(1) + k];
  return m;
}

torch::Tensor SinusoidalEmbedding(const torch::Tensor& t, int dim) {
  const int half = dim / 2;
  const double scale = std::log(10000.0) / (half - 1);
  const torch::Tensor freqs = torch::exp(torch::arange(half, torch::kFloat32) * -scale);
  const torch::Tensor args = t.to(torch::kFloat32).unsqueeze(1) * freqs.unsqueeze(0);
  return torch::cat({args.sin(), args.cos()}, 1);
}

// ------------------------------------------------------------ blocks

Conv1dBlockImpl::Conv1dBlockImpl(int in, int out, int kernel, int groups)
    : conv(register_module(
          "conv",
          torch::nn::Conv1d(torch::nn::Conv1dOptions(in, out, kernel).padding(kernel / 2)))),
      norm(register_module("norm",
                           torch::nn::GroupNorm(torch::nn::GroupNormOptions(groups, out)))) {}

torch::Tensor Conv1dBlockImpl::forward(const torch::Tensor& x) {
  return torch::mish(norm(conv(x)));
}

ResBlock1dImpl::ResBlock1dImpl(int in, int out, int cond_dim, int kernel, int groups)
    : block0(register_module("block0", Conv1dBlock(in, out, kernel, groups))),
      block1(register_module("block1", Conv1dBlock(out, out, kernel, groups))),
      film(register_module("film", torch::nn::Linear(cond_dim, 2 * out))),
      out_channels(out) {
  if (in != out)
    residual = register_module("residual", torch::nn::Conv1d(torch::nn::Conv1dOptions(in, out, 1)));
}

torch::Tensor ResBlock1dImpl::Film(const torch::Tensor& cond) {
  return film(torch::mish(cond)).view({-1, 2, out_channels, 1});
}

torch::Tensor ResBlock1dImpl::Apply(const torch::Tensor& x, const torch::Tensor& e) {
  // FiLM: per-channel scale and bias.
  const torch::Tensor h = block1(torch::addcmul(e.select(1, 1), e.select(1, 0), block0(x)));
  return h + (residual ? residual(x) : x);
}

// ------------------------------------------------------------ UNet

UnetImpl::UnetImpl(int action_dim, int global_cond_dim, int local_dim, const PolicyConfig& c)
    : step_dim(c.step_embed_dim) {
  step_fc0 = register_module("step_fc0", torch::nn::Linear(step_dim, 4 * step_dim));
  step_fc1 = register_module("step_fc1", torch::nn::Linear(4 * step_dim, step_dim));
  const int cond_dim = step_dim + global_cond_dim;
  const int k = c.kernel_size, g = c.group_norm_groups;
  std::vector<int> dims = {action_dim + local_dim};
  dims.insert(dims.end(), c.down_dims.begin(), c.down_dims.end());
  const int levels = static_cast<int>(c.down_dims.size());
  // Down: (dims[i] -> dims[i+1]) twice, halving the length except at the last level.
  for (int i = 0; i < levels; ++i) {
    Level l;
    l.a = register_module("down" + std::to_string(i) + "_a",
                          ResBlock1d(dims[i], dims[i + 1], cond_dim, k, g));
    l.b = register_module("down" + std::to_string(i) + "_b",
                          ResBlock1d(dims[i + 1], dims[i + 1], cond_dim, k, g));
    if (i < levels - 1) {
      l.resample = torch::nn::AnyModule(register_module(
          "down" + std::to_string(i) + "_resample",
          torch::nn::Conv1d(
              torch::nn::Conv1dOptions(dims[i + 1], dims[i + 1], 3).stride(2).padding(1))));
      l.has_resample = true;
    }
    down.push_back(std::move(l));
  }
  const int mid = dims.back();
  mid0 = register_module("mid0", ResBlock1d(mid, mid, cond_dim, k, g));
  mid1 = register_module("mid1", ResBlock1d(mid, mid, cond_dim, k, g));
  // Up: back through the levels but the first, doubling the length, with skips.
  for (int i = levels - 1; i >= 1; --i) {
    Level l;
    const int out = dims[i], in = dims[i + 1];
    l.a = register_module("up" + std::to_string(i) + "_a", ResBlock1d(2 * in, out, cond_dim, k, g));
    l.b = register_module("up" + std::to_string(i) + "_b", ResBlock1d(out, out, cond_dim, k, g));
    l.resample = torch::nn::AnyModule(
        register_module("up" + std::to_string(i) + "_resample",
                        torch::nn::ConvTranspose1d(
                            torch::nn::ConvTranspose1dOptions(out, out, 4).stride(2).padding(1))));
    l.has_resample = true;
    up.push_back(std::move(l));
  }
  final_block = register_module("final_block", Conv1dBlock(dims[1], dims[1], k, g));
  final_conv = register_module("final_conv",
                               torch::nn::Conv1d(torch::nn::Conv1dOptions(dims[1], action_dim, 1)));
}

std::vector<ResBlock1d> UnetImpl::Blocks() const {
  std::vector<ResBlock1d> blocks;
  for (const auto& l : down) blocks.insert(blocks.end(), {l.a, l.b});
  blocks.insert(blocks.end(), {mid0, mid1});
  for (const auto& l : up) blocks.insert(blocks.end(), {l.a, l.b});
  return blocks;
}

torch::Tensor UnetImpl::Condition(const torch::Tensor& step, const torch::Tensor& global_cond) {
  const torch::Tensor s = step_fc1(torch::mish(step_fc0(SinusoidalEmbedding(step, step_dim))));
  return torch::cat({s, global_cond}, 1);
}

torch::Tensor UnetImpl::forward(const torch::Tensor& sample, const torch::Tensor& step,
                                const torch::Tensor& global_cond, const torch::Tensor& local) {
  return ForwardWithFilms(sample, Films(step, global_cond), local);
}

std::vector<torch::Tensor> UnetImpl::Films(const torch::Tensor& step,
                                           const torch::Tensor& global_cond) {
  const torch::Tensor cond = Condition(step, global_cond);
  std::vector<torch::Tensor> films;
  for (auto& b : Blocks()) films.push_back(b->Film(cond));
  return films;
}

torch::Tensor UnetImpl::ForwardWithFilms(const torch::Tensor& sample,
                                         const std::vector<torch::Tensor>& films,
                                         const torch::Tensor& local) {
  torch::Tensor x = (local.defined() ? torch::cat({sample, local}, 2) : sample).transpose(1, 2);
  std::vector<ResBlock1d> blocks = Blocks();
  // Residual block k with its FiLM parameters.
  size_t k = 0;
  auto block = [&](const torch::Tensor& h) {
    const torch::Tensor out = blocks[k]->Apply(h, films[k]);
    ++k;
    return out;
  };
  std::vector<torch::Tensor> skips;
  for (auto& l : down) {
    x = block(block(x));
    skips.push_back(x);
    if (l.has_resample) x = l.resample.forward(x);
  }
  x = block(block(x));
  for (auto& l : up) {
    x = torch::cat({x, skips.back()}, 1);
    skips.pop_back();
    x = block(block(x));
    x = l.resample.forward(x);
  }
  return final_conv(final_block(x)).transpose(1, 2);
}

// ------------------------------------------------------------ images

namespace {

// conv3x3-GN-Mish-conv3x3-GN + x, Mish.
struct ResBlock2dImpl : torch::nn::Module {
  ResBlock2dImpl(int channels, int groups) {
    auto opts = torch::nn::Conv2dOptions(channels, channels, 3).padding(1);
    c0 = register_module("c0", torch::nn::Conv2d(opts));
    n0 = register_module("n0", torch::nn::GroupNorm(torch::nn::GroupNormOptions(groups, channels)));
    c1 = register_module("c1", torch::nn::Conv2d(opts));
    n1 = register_module("n1", torch::nn::GroupNorm(torch::nn::GroupNormOptions(groups, channels)));
  }
  torch::Tensor forward(const torch::Tensor& x) {
    return torch::mish(x + n1(c1(torch::mish(n0(c0(x))))));
  }
  torch::nn::Conv2d c0{nullptr}, c1{nullptr};
  torch::nn::GroupNorm n0{nullptr}, n1{nullptr};
};
TORCH_MODULE(ResBlock2d);

struct MishImpl : torch::nn::Module {
  torch::Tensor forward(const torch::Tensor& x) { return torch::mish(x); }
};
TORCH_MODULE(Mish);

}  // namespace

ImageEncoderImpl::ImageEncoderImpl(int feature_dim, int groups) {
  const int keypoint_maps = 32;
  trunk = register_module(
      "trunk", torch::nn::Sequential(
                   torch::nn::Conv2d(torch::nn::Conv2dOptions(3, 32, 5).stride(2).padding(2)),
                   torch::nn::GroupNorm(torch::nn::GroupNormOptions(groups, 32)), Mish(),
                   ResBlock2d(32, groups),
                   torch::nn::Conv2d(torch::nn::Conv2dOptions(32, 64, 3).stride(2).padding(1)),
                   torch::nn::GroupNorm(torch::nn::GroupNormOptions(groups, 64)), Mish(),
                   ResBlock2d(64, groups)));
  keypoints = register_module("keypoints",
                              torch::nn::Conv2d(torch::nn::Conv2dOptions(64, keypoint_maps, 1)));
  project = register_module("project", torch::nn::Linear(2 * keypoint_maps, feature_dim));
}

torch::Tensor ImageEncoderImpl::forward(const torch::Tensor& x) {
  const torch::Tensor maps = keypoints(trunk->forward(x));  // (B, K, h, w)
  const int64_t b = maps.size(0), k = maps.size(1), h = maps.size(2), w = maps.size(3);
  // Spatial softmax: the expected image coordinates of each map, in [-1, 1].
  const torch::Tensor p = torch::softmax(maps.view({b, k, h * w}), 2).view({b, k, h, w});
  const torch::Tensor ys = torch::linspace(-1, 1, h).view({1, 1, h, 1});
  const torch::Tensor xs = torch::linspace(-1, 1, w).view({1, 1, 1, w});
  const torch::Tensor ex = (p * xs).sum({2, 3}), ey = (p * ys).sum({2, 3});
  return project(torch::cat({ex, ey}, 1));
}

torch::Tensor CropImages(const torch::Tensor& frames, int crop_h, int crop_w,
                         const std::vector<std::pair<int, int>>& offsets) {
  std::vector<torch::Tensor> rows;
  for (int64_t i = 0; i < frames.size(0); ++i) {
    const auto [top, left] = offsets[static_cast<size_t>(i)];
    rows.push_back(frames[i].slice(1, top, top + crop_h).slice(2, left, left + crop_w));
  }
  // (B, T, h, w, 3) -> (B, T, 3, h, w) in [0, 1].
  return torch::stack(rows).permute({0, 1, 4, 2, 3}).to(torch::kFloat32).div(255.0);
}

// ------------------------------------------------------------ model

DiffusionModelImpl::DiffusionModelImpl(const PolicyConfig& c, const PolicyLayout& l)
    : config(c), layout(l) {
  feature_dim = c.obs_horizon * l.obs_dim +
                c.obs_horizon * c.image_feature_dim * static_cast<int>(l.cameras.size());
  condition_dim = c.cond_horizon * l.action_dim + 1;
  for (size_t i = 0; i < l.cameras.size(); ++i)
    encoders.push_back(register_module("camera" + std::to_string(i),
                                       ImageEncoder(c.image_feature_dim, c.group_norm_groups)));
  const int local_dim = c.condition_input == ConditionInput::kSequence ? l.action_dim + 1 : 0;
  unet = register_module("unet", Unet(l.action_dim, feature_dim + condition_dim, local_dim, c));
  if (c.critical_head)
    critical = register_module("critical",
                               torch::nn::Sequential(torch::nn::Linear(feature_dim, 256), Mish(),
                                                     torch::nn::Linear(256, c.pred_horizon)));
}

torch::Tensor DiffusionModelImpl::Features(const torch::Tensor& obs,
                                           const std::vector<torch::Tensor>& images) {
  std::vector<torch::Tensor> parts;
  const int64_t b = obs.size(0);
  if (layout.obs_dim > 0) parts.push_back(obs.reshape({b, -1}));
  for (size_t i = 0; i < encoders.size(); ++i) {
    const torch::Tensor& im = images[i];  // (B, T_o, 3, h, w)
    const torch::Tensor f = encoders[i]->forward(im.flatten(0, 1));
    parts.push_back(f.view({b, -1}));
  }
  return torch::cat(parts, 1);
}

torch::Tensor DiffusionModelImpl::GlobalCondition(const torch::Tensor& features,
                                                  const torch::Tensor& condition,
                                                  const torch::Tensor& flag) {
  return torch::cat({features, condition, flag}, 1);
}

torch::Tensor DiffusionModelImpl::LocalCondition(const torch::Tensor& condition,
                                                 const torch::Tensor& flag) const {
  if (config.condition_input != ConditionInput::kSequence) return {};
  const int64_t b = condition.size(0), hc = config.cond_horizon;
  const torch::Tensor head = torch::cat(
      {condition.view({b, hc, layout.action_dim}), flag.view({b, 1, 1}).expand({b, hc, 1})}, 2);
  return torch::cat({head, torch::zeros({b, config.pred_horizon - hc, layout.action_dim + 1})}, 1);
}

// ------------------------------------------------------------ diffusion

Diffusion::Diffusion(const PolicyConfig& c)
    : schedule_(NoiseSchedule::SquaredCosCapV2(c.train_diffusion_steps)),
      timesteps_(DdimTimesteps(c.train_diffusion_steps, c.inference_steps)),
      horizon_(c.pred_horizon) {
  std::vector<float> a, b;
  for (double abar : schedule_.alphas_cumprod) {
    a.push_back(static_cast<float>(std::sqrt(abar)));
    b.push_back(static_cast<float>(std::sqrt(1.0 - abar)));
  }
  sqrt_abar_ = torch::tensor(a);
  sqrt_one_minus_abar_ = torch::tensor(b);
}

torch::Tensor Diffusion::AddNoise(const torch::Tensor& x0, const torch::Tensor& noise,
                                  const torch::Tensor& t) const {
  return sqrt_abar_.index_select(0, t).view({-1, 1, 1}) * x0 +
         sqrt_one_minus_abar_.index_select(0, t).view({-1, 1, 1}) * noise;
}

torch::Tensor Diffusion::Sample(DiffusionModel& model, const torch::Tensor& features,
                                const torch::Tensor* condition, double w,
                                at::Generator& gen) const {
  const int64_t b = features.size(0);
  const int a = model->layout.action_dim;
  torch::Tensor x = torch::randn({b, horizon_, a}, gen);
  // Unconditional rows have a zero condition and flag 0 (the null token);
  // guided sampling stacks [uncond; cond] into one batch of 2B. With w = 1
  // the blend eu + w (ec - eu) is ec: the conditional rows alone, batch B.
  const torch::Tensor null_cond = torch::zeros({b, model->condition_dim - 1});
  torch::Tensor cond_rows, local_rows;
  const bool guided = condition != nullptr;
  const bool blend = guided && w != 1.0;
  if (blend) {
    const torch::Tensor conds = torch::cat({null_cond, *condition}, 0);
    const torch::Tensor flags = torch::cat({torch::zeros({b, 1}), torch::ones({b, 1})}, 0);
    cond_rows = model->GlobalCondition(torch::cat({features, features}, 0), conds, flags);
    local_rows = model->LocalCondition(conds, flags);
  } else if (guided) {
    const torch::Tensor flags = torch::ones({b, 1});
    cond_rows = model->GlobalCondition(features, *condition, flags);
    local_rows = model->LocalCondition(*condition, flags);
  } else {
    const torch::Tensor flags = torch::zeros({b, 1});
    cond_rows = model->GlobalCondition(features, null_cond, flags);
    local_rows = model->LocalCondition(null_cond, flags);
  }
  // The FiLM parameters of every block at every step, in one batch: rows
  // [i*R, (i+1)*R) belong to step i (R rows per network evaluation).
  const int64_t rows = cond_rows.size(0), steps = static_cast<int64_t>(timesteps_.size());
  std::vector<int64_t> step_ids;
  for (int t : timesteps_) step_ids.insert(step_ids.end(), static_cast<size_t>(rows), t);
  const std::vector<torch::Tensor> films =
      model->unet->Films(torch::tensor(step_ids, torch::kInt64), cond_rows.repeat({steps, 1}));
  std::vector<torch::Tensor> step_films(films.size());
  for (size_t i = 0; i < timesteps_.size(); ++i) {
    const int t = timesteps_[i];
    const int prev = i + 1 < timesteps_.size() ? timesteps_[i + 1] : -1;
    const torch::Tensor input = blend ? torch::cat({x, x}, 0) : x;
    const int64_t first = static_cast<int64_t>(i) * rows;
    for (size_t k = 0; k < films.size(); ++k)
      step_films[k] = films[k].slice(0, first, first + rows);
    torch::Tensor eps = model->unet->ForwardWithFilms(input, step_films, local_rows);
    if (blend) {
      const torch::Tensor eu = eps.slice(0, 0, b), ec = eps.slice(0, b, 2 * b);
      eps = eu + w * (ec - eu);
    }
    // DDIM (eta = 0) with the clipped x0 estimate.
    const double abar = schedule_.alphas_cumprod[static_cast<size_t>(t)];
    const double abar_prev = prev >= 0 ? schedule_.alphas_cumprod[static_cast<size_t>(prev)] : 1.0;
    const torch::Tensor x0 = ((x - std::sqrt(1.0 - abar) * eps) / std::sqrt(abar)).clamp(-1.0, 1.0);
    x = std::sqrt(abar_prev) * x0 + std::sqrt(1.0 - abar_prev) * eps;
  }
  return x;
}

}  // namespace sail::policy::detail
