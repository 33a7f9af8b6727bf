// Noise schedule values and one DDIM step against values derived here from
// the formulas (not from the implementation), and the limits normaliser.
#include <gtest/gtest.h>

#include <cmath>

#include "sail/common/check.h"
#include "sail/policy/noise_schedule.h"
#include "sail/policy/normalizer.h"

namespace sail::policy {
namespace {

// alpha_bar(s) of the cosine schedule, Nichol & Dhariwal eq. 17.
double CosineAlphaBar(double s) {
  const double f = std::cos((s + 0.008) / 1.008 * M_PI / 2);
  return f * f;
}

TEST(NoiseSchedule, SquaredCosCapV2MatchesTheFormula) {
  const NoiseSchedule s = NoiseSchedule::SquaredCosCapV2(100);
  ASSERT_EQ(s.steps(), 100);
  // beta_0 = 1 - abar(0.01)/abar(0) = 6.31282e-4 (evaluated separately in Python).
  const double beta0 = 1 - CosineAlphaBar(0.01) / CosineAlphaBar(0.0);
  EXPECT_NEAR(s.betas[0], beta0, 1e-15);
  EXPECT_NEAR(s.betas[0], 6.31282e-4, 1e-9);
  // The last beta is capped at 0.999.
  EXPECT_DOUBLE_EQ(s.betas[99], 0.999);
  // alpha_bar_t = abar((t+1)/T) / abar(0) for uncapped steps.
  for (int t : {0, 10, 49, 90})
    EXPECT_NEAR(s.alphas_cumprod[t], CosineAlphaBar((t + 1) / 100.0) / CosineAlphaBar(0), 1e-12)
        << t;
  EXPECT_NEAR(s.alphas_cumprod[49], 0.493844, 1e-6);  // about half the signal left mid-way
  for (int t = 1; t < 100; ++t) EXPECT_LT(s.alphas_cumprod[t], s.alphas_cumprod[t - 1]);
  for (int t = 0; t < 100; ++t) EXPECT_NEAR(s.alphas[t], 1 - s.betas[t], 1e-15);
}

TEST(NoiseSchedule, LinearBetas) {
  const NoiseSchedule s = NoiseSchedule::Linear(1000);
  EXPECT_DOUBLE_EQ(s.betas.front(), 1e-4);
  EXPECT_DOUBLE_EQ(s.betas.back(), 0.02);
  EXPECT_NEAR(s.alphas_cumprod[0], 1 - 1e-4, 1e-15);
}

TEST(Ddim, TimestepsAreLeadingAndDescending) {
  EXPECT_EQ(DdimTimesteps(100, 10), (std::vector<int>{90, 80, 70, 60, 50, 40, 30, 20, 10, 0}));
  EXPECT_EQ(DdimTimesteps(100, 1), (std::vector<int>{0}));
  EXPECT_THROW(DdimTimesteps(100, 0), Error);
  EXPECT_THROW(DdimTimesteps(10, 11), Error);
}

TEST(Ddim, OneStepMatchesTheFormula) {
  const NoiseSchedule s = NoiseSchedule::SquaredCosCapV2(100);
  const double x = 0.7, eps = -0.3;
  const double a = s.alphas_cumprod[50], ap = s.alphas_cumprod[40];
  const double x0 = (x - std::sqrt(1 - a) * eps) / std::sqrt(a);
  EXPECT_NEAR(DdimStep(s, 50, 40, x, eps, 0.0), std::sqrt(ap) * x0 + std::sqrt(1 - ap) * eps,
              1e-14);
  // The last step lands on the (clipped) x0 estimate.
  const double big = 5.0;
  EXPECT_NEAR(DdimStep(s, 0, -1, big, 0.0, 1.0), 1.0, 1e-14);
  // A noiseless sample with the true noise is recovered exactly.
  const double x0_true = 0.25, noise = 0.6;
  const double xt = std::sqrt(a) * x0_true + std::sqrt(1 - a) * noise;
  EXPECT_NEAR(DdimStep(s, 50, -1, xt, noise, 1.0), x0_true, 1e-12);
}

TEST(Normalizer, LimitsMapToMinusOneOne) {
  Eigen::MatrixXd d(3, 3);
  d << 0, 5, 1, 2, 5, 3, 4, 5, 2;
  const LimitsNormalizer n = LimitsNormalizer::Fit(d, 0.5);
  const Eigen::MatrixXd y = n.Normalize(d);
  EXPECT_DOUBLE_EQ(y(0, 0), -1.0);
  EXPECT_DOUBLE_EQ(y(2, 0), 1.0);
  EXPECT_DOUBLE_EQ(y(1, 0), 0.0);
  EXPECT_DOUBLE_EQ(y(0, 1), 0.0) << "a constant column is centred, not stretched";
  // A column narrower than min_range is scaled as if it spanned min_range.
  Eigen::MatrixXd narrow(2, 1);
  narrow << 1.0, 1.01;
  const Eigen::MatrixXd yn = LimitsNormalizer::Fit(narrow, 0.5).Normalize(narrow);
  EXPECT_NEAR(yn(0, 0), -0.02, 1e-12);
  EXPECT_NEAR(yn(1, 0), 0.02, 1e-12);
  EXPECT_TRUE(n.Unnormalize(y).isApprox(d, 1e-12));
  EXPECT_THROW(n.Normalize(Eigen::MatrixXd::Zero(1, 2)), Error);
  Eigen::MatrixXd bad = d;
  bad(0, 0) = NAN;
  EXPECT_THROW(LimitsNormalizer::Fit(bad), Error);
}

}  // namespace
}  // namespace sail::policy

#include <filesystem>
#include <fstream>

#include "../temp_path.h"
#include "sail/policy/config.h"

namespace sail::policy {
namespace {

TEST(PolicyConfig, ShippedConfigsLoad) {
  const std::string dir = std::string(SAIL_TEST_DATA_DIR) + "/policy/configs/";
  const PolicyConfig reached = LoadPolicyConfig(dir + "lowdim_small.yaml");
  EXPECT_EQ(reached.action_source, policy::ActionSource::kReached);
  EXPECT_EQ(reached.down_dims, (std::vector<int>{64, 128, 256}));
  EXPECT_EQ(reached.pred_horizon, 16);
  EXPECT_EQ(reached.cond_horizon, 4);
  EXPECT_DOUBLE_EQ(reached.p_cond, 0.3);
  EXPECT_EQ(LoadPolicyConfig(dir + "lowdim_commanded.yaml").action_source,
            policy::ActionSource::kCommanded);
  // Every shipped config loads and passes validation.
  int loaded = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".yaml") continue;
    EXPECT_NO_THROW(LoadPolicyConfig(entry.path().string())) << entry.path();
    ++loaded;
  }
  EXPECT_GE(loaded, 10);
  // ACT's recipes: one per action source, for every task with these keys.
  for (const char* f : {"act_commanded.yaml", "act_reached.yaml"}) {
    const PolicyConfig act = LoadPolicyConfig(dir + f);
    EXPECT_EQ(act.backbone, Backbone::kAct) << f;
    EXPECT_EQ(act.obs_keys, LoadPolicyConfig(dir + "stack_reached.yaml").obs_keys) << f;
    EXPECT_EQ(act.obs_horizon, 1) << f;
  }
  EXPECT_EQ(LoadPolicyConfig(dir + "act_reached.yaml").action_source, ActionSource::kReached);
  EXPECT_EQ(LoadPolicyConfig(dir + "cups_reached.yaml").action_positions,
            policy::ActionPositions::kRelative);
  EXPECT_EQ(LoadPolicyConfig(dir + "stack_aggregated.yaml").action_positions,
            policy::ActionPositions::kWorld);
  // The Lift, Can, Square and Stack policies observe the objects' offsets
  // from the tool and predict relative positions.
  for (const char* f : {"lift_reached.yaml", "can_commanded.yaml", "square_reached.yaml",
                        "stack_reached.yaml", "stack_commanded.yaml"}) {
    const PolicyConfig c = LoadPolicyConfig(dir + f);
    EXPECT_EQ(c.action_positions, policy::ActionPositions::kRelative) << f;
    EXPECT_EQ(c.obs_keys.back(), "object_rel_pos") << f;
  }
}

TEST(PolicyConfig, BadConfigsAreNamed) {
  const std::string path = sail::testing::TempPath("bad_policy.yaml");
  auto error_of = [&](const std::string& text) -> std::string {
    std::ofstream(path, std::ios::trunc) << text;
    try {
      LoadPolicyConfig(path);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error_of("pred_horizn: 16\n").find("unknown field 'pred_horizn'"), std::string::npos);
  EXPECT_NE(error_of("pred_horizon: 10\n").find("multiple of 4"), std::string::npos);
  EXPECT_NE(error_of("action_source: imagined\n").find("action_source"), std::string::npos);
  EXPECT_NE(error_of("down_dims: [60, 128]\n").find("multiples of group_norm_groups"),
            std::string::npos);
  EXPECT_NE(error_of("condition_input: both\n").find("condition_input must be"), std::string::npos);
  EXPECT_NE(error_of("adam_betas: [0.9]\n").find("adam_betas must be two numbers"),
            std::string::npos);
  EXPECT_NE(error_of("ema_max_decay: 1\n").find("ema_max_decay"), std::string::npos);
  EXPECT_NE(error_of("val_windows: 0\n").find("val_windows must be in"), std::string::npos);
  std::filesystem::remove(path);
}

TEST(PolicyConfig, TheTrainingConstantsAreFieldsWithTheRecipesValues) {
  const PolicyConfig d;
  EXPECT_EQ(d.adam_betas, (std::vector<double>{0.95, 0.999}));
  EXPECT_DOUBLE_EQ(d.critical_loss_weight, 0.1);
  EXPECT_DOUBLE_EQ(d.ema_max_decay, 0.9999);
  EXPECT_EQ(d.val_windows, 256);
  EXPECT_EQ(d.log_every, 10);
  const std::string path = sail::testing::TempPath("training_constants.yaml");
  std::ofstream(path, std::ios::trunc) << "adam_betas: [0.9, 0.99]\ncritical_loss_weight: 0.5\n"
                                          "ema_max_decay: 0.999\nval_windows: 64\nlog_every: 5\n";
  const PolicyConfig c = LoadPolicyConfig(path);
  EXPECT_EQ(c.adam_betas, (std::vector<double>{0.9, 0.99}));
  EXPECT_DOUBLE_EQ(c.critical_loss_weight, 0.5);
  EXPECT_DOUBLE_EQ(c.ema_max_decay, 0.999);
  EXPECT_EQ(c.val_windows, 64);
  EXPECT_EQ(c.log_every, 5);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace sail::policy
