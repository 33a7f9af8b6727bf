// The trained diffusion policy behind the Policy interface, and checkpoint
// loading and packing for every backbone.
#include <dlfcn.h>

#include <filesystem>

#include "policies.h"
#include "sail/common/check.h"
#include "sail/policy/action_frame.h"
#include "sail/policy/policy.h"
#include "tensor_convert.h"
#include "torchscript_policy.h"

namespace sail::policy {
namespace {

using detail::CheckpointMeta;

class DiffusionPolicy : public Policy {
 public:
  DiffusionPolicy(CheckpointMeta meta, std::unique_ptr<detail::DiffusionNetwork> net)
      : meta_(std::move(meta)),
        net_(std::move(net)),
        model_(net_->model),
        diffusion_(net_->diffusion),
        frame_(meta_.config, meta_.layout) {
    model_->eval();
  }

  PolicyOutput Predict(const PolicyInput& in, const Eigen::MatrixXd* condition, double w,
                       uint64_t seed) override {
    const PolicyConfig& c = meta_.config;
    const PolicyLayout& l = meta_.layout;
    detail::CheckPolicyInput(in, c, l);
    // Inference mode (no autograd bookkeeping at all) rather than a no-grad guard.
    c10::InferenceMode inference;
    // Batch-1 convolutions run faster without oneDNN here.
    at::globalContext().setUserEnabledMkldnn(false);
    const torch::Tensor obs =
        l.obs_dim > 0 ? detail::MatrixToTensor(meta_.obs_normalizer.Normalize(in.obs)).unsqueeze(0)
                      : torch::zeros({1, c.obs_horizon, 0});
    std::vector<torch::Tensor> images;
    for (size_t i = 0; i < in.images.size(); ++i) {
      const dataset::ImageStack& s = in.images[i];
      const torch::Tensor u8 =
          torch::from_blob(const_cast<uint8_t*>(s.rgb.data()),
                           {1, c.obs_horizon, s.height_px, s.width_px, 3}, torch::kUInt8);
      const int ch = static_cast<int>(c.crop_fraction * s.height_px);
      const int cw = static_cast<int>(c.crop_fraction * s.width_px);
      images.push_back(
          detail::CropImages(u8, ch, cw, {{(s.height_px - ch) / 2, (s.width_px - cw) / 2}}));
    }
    const torch::Tensor features = model_->Features(obs, images);
    PolicyOutput out;
    torch::Tensor cond;
    out.guided = condition != nullptr && w != 0.0 && c.cond_horizon > 0;
    if (out.guided) {
      SAIL_THROW_UNLESS(condition->rows() == c.cond_horizon && condition->cols() == l.action_dim,
                        "policy condition is " << condition->rows() << "x" << condition->cols()
                                               << ", the policy needs " << c.cond_horizon << "x"
                                               << l.action_dim);
      SAIL_THROW_UNLESS(condition->allFinite(), "policy condition contains NaN or inf");
      // The condition in the policy's action frame, like its training targets.
      Eigen::MatrixXd given = *condition;
      frame_.ToPolicy(in.obs, &given);
      cond = detail::MatrixToTensor(meta_.action_normalizer.Normalize(given)).reshape({1, -1});
    }
    at::Generator gen = at::detail::createCPUGenerator(seed);
    const torch::Tensor x =
        diffusion_.Sample(model_, features, out.guided ? &cond : nullptr, w, gen);
    out.actions = meta_.action_normalizer.Unnormalize(detail::TensorToMatrix(x[0]));
    frame_.ToWorld(in.obs, &out.actions);
    out.critical = Eigen::VectorXd::Zero(c.pred_horizon);
    if (c.critical_head) {
      const torch::Tensor p = torch::sigmoid(model_->critical->forward(features))[0];
      for (int k = 0; k < c.pred_horizon; ++k) out.critical[k] = p[k].item<float>();
    }
    detail::CheckPolicyOutput(out);
    return out;
  }
  const PolicyLayout& layout() const override { return meta_.layout; }
  const PolicyConfig& config() const override { return meta_.config; }

 private:
  CheckpointMeta meta_;
  std::unique_ptr<detail::DiffusionNetwork> net_;
  detail::DiffusionModel& model_;
  const detail::Diffusion& diffusion_;
  ActionFrame frame_;
};

// Loads the weights of the checkpoint in `dir` into `net` (built from
// meta's config and layout), checked against the digest policy.json
// records; `doing` begins the messages.
void LoadWeights(const std::string& dir, const CheckpointMeta& meta, const std::string& doing,
                 torch::nn::Module& net) {
  const std::string weights = (std::filesystem::path(dir) / "model.pt").string();
  SAIL_THROW_UNLESS(std::filesystem::exists(weights), doing << " '" << dir << "': no model.pt");
  detail::CheckWeightsDigest(dir, meta);
  const std::string where =
      doing + " '" + dir + "': model.pt does not match policy.json or is corrupt";
  const torch::Dtype stored = meta.weights == "float16" ? torch::kHalf : torch::kFloat;
  // Weights no digest vouches for are untrusted bytes.
  if (meta.weights_sha256.empty())
    detail::ReadUntrustedArchiveInChild(weights, [&] {
      const std::unique_ptr<detail::Network> probe = detail::BuildNetwork(meta.config, meta.layout);
      detail::LoadParameters(weights, meta.config, meta.layout, probe->module(), where, stored);
    });
  detail::LoadParameters(weights, meta.config, meta.layout, net, where, stored);
}

}  // namespace

namespace detail {

void CheckPolicyInput(const PolicyInput& in, const PolicyConfig& c, const PolicyLayout& l) {
  SAIL_THROW_UNLESS(in.obs.rows() == c.obs_horizon && in.obs.cols() == l.obs_dim,
                    "policy input: obs is " << in.obs.rows() << "x" << in.obs.cols()
                                            << ", the policy needs " << c.obs_horizon << "x"
                                            << l.obs_dim);
  SAIL_THROW_UNLESS(in.obs.allFinite(), "policy input: obs contains NaN or inf");
  SAIL_THROW_UNLESS(
      in.images.size() == l.cameras.size(),
      "policy input: " << in.images.size() << " cameras, the policy needs " << l.cameras.size());
  for (size_t i = 0; i < in.images.size(); ++i) {
    const dataset::ImageStack& s = in.images[i];
    SAIL_THROW_UNLESS(s.frames() == c.obs_horizon && s.height_px == l.image_height_px &&
                          s.width_px == l.image_width_px,
                      "policy input: camera '" << l.cameras[i] << "' needs " << c.obs_horizon
                                               << " frames of " << l.image_width_px << "x"
                                               << l.image_height_px);
  }
}

void CheckPolicyOutput(const PolicyOutput& out) {
  SAIL_THROW_UNLESS(out.actions.allFinite() && out.critical.allFinite(),
                    "policy output: the checkpoint's model predicted non-finite actions or "
                    "critical probabilities (its weights or normalisers overflow); retrain or "
                    "restore the checkpoint");
}

}  // namespace detail

void ConfigureTorchThreads(int threads) {
  torch::set_num_threads(threads);
  // OpenBLAS's own threads fight LibTorch's: one BLAS thread per caller.
  using SetThreads = void (*)(int);
  if (auto f = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) f(1);
}

std::unique_ptr<Policy> LoadPolicy(const std::string& dir) {
  SAIL_THROW_UNLESS(std::filesystem::is_directory(dir),
                    "checkpoint '" << dir << "' is not a directory");
  if (detail::IsTorchScriptPolicy(dir)) return detail::LoadTorchScriptPolicy(dir);
  CheckpointMeta meta = detail::ReadMeta(dir);
  // OpenBLAS's own spinning threads, left at their default, made a DDIM-10
  // call 30x slower next to another busy process here.
  ConfigureTorchThreads(meta.config.threads);
  if (meta.config.backbone == Backbone::kAct) {
    auto net = std::make_unique<detail::ActNetwork>(meta.config, meta.layout);
    LoadWeights(dir, meta, "checkpoint", net->module());
    return detail::MakeActPolicy(std::move(meta), std::move(net));
  }
  auto net = std::make_unique<detail::DiffusionNetwork>(meta.config, meta.layout);
  LoadWeights(dir, meta, "checkpoint", net->module());
  return std::make_unique<DiffusionPolicy>(std::move(meta), std::move(net));
}

void PackPolicy(const std::string& from_dir, const std::string& to_dir) {
  SAIL_THROW_UNLESS(
      !detail::IsTorchScriptPolicy(from_dir),
      "pack: '" << from_dir << "' is a TorchScript policy (pack its module in Python)");
  CheckpointMeta meta = detail::ReadMeta(from_dir);
  const std::unique_ptr<detail::Network> net = detail::BuildNetwork(meta.config, meta.layout);
  torch::nn::Module& model = net->module();
  LoadWeights(from_dir, meta, "pack: checkpoint", model);
  model.to(torch::kHalf);
  meta.weights = "float16";
  std::filesystem::create_directories(to_dir);
  torch::serialize::OutputArchive archive;
  model.save(archive);
  const std::string weights = (std::filesystem::path(to_dir) / "model.pt").string();
  try {
    archive.save_to(weights + ".tmp");
  } catch (const c10::Error& e) {
    SAIL_THROW("pack: cannot write " << weights << ": " << e.what_without_backtrace());
  }
  std::filesystem::rename(weights + ".tmp", weights);
  detail::WriteMeta(to_dir, meta);
}

void CheckLayoutMatches(const PolicyLayout& t, const PolicyLayout& e) {
  SAIL_THROW_UNLESS(e.task.empty() || t.task == e.task,
                    "policy was trained for task '" << t.task << "', not '" << e.task << "'");
  SAIL_THROW_UNLESS(t.obs_keys == e.obs_keys && t.obs_key_dims == e.obs_key_dims,
                    "policy observation layout differs from the robot's (trained on "
                        << t.obs_dim << " values, given " << e.obs_dim << ")");
  SAIL_THROW_UNLESS(
      t.action_dim == e.action_dim,
      "policy predicts " << t.action_dim << " action values, the robot takes " << e.action_dim);
  SAIL_THROW_UNLESS(t.cameras == e.cameras, "policy cameras differ from the robot's");
}

}  // namespace sail::policy
