// ACT behind the Policy interface, end to end on synthetic data: `backbone:
// act` in a training config, training through TrainPolicy (the loss falls,
// the policy reproduces its demo), checkpoints that record their backbone,
// bit-identical predictions, resume, pack, and refused configurations.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "sail/common/check.h"
#include "sail/policy/learning_curve.h"
#include "sail/policy/policy.h"
#include "sail/policy/trainer.h"
#include "tiny_policy.h"

namespace sail::policy {
namespace {

namespace fs = std::filesystem;

using test_support::TempDir;

// A small ACT: one layer per transformer, 32 wide, no dropout.
PolicyConfig TinyAct() {
  PolicyConfig c = test_support::TinyConfig();
  c.backbone = Backbone::kAct;
  c.cond_horizon = 0;
  c.act.hidden_dim = 32;
  c.act.heads = 4;
  c.act.encoder_layers = 1;
  c.act.decoder_layers = 1;
  c.act.feedforward_dim = 64;
  c.act.latent_dim = 8;
  c.act.dropout = 0.0;
  c.learning_rate = 1e-3;
  return c;
}

// The shared curve demo with its second half critical.
DemoArrays CurveDemo(int n) {
  DemoArrays d = test_support::CurveDemo(n);
  d.critical.tail(n - n / 2).setOnes();
  return d;
}

TrainingSet CurveData(const PolicyConfig& c) {
  return TrainingSet::FromDemos({CurveDemo(12)}, test_support::SyntheticLayout({"o"}, {1}, 2), c,
                                0);
}

TEST(ActPolicy, TrainsReproducesItsDemoAndPredictsBitIdentically) {
  PolicyConfig c = TinyAct();
  c.train_steps = 800;
  const TrainingSet data = CurveData(c);
  const std::string dir = TempDir("train");
  const TrainResult r = TrainPolicy(data, c, dir, false);
  const std::vector<CurvePoint> curve = ReadLearningCurve(dir + "/loss.csv");
  ASSERT_GE(curve.size(), 10u);
  EXPECT_LT(curve.back().loss, 0.2 * curve.front().loss) << "L1 + KL falls";
  auto policy = LoadPolicy(dir);
  EXPECT_EQ(policy->config().backbone, Backbone::kAct);
  EXPECT_EQ(policy->config().act.hidden_dim, 32);
  Eigen::MatrixXd obs, actions;
  Eigen::VectorXd critical;
  double worst = 0;
  for (int t : {0, 4, 8, 11}) {
    data.Window(0, t, &obs, &actions, &critical);
    const PolicyOutput out = policy->Predict({obs, {}}, nullptr, 0.0, 3);
    ASSERT_EQ(out.actions.rows(), 8);
    // Past the demo's end the window repeats its last action (padding, left
    // out of the loss): compare the steps that exist.
    const int exist = std::min(8, 12 - t);
    worst = std::max(worst, (out.actions - actions).topRows(exist).cwiseAbs().maxCoeff());
    // z = 0: no sampling, so neither the seed nor a condition changes anything.
    const Eigen::MatrixXd cond = actions.topRows(2);
    const PolicyOutput again = policy->Predict({obs, {}}, &cond, 1.0, 99);
    EXPECT_FALSE(again.guided);
    EXPECT_EQ(again.actions, out.actions) << "bit-identical for the same input";
    EXPECT_EQ(again.critical, out.critical);
    EXPECT_EQ(LoadPolicy(dir)->Predict({obs, {}}, nullptr, 0.0, 3).actions, out.actions)
        << "and from a second load of the checkpoint";
  }
  EXPECT_LT(worst, 0.1) << "actions span [0, 1]; final loss " << r.final_loss;
  // The critical head learns where the critical half begins.
  data.Window(0, 0, &obs, &actions, &critical);
  const PolicyOutput at0 = policy->Predict({obs, {}}, nullptr, 0.0, 0);
  EXPECT_LT(at0.critical[0], 0.5);
  EXPECT_GT(at0.critical[7], 0.5) << "step 7 lies in the critical half";
  fs::remove_all(dir);
}

TEST(ActPolicy, ResumesPacksAndRefusesToResumeAsAnotherBackbone) {
  PolicyConfig c = TinyAct();
  c.train_steps = 60;
  c.checkpoint_every = 30;
  const TrainingSet data = CurveData(c);
  const std::string dir = TempDir("resume"), packed = TempDir("packed");
  TrainPolicy(data, c, dir, false);
  c.train_steps = 90;
  const TrainResult resumed = TrainPolicy(data, c, dir, true);
  EXPECT_EQ(resumed.steps, 90);
  EXPECT_EQ(ReadLearningCurve(dir + "/loss.csv").back().step, 90);
  // A diffusion config cannot resume an ACT run, and the message says why.
  PolicyConfig diffusion = test_support::TinyConfig();
  diffusion.cond_horizon = 0;
  diffusion.train_steps = 120;
  try {
    TrainPolicy(CurveData(diffusion), diffusion, dir, true);
    ADD_FAILURE() << "a diffusion config resumed an ACT checkpoint";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("backbone is act there and diffusion here"),
              std::string::npos)
        << e.what();
  }
  // Packed to half precision, it predicts as before to within rounding.
  PackPolicy(dir, packed);
  auto full = LoadPolicy(dir), half = LoadPolicy(packed);
  EXPECT_EQ(half->config().backbone, Backbone::kAct);
  Eigen::MatrixXd obs, actions;
  Eigen::VectorXd critical;
  data.Window(0, 5, &obs, &actions, &critical);
  const double d = (full->Predict({obs, {}}, nullptr, 0.0, 0).actions -
                    half->Predict({obs, {}}, nullptr, 0.0, 0).actions)
                       .cwiseAbs()
                       .maxCoeff();
  EXPECT_GT(d, 0.0);
  EXPECT_LT(d, 5e-3);
  fs::remove_all(dir);
  fs::remove_all(packed);
}

std::string ConfigError(const std::string& yaml) {
  const std::string path = TempDir("config.yaml");
  std::ofstream(path) << yaml;
  try {
    LoadPolicyConfig(path);
  } catch (const Error& e) {
    fs::remove(path);
    return e.what();
  }
  fs::remove(path);
  return "";
}

TEST(ActPolicy, ATrainingConfigSelectsTheBackboneAndRefusesBadActSettings) {
  const std::string path = TempDir("act.yaml");
  std::ofstream(path) << "backbone: act\nobs_keys: [o]\ncond_horizon: 0\n"
                         "act: {hidden_dim: 64, heads: 4, decoder_layers: 1, kl_weight: 5}\n";
  const PolicyConfig c = LoadPolicyConfig(path);
  fs::remove(path);
  EXPECT_EQ(c.backbone, Backbone::kAct);
  EXPECT_EQ(c.act.hidden_dim, 64);
  EXPECT_EQ(c.act.heads, 4);
  EXPECT_EQ(c.act.decoder_layers, 1);
  EXPECT_EQ(c.act.encoder_layers, ActSettings{}.encoder_layers);
  EXPECT_EQ(c.act.kl_weight, 5.0);
  EXPECT_EQ(ConfigError("backbone: act\n"), "");
  EXPECT_NE(ConfigError("act: {heads: 4}\n").find("'act' settings need backbone: act"),
            std::string::npos);
  EXPECT_NE(ConfigError("backbone: act\nact: {hidden_dim: 30, heads: 4}\n")
                .find("act.hidden_dim (30) must be a multiple of act.heads (4)"),
            std::string::npos);
  EXPECT_NE(ConfigError("backbone: act\nact: {hidden_dim: 4096, feedforward_dim: 16384}\n")
                .find("M weights, more than 200 M"),
            std::string::npos);
  EXPECT_NE(ConfigError("backbone: act\nact: {dropout: 1}\n").find("act.dropout"),
            std::string::npos);
  EXPECT_NE(ConfigError("backbone: act\nact: {layers: 2}\n").find("unknown field 'layers'"),
            std::string::npos);
  EXPECT_NE(ConfigError("backbone: act\ncameras: [front]\n").find("low-dimensional keys only"),
            std::string::npos);
  EXPECT_NE(ConfigError("backbone: transformer\n").find("diffusion"), std::string::npos);
}

}  // namespace
}  // namespace sail::policy
