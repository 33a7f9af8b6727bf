// Policies trained elsewhere, exported as TorchScript, behind the same
// Policy interface. A TorchScript policy directory holds:
//   policy.json  {"format": "sail-torchscript-policy", "version": 1,
//                 "layout": {...as in sail-diffusion-policy...},
//                 "obs_horizon": T_o, "pred_horizon": H_p, "cond_horizon": H_c}
//   policy.ts    a scripted/traced module whose
//                forward(obs: Tensor[1, T_o, D], condition: Tensor[1, H_c, A],
//                        guidance: float, seed: int) -> Tensor[1, H_p, A]
//                works in raw units (its own normalisation inside) and may
//                have critical(obs) -> Tensor[1, H_p] (probabilities).
#include <torch/script.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "checkpoint.h"
#include "sail/common/check.h"
#include "tensor_convert.h"
#include "torchscript_policy.h"

namespace sail::policy::detail {
namespace {

class TorchScriptPolicy : public Policy {
 public:
  TorchScriptPolicy(torch::jit::Module module, PolicyLayout layout, PolicyConfig config)
      : module_(std::move(module)), layout_(std::move(layout)), config_(std::move(config)) {
    module_.eval();
    has_critical_ = module_.find_method("critical").has_value();
  }
  PolicyOutput Predict(const PolicyInput& in, const Eigen::MatrixXd* condition, double w,
                       uint64_t seed) override {
    SAIL_THROW_UNLESS(in.obs.rows() == config_.obs_horizon && in.obs.cols() == layout_.obs_dim,
                      "policy input: obs is " << in.obs.rows() << "x" << in.obs.cols()
                                              << ", the policy needs " << config_.obs_horizon << "x"
                                              << layout_.obs_dim);
    SAIL_THROW_UNLESS(in.obs.allFinite(), "policy input: obs contains NaN or inf");
    torch::NoGradGuard no_grad;
    PolicyOutput out;
    out.guided = condition != nullptr && w != 0.0 && config_.cond_horizon > 0;
    torch::Tensor cond = torch::zeros({1, config_.cond_horizon, layout_.action_dim});
    if (out.guided) {
      SAIL_THROW_UNLESS(condition->rows() == config_.cond_horizon &&
                            condition->cols() == layout_.action_dim && condition->allFinite(),
                        "policy condition must be a finite " << config_.cond_horizon << "x"
                                                             << layout_.action_dim << " matrix");
      cond = MatrixToTensor(*condition).unsqueeze(0);
    }
    const torch::Tensor obs = MatrixToTensor(in.obs).unsqueeze(0);
    torch::Tensor a;
    try {
      a = module_.forward({obs, cond, out.guided ? w : 0.0, static_cast<int64_t>(seed)}).toTensor();
    } catch (const c10::Error& e) {
      SAIL_THROW("TorchScript policy failed: " << e.what_without_backtrace());
    }
    SAIL_THROW_UNLESS(
        a.dim() == 3 && a.size(1) == config_.pred_horizon && a.size(2) == layout_.action_dim,
        "TorchScript policy returned " << a.sizes() << ", expected [1, " << config_.pred_horizon
                                       << ", " << layout_.action_dim << "]");
    a = a[0].to(torch::kFloat64).contiguous();
    out.actions.resize(config_.pred_horizon, layout_.action_dim);
    for (int r = 0; r < config_.pred_horizon; ++r)
      for (int k = 0; k < layout_.action_dim; ++k) out.actions(r, k) = a[r][k].item<double>();
    SAIL_THROW_UNLESS(out.actions.allFinite(), "TorchScript policy returned NaN or inf");
    out.critical = Eigen::VectorXd::Zero(config_.pred_horizon);
    if (has_critical_) {
      torch::Tensor p;
      try {
        p = module_.get_method("critical")({obs}).toTensor().reshape({-1});
      } catch (const c10::Error& e) {
        SAIL_THROW("TorchScript policy's critical() failed: " << e.what_without_backtrace());
      }
      for (int k = 0; k < config_.pred_horizon && k < p.size(0); ++k)
        out.critical[k] = p[k].item<double>();
      SAIL_THROW_UNLESS(out.critical.allFinite(),
                        "TorchScript policy's critical() returned NaN or inf");
    }
    return out;
  }
  const PolicyLayout& layout() const override { return layout_; }
  const PolicyConfig& config() const override { return config_; }

 private:
  torch::jit::Module module_;
  PolicyLayout layout_;
  PolicyConfig config_;
  bool has_critical_ = false;
};

}  // namespace

bool IsTorchScriptPolicy(const std::string& dir) {
  return std::filesystem::exists(std::filesystem::path(dir) / "policy.ts");
}

std::unique_ptr<Policy> LoadTorchScriptPolicy(const std::string& dir) {
  const std::filesystem::path meta_path = std::filesystem::path(dir) / "policy.json";
  SAIL_THROW_UNLESS(std::filesystem::exists(meta_path),
                    "TorchScript policy '" << dir << "': no policy.json beside policy.ts");
  std::ifstream in(meta_path);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  SAIL_THROW_UNLESS(
      !j.is_discarded() && j.value("format", std::string()) == "sail-torchscript-policy",
      "'" << meta_path.string() << "' is not a sail-torchscript-policy description");
  SAIL_THROW_UNLESS(j.value("version", -1) == 1, "'" << meta_path.string()
                                                     << "': unsupported version "
                                                     << j.value("version", -1));
  PolicyLayout l;
  PolicyConfig c;
  try {
    const auto& jl = j.at("layout");
    jl.at("task").get_to(l.task);
    l.world = jl.value("world", std::string());
    jl.at("obs_keys").get_to(l.obs_keys);
    jl.at("obs_key_dims").get_to(l.obs_key_dims);
    jl.at("obs_dim").get_to(l.obs_dim);
    jl.at("action_dim").get_to(l.action_dim);
    l.cameras = jl.value("cameras", std::vector<std::string>{});
    l.action_source = ParseEnum<ActionSource>(jl.value("action_source", "reached"));
    j.at("obs_horizon").get_to(c.obs_horizon);
    j.at("pred_horizon").get_to(c.pred_horizon);
    j.at("cond_horizon").get_to(c.cond_horizon);
  } catch (const nlohmann::json::exception& e) {
    SAIL_THROW("'" << meta_path.string() << "': " << e.what());
  } catch (const Error& e) {
    SAIL_THROW("'" << meta_path.string() << "': " << e.what());
  }
  c.obs_keys = l.obs_keys;
  c.cameras = l.cameras;
  c.action_source = l.action_source;
  c.critical_head = false;
  SAIL_THROW_UNLESS(l.cameras.empty(), "TorchScript policies with cameras are not supported yet");
  const std::string file = (std::filesystem::path(dir) / "policy.ts").string();
  const auto load = [&] {
    try {
      return torch::jit::load(file);
    } catch (const c10::Error& e) {
      SAIL_THROW("TorchScript policy '"
                 << dir << "': policy.ts cannot be loaded: " << e.what_without_backtrace());
    } catch (const std::exception& e) {
      SAIL_THROW("TorchScript policy '" << dir << "': policy.ts cannot be loaded: " << e.what());
    }
  };
  // policy.ts comes from elsewhere (Python) with no digest: untrusted bytes.
  ReadUntrustedArchiveInChild(file, [&] { load(); });
  torch::jit::Module module = load();
  return std::make_unique<TorchScriptPolicy>(std::move(module), std::move(l), std::move(c));
}

}  // namespace sail::policy::detail
