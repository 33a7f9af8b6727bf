// Relative action positions: the frame conversion itself, the action
// normaliser fitted on offsets, and a policy trained on offsets that still
// predicts (and is conditioned on) world positions.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "sail/common/check.h"
#include "sail/policy/action_frame.h"
#include "sail/policy/policy.h"
#include "sail/policy/trainer.h"
#include "tiny_policy.h"

namespace sail::policy {
namespace {

namespace fs = std::filesystem;

PolicyLayout TwoArmLayout() {
  return test_support::SyntheticLayout({"robot0_eef_pos", "robot0_gripper_width", "robot1_eef_pos"},
                                       {3, 1, 3}, 20);
}

PolicyConfig Relative() {
  PolicyConfig c;
  c.action_positions = policy::ActionPositions::kRelative;
  return c;
}

TEST(ActionFrame, RelativeShiftsEachArmsPositionsByItsLatestToolPosition) {
  const ActionFrame frame(Relative(), TwoArmLayout());
  ASSERT_TRUE(frame.relative());
  EXPECT_EQ(frame.tool_columns(), (std::vector<Eigen::Index>{0, 4}));
  // Two observation rows: only the last one counts.
  Eigen::MatrixXd obs(2, 7);
  obs << 9, 9, 9, 0.08, 9, 9, 9,  //
      0.1, 0.2, 0.3, 0.08, -0.4, -0.5, -0.6;
  const Eigen::MatrixXd world = Eigen::MatrixXd::Random(5, 20);
  Eigen::MatrixXd a = world;
  frame.ToPolicy(obs, &a);
  for (int r = 0; r < 5; ++r) {
    EXPECT_NEAR(a(r, 0), world(r, 0) - 0.1, 1e-15);
    EXPECT_NEAR(a(r, 2), world(r, 2) - 0.3, 1e-15);
    EXPECT_NEAR(a(r, 10), world(r, 10) + 0.4, 1e-15);
    EXPECT_NEAR(a(r, 12), world(r, 12) + 0.6, 1e-15);
  }
  // Rotations and gripper widths stay as they were.
  EXPECT_EQ(a.middleCols(3, 7), world.middleCols(3, 7));
  EXPECT_EQ(a.middleCols(13, 7), world.middleCols(13, 7));
  frame.ToWorld(obs, &a);
  EXPECT_LT((a - world).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(ActionFrame, WorldIsTheIdentityAndMistakesAreNamed) {
  const ActionFrame world(PolicyConfig{}, TwoArmLayout());
  EXPECT_FALSE(world.relative());
  const Eigen::MatrixXd before = Eigen::MatrixXd::Random(3, 20);
  Eigen::MatrixXd a = before;
  world.ToPolicy(Eigen::MatrixXd::Ones(1, 7), &a);
  EXPECT_EQ(a, before);

  // An arm whose tool position is not observed.
  PolicyLayout missing = TwoArmLayout();
  missing.obs_keys = {"robot0_eef_pos", "robot0_gripper_width", "object_pos"};
  try {
    ActionFrame f(Relative(), missing);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("robot1_eef_pos"), std::string::npos) << e.what();
  }
  PolicyLayout odd = TwoArmLayout();
  odd.action_dim = 7;
  EXPECT_THROW(ActionFrame(Relative(), odd), Error);
  PolicyConfig bad;
  bad.action_positions = policy::ActionPositions::kRelative;
  bad.action_source = policy::ActionSource::kAggregated;
  EXPECT_THROW(CheckPolicyConfig(bad), Error);
  // Wrong widths at run time.
  const ActionFrame frame(Relative(), TwoArmLayout());
  Eigen::MatrixXd narrow = Eigen::MatrixXd::Zero(2, 10);
  EXPECT_THROW(frame.ToWorld(Eigen::MatrixXd::Zero(1, 7), &narrow), Error);
  Eigen::MatrixXd wide = Eigen::MatrixXd::Zero(2, 20);
  EXPECT_THROW(frame.ToWorld(Eigen::MatrixXd::Zero(1, 3), &wide), Error);
}

// One arm: the tool starts at `start` and moves 2 cm a step along x; the
// action at t is the tool position at t + 1, a fixed top-down rotation and
// an open gripper.
DemoArrays Reach(const Eigen::Vector3d& start, int n) {
  DemoArrays d;
  d.obs.resize(n, 3);
  d.actions.resize(n, 10);
  for (int t = 0; t < n; ++t) {
    d.obs.row(t) = (start + Eigen::Vector3d(0.02 * t, 0, 0)).transpose();
    d.actions.row(t) << (start + Eigen::Vector3d(0.02 * (t + 1), 0, 0)).transpose(), 1, 0, 0, 0, -1,
        0, 0.04;
  }
  d.critical = Eigen::VectorXd::Zero(n);
  return d;
}

PolicyLayout OneArmLayout() { return test_support::SyntheticLayout({"robot0_eef_pos"}, {3}, 10); }

PolicyConfig TinyRelative() {
  PolicyConfig c = test_support::TinyConfig();
  c.obs_keys = {"robot0_eef_pos"};
  c.action_positions = policy::ActionPositions::kRelative;
  c.critical_head = false;
  return c;
}

TEST(ActionFrame, TheActionNormaliserSpansTheOffsetsNotTheWorkspace) {
  // Starts a metre apart; the offsets within a chunk are 2..16 cm along x
  // (2 cm where the demo's end pads the chunk) and 0 along y and z.
  const TrainingSet data =
      TrainingSet::FromDemos({Reach({-0.5, 0.1, 0.2}, 20), Reach({0.5, -0.1, 0.3}, 20)},
                             OneArmLayout(), TinyRelative(), 0);
  Eigen::MatrixXd limits(2, 10);
  limits.row(0).setConstant(-1.0);
  limits.row(1).setConstant(1.0);
  const Eigen::MatrixXd span = data.action_normalizer().Unnormalize(limits);
  EXPECT_NEAR(span(0, 0), 0.02, 1e-12);
  EXPECT_NEAR(span(1, 0), 0.16, 1e-12);
  // y: a constant 0 scaled as min_range (0.05) centred on 0.
  EXPECT_NEAR(span(0, 1), -0.025, 1e-12);
  EXPECT_NEAR(span(1, 1), 0.025, 1e-12);
  // World positions would have spanned the metre between the starts.
  PolicyConfig world = TinyRelative();
  world.action_positions = policy::ActionPositions::kWorld;
  const TrainingSet absolute = TrainingSet::FromDemos(
      {Reach({-0.5, 0.1, 0.2}, 20), Reach({0.5, -0.1, 0.3}, 20)}, OneArmLayout(), world, 0);
  EXPECT_NEAR(absolute.action_normalizer().Unnormalize(limits)(0, 0), -0.48, 1e-12);
}

TEST(ActionFrame, APolicyTrainedOnOffsetsPredictsAndIsGuidedInWorldPositions) {
  // One reach far from the origin: its offsets are 2..16 cm, its world
  // positions 0.62..0.92 m, so a chunk left as offsets (or a condition not
  // turned into them) is off by the tool's position, some 0.6 m; a fit
  // within 4 cm tells them apart.
  const DemoArrays demo = Reach({0.6, -0.3, 0.2}, 16);
  PolicyConfig c = TinyRelative();
  c.train_steps = 1500;
  c.p_cond = 0.3;
  // Ten action columns need more width than TinyRelative's to be learnt in
  // 1 500 steps.
  c.down_dims = {64, 128};
  c.learning_rate = 1e-3;
  const TrainingSet data = TrainingSet::FromDemos({demo}, OneArmLayout(), c, 0);
  const fs::path dir =
      fs::temp_directory_path() / ("sail_action_frame_" + std::to_string(getpid()));
  fs::remove_all(dir);
  const TrainResult r = TrainPolicy(data, c, dir.string(), false);
  auto policy = LoadPolicy(dir.string());
  EXPECT_EQ(policy->config().action_positions, policy::ActionPositions::kRelative);
  Eigen::MatrixXd obs, expected;
  Eigen::VectorXd critical;
  for (int t : {0, 5}) {
    data.Window(0, t, &obs, &expected, &critical);
    const PolicyOutput free = policy->Predict({obs, {}}, nullptr, 0.0, 5);
    EXPECT_LT((free.actions.leftCols(3) - expected.leftCols(3)).cwiseAbs().maxCoeff(), 0.04)
        << "t " << t << ": world positions expected (final loss " << r.final_loss << "), got\n"
        << free.actions.leftCols(3);
    // Guided by the chunk's own start in world positions.
    const Eigen::MatrixXd condition = expected.topRows(2);
    const PolicyOutput guided = policy->Predict({obs, {}}, &condition, 1.0, 5);
    EXPECT_TRUE(guided.guided);
    EXPECT_LT((guided.actions.leftCols(3) - expected.leftCols(3)).cwiseAbs().maxCoeff(), 0.04)
        << "t " << t << ", guided:\n"
        << guided.actions.leftCols(3);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace sail::policy
