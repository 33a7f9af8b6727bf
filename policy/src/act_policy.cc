// The trained ACT behind the Policy interface.
#include "policies.h"
#include "sail/common/check.h"
#include "sail/policy/action_frame.h"
#include "tensor_convert.h"

namespace sail::policy::detail {
namespace {

class ActPolicy : public Policy {
 public:
  ActPolicy(CheckpointMeta meta, std::unique_ptr<ActNetwork> net)
      : meta_(std::move(meta)), net_(std::move(net)), frame_(meta_.config, meta_.layout) {
    net_->module().eval();
  }

  PolicyOutput Predict(const PolicyInput& in, const Eigen::MatrixXd*, double, uint64_t) override {
    const PolicyConfig& c = meta_.config;
    CheckPolicyInput(in, c, meta_.layout);
    c10::InferenceMode inference;
    const torch::Tensor obs =
        detail::MatrixToTensor(meta_.obs_normalizer.Normalize(in.obs)).unsqueeze(0);
    const ActOutput y = net_->model->forward(ActNetwork::FlatObservation(obs));
    PolicyOutput out;
    out.actions = meta_.action_normalizer.Unnormalize(detail::TensorToMatrix(y.actions[0]));
    frame_.ToWorld(in.obs, &out.actions);
    out.critical = Eigen::VectorXd::Zero(c.pred_horizon);
    if (c.critical_head) {
      const torch::Tensor p = torch::sigmoid(y.critical[0]);
      for (int k = 0; k < c.pred_horizon; ++k) out.critical[k] = p[k].item<float>();
    }
    CheckPolicyOutput(out);
    return out;
  }
  const PolicyLayout& layout() const override { return meta_.layout; }
  const PolicyConfig& config() const override { return meta_.config; }

 private:
  CheckpointMeta meta_;
  std::unique_ptr<ActNetwork> net_;
  ActionFrame frame_;
};

}  // namespace

std::unique_ptr<Policy> MakeActPolicy(CheckpointMeta meta, std::unique_ptr<ActNetwork> net) {
  SAIL_THROW_UNLESS(meta.config.backbone == Backbone::kAct,
                    "MakeActPolicy: the checkpoint's backbone is not act");
  return std::make_unique<ActPolicy>(std::move(meta), std::move(net));
}

}  // namespace sail::policy::detail
