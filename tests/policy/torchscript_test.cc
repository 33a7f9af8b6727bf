// A TorchScript policy (here scripted from C++ with Module::define; a model
// exported from Python with torch.jit.script(...).save() has the same
// format) loads behind the Policy interface and runs; bad ones are refused.
#include <gtest/gtest.h>
#include <torch/script.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "sail/common/check.h"
#include "sail/policy/policy.h"
#include "sail/policy/trainer.h"
#include "tiny_policy.h"

namespace sail::policy {
namespace {

namespace fs = std::filesystem;

std::string MakePolicyDir(const std::string& name, const std::string& source, int version = 1) {
  const fs::path dir =
      fs::temp_directory_path() / ("sail_ts_" + std::to_string(getpid()) + "_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  torch::jit::Module m("SailTestPolicy");
  m.register_parameter("gain", torch::full({1}, 2.0), false);
  m.define(source);
  m.save((dir / "policy.ts").string());
  std::ofstream(dir / "policy.json")
      << R"({"format": "sail-torchscript-policy", "version": )" << version
      << R"(, "obs_horizon": 2, "pred_horizon": 8, "cond_horizon": 2,
             "layout": {"task": "lift", "obs_keys": ["robot0_eef_pos"], "obs_key_dims": [3],
                        "obs_dim": 3, "action_dim": 3}})";
  return dir.string();
}

// The chunk repeats gain x the newest observation, plus guidance x the condition's mean.
const char* kSource = R"(
def forward(self, obs, condition, guidance: float, seed: int):
    last = obs[:, -1, :]
    return last.unsqueeze(1).repeat(1, 8, 1) * self.gain + guidance * condition.mean()
def critical(self, obs):
    return torch.ones(1, 8) * 0.25
)";

TEST(TorchScriptPolicy, LoadsAndPredicts) {
  const std::string dir = MakePolicyDir("ok", kSource);
  auto policy = LoadPolicy(dir);
  EXPECT_EQ(policy->layout().task, "lift");
  EXPECT_EQ(policy->config().pred_horizon, 8);
  Eigen::MatrixXd obs(2, 3);
  obs << 0, 0, 0, 0.1, 0.2, 0.3;
  const PolicyOutput out = policy->Predict({obs, {}}, nullptr, 0.0, 1);
  ASSERT_EQ(out.actions.rows(), 8);
  ASSERT_EQ(out.actions.cols(), 3);
  EXPECT_NEAR(out.actions(7, 2), 0.6, 1e-6);
  EXPECT_NEAR(out.critical[3], 0.25, 1e-6);
  EXPECT_FALSE(out.guided);
  const Eigen::MatrixXd cond = Eigen::MatrixXd::Constant(2, 3, 0.5);
  const PolicyOutput guided = policy->Predict({obs, {}}, &cond, 2.0, 1);
  EXPECT_TRUE(guided.guided);
  EXPECT_NEAR(guided.actions(0, 0), 0.2 + 1.0, 1e-6);
  EXPECT_THROW(policy->Predict({Eigen::MatrixXd::Zero(2, 4), {}}, nullptr, 0, 1), Error);
  fs::remove_all(dir);
}

TEST(TorchScriptPolicy, WrongOutputShapeAndVersionAreErrors) {
  const std::string bad = MakePolicyDir("shape", R"(
def forward(self, obs, condition, guidance: float, seed: int):
    return torch.zeros(1, 5, 3)
)");
  try {
    LoadPolicy(bad)->Predict({Eigen::MatrixXd::Zero(2, 3), {}}, nullptr, 0, 1);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("expected [1, 8, 3]"), std::string::npos) << e.what();
  }
  const std::string old = MakePolicyDir("version", kSource, 7);
  EXPECT_THROW(LoadPolicy(old), Error);
  std::ofstream(fs::path(old) / "policy.ts", std::ios::trunc) << "not a zip";
  std::ofstream(fs::path(old) / "policy.json", std::ios::trunc)
      << R"({"format": "sail-torchscript-policy", "version": 1, "obs_horizon": 2,
             "pred_horizon": 8, "cond_horizon": 2, "layout": {"task": "lift", "obs_keys": [],
             "obs_key_dims": [], "obs_dim": 0, "action_dim": 3}})";
  try {
    LoadPolicy(old);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("policy.ts cannot be loaded"), std::string::npos)
        << e.what();
  }
  fs::remove_all(bad);
  fs::remove_all(old);
}

TEST(TorchScriptPolicy, NonFiniteCriticalProbabilitiesAreRefused) {
  const std::string dir = MakePolicyDir("nan_critical", R"(
def forward(self, obs, condition, guidance: float, seed: int):
    return torch.zeros(1, 8, 3)
def critical(self, obs):
    return torch.ones(1, 8) * float('nan')
)");
  try {
    LoadPolicy(dir)->Predict({Eigen::MatrixXd::Zero(2, 3), {}}, nullptr, 0, 1);
    FAIL() << "a NaN critical probability was passed on";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("critical() returned NaN or inf"), std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

// Found by fuzz/checkpoint_weights_fuzzer: finite weights of 9e26 (a corrupt
// model.pt with no digest to catch it) loaded, and every prediction was NaN.
TEST(DiffusionCheckpoint, WeightsThatOverflowGiveAnErrorNotNaNActions) {
  const fs::path dir =
      fs::temp_directory_path() / ("sail_ts_" + std::to_string(getpid()) + "_overflow");
  fs::remove_all(dir);
  PolicyConfig c = test_support::TinyConfig();
  c.train_steps = 1;
  PolicyLayout layout = test_support::SyntheticLayout({"o"}, {1}, 2);
  DemoArrays demo;
  demo.obs = Eigen::MatrixXd::Constant(6, 1, 0.5);
  demo.actions = Eigen::MatrixXd::Constant(6, 2, 0.25);
  demo.critical = Eigen::VectorXd::Zero(6);
  TrainPolicy(TrainingSet::FromDemos({demo}, layout, c, 0), c, dir.string(), false);
  {
    // Scale every weight of the saved module by 1e27, and drop the digest
    // that would otherwise refuse the changed file.
    torch::jit::Module m = torch::jit::load((dir / "model.pt").string());
    torch::NoGradGuard no_grad;
    for (const auto& p : m.named_parameters()) p.value.mul_(1e27);
    m.save((dir / "model.pt").string());
    std::ifstream in(dir / "policy.json");
    std::string text((std::istreambuf_iterator<char>(in)), {});
    const size_t at = text.find("\"weights_sha256\": \"");
    ASSERT_NE(at, std::string::npos);
    const size_t start = at + std::string("\"weights_sha256\": \"").size();
    text.erase(start, text.find('"', start) - start);
    std::ofstream(dir / "policy.json", std::ios::trunc) << text;
  }
  auto policy = LoadPolicy(dir.string());
  try {
    policy->Predict({Eigen::MatrixXd::Constant(1, 1, 0.5), {}}, nullptr, 0, 1);
    FAIL() << "non-finite actions were returned";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("predicted non-finite actions"), std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace sail::policy
