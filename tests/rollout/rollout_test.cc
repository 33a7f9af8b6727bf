// In-process episodes: every task's scripted operator succeeds on fixed
// seeds, a collected demo is a pure function of its seed, its arrays are
// consistent, and replaying it reproduces the task.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "demo_oracle.h"
#include "sail/client/control_loop.h"
#include "sail/client/policy_runtime.h"
#include "sail/common/check.h"
#include "sail/policy/action_encoding.h"
#include "sail/policy/observation_keys.h"
#include "sail/rollout/demos.h"

namespace sail::rollout {
namespace {

const std::string kData = SAIL_TEST_DATA_DIR;

worlds::WorldSpec World(const std::string& name) {
  return worlds::LoadWorldSpec(kData + "/worlds/" + name + ".yaml");
}

class Demonstrators : public ::testing::TestWithParam<std::string> {};

TEST_P(Demonstrators, SucceedOnFixedSeeds) {
  const std::string task = GetParam();
  LocalEpisode ep(World(task), controller::TeleopGains());
  // Fixed seeds here; the 50-seed success rate is reported by `sail collect`.
  for (const uint64_t seed : {11u}) {
    const dataset::Demo d = CollectDemo(&ep, task, seed, {});
    EXPECT_TRUE(d.success) << task << " seed " << seed << " failed after " << d.timestamps_s.back()
                           << " s";
    EXPECT_NO_THROW(d.Validate());
    EXPECT_LT(d.timestamps_s.back(), ep.world().spec().t_max_s);
  }
}

INSTANTIATE_TEST_SUITE_P(Tasks, Demonstrators,
                         ::testing::Values("lift", "stack", "can", "square", "stacking_cups",
                                           "plate_fruits", "bimanual_serve", "mug_cleanup",
                                           "baking", "folding_cloth", "wiping_board",
                                           "pack_chicken"));

// Wiping Board's demos record the line (marks: its ends and the fraction
// left), which the operator wipes away.
TEST(Collect, AWipingDemoRecordsTheLineAndTheOperatorWipesIt) {
  LocalEpisode ep(World("wiping_board"), controller::TeleopGains());
  const dataset::Demo d = CollectDemo(&ep, "wiping_board", 3, {});
  ASSERT_TRUE(d.success);
  ASSERT_TRUE(d.obs.count(policy::kMarksKey));
  const dataset::RowMatrix& m = d.obs.at(policy::kMarksKey);
  ASSERT_EQ(m.cols(), policy::kMarkValues);
  EXPECT_EQ(m.rows(), d.actions.rows());
  EXPECT_DOUBLE_EQ(m(0, 4), 1.0) << "the line starts whole";
  // The last sample precedes the period in which it is judged wiped.
  EXPECT_LE(m(m.rows() - 1, 4), 0.1) << "and ends wiped";
  for (Eigen::Index r = 1; r < m.rows(); ++r) ASSERT_LE(m(r, 4), m(r - 1, 4)) << "marks return";
  EXPECT_NEAR(std::hypot(m(0, 2) - m(0, 0), m(0, 3) - m(0, 1)), 0.18, 1e-9) << "an 18 cm line";
  EXPECT_EQ(m(0, 0), m(m.rows() - 1, 0)) << "that stays where it was drawn";
  LocalEpisode lift(World("lift"), controller::TeleopGains());
  EXPECT_FALSE(CollectDemo(&lift, "lift", 3, {}).obs.count(policy::kMarksKey));
}

// Mug Cleanup's demos record the drawer's slide (articulation_q), which the
// operator pulls open and pushes shut.
TEST(Collect, AnArticulatedTasksDemoRecordsItsJointsAndTheOperatorMovesThem) {
  LocalEpisode ep(World("mug_cleanup"), controller::TeleopGains());
  const dataset::Demo d = CollectDemo(&ep, "mug_cleanup", 3, {});
  ASSERT_TRUE(d.success);
  ASSERT_TRUE(d.obs.count(policy::kArticulationKey));
  const dataset::RowMatrix& q = d.obs.at(policy::kArticulationKey);
  ASSERT_EQ(q.cols(), 1);
  EXPECT_EQ(q.rows(), d.actions.rows());
  EXPECT_LE(q(0, 0), 0.02) << "the drawer starts closed to 2 cm open";
  EXPECT_GT(q.col(0).maxCoeff(), 0.14) << "the operator pulls it open";
  EXPECT_LE(q(q.rows() - 1, 0), 0.01) << "and pushes it shut";
  // Worlds without articulations record no such key.
  LocalEpisode lift(World("lift"), controller::TeleopGains());
  EXPECT_FALSE(CollectDemo(&lift, "lift", 3, {}).obs.count(policy::kArticulationKey));
}

// Baking's demos record the door's hinge, which starts swung open and the
// operator pushes shut round its arc after putting the bowl on the rack.
TEST(Collect, ABakingDemoSwingsTheDoorShutAfterTheBowlIsOnTheRack) {
  LocalEpisode ep(World("baking"), controller::TeleopGains());
  const dataset::Demo d = CollectDemo(&ep, "baking", 3, {});
  ASSERT_TRUE(d.success);
  const dataset::RowMatrix& q = d.obs.at(policy::kArticulationKey);
  ASSERT_EQ(q.cols(), 1);
  EXPECT_GE(q(0, 0), 1.45) << "the door starts open, 83 to 97 degrees";
  EXPECT_LE(q(q.rows() - 1, 0), 0.05) << "and ends shut";
  // The door stays open until the bowl is in: it starts to move only once
  // the bowl has risen onto the rack's height inside the oven.
  const dataset::RowMatrix& bowl = d.obs.at(policy::kObjectKey);  // x y z, quaternion
  const Eigen::Isometry3d oven = ep.world().spec().articulations.at(0).base_pose;
  Eigen::Index first_swing = 0;
  while (first_swing < q.rows() && q(first_swing, 0) > q(0, 0) - 0.01) ++first_swing;
  ASSERT_LT(first_swing, q.rows());
  const Eigen::Vector3d bowl_in_oven =
      oven.inverse() * Eigen::Vector3d(bowl.block<1, 3>(first_swing, 0).transpose());
  EXPECT_NEAR(bowl_in_oven.z(), 0.10, 0.005) << "the bowl rests on the rack";
  EXPECT_GT(bowl_in_oven.x(), -0.14) << "inside the chamber";
}

// A folded cloth collides with itself: the half the operator lays over the
// other rests on it, its nodes above those beneath, instead of passing
// through to the table.
TEST(Collect, AFoldedClothsTopLayerLiesOnItsBottomLayer) {
  LocalEpisode ep(World("folding_cloth"), controller::TeleopGains());
  const dataset::Demo d = CollectDemo(&ep, "folding_cloth", 2, {});
  ASSERT_TRUE(d.success);
  const worlds::ClothSpec& spec = ep.world().spec().cloths.at(0);
  const server::ClothState s = ep.world().cloth_state(0);
  const int nx = spec.nodes[0], ny = spec.nodes[1];
  // Node ix + nx * iy; rows iy < 3 are the -y edge the operator carried
  // over, rows iy >= ny - 3 the +y edge it was laid on.
  std::vector<double> top, bottom;
  for (int iy = 0; iy < ny; ++iy)
    for (int ix = 0; ix < nx; ++ix) {
      if (iy < 3) top.push_back(s.positions_m(ix + nx * iy, 2));
      if (iy >= ny - 3) bottom.push_back(s.positions_m(ix + nx * iy, 2));
    }
  const auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  std::printf("folded edge's rows at z %.4f m (median), the rows beneath at %.4f m\n", median(top),
              median(bottom));
  EXPECT_GT(median(top) - median(bottom), 0.003) << "the folded layer passed through the cloth";
}

TEST(LocalEpisode, AnEpisodeEndsAtTheTickItsTaskIsJudgedDoneAsAServedWorldDoes) {
  worlds::WorldSpec spec = World("lift");
  ASSERT_EQ(spec.physics.control_period_ticks, 2);
  spec.t_max_s = 5 * spec.physics.dt_s;  // the limit falls inside the third period
  LocalEpisode ep(spec, controller::TeleopGains());
  ep.Reset(3);
  std::vector<client::ControlTarget> hold(1);
  hold[0].pose = ep.Observe().arms[0].tcp_pose;
  while (!ep.done()) ep.Step(hold);
  EXPECT_EQ(ep.world().tick(), 5);
  EXPECT_TRUE(ep.world().status().timed_out);
  // Asked to run past the end (a demo recorded past success), it steps whole periods.
  ep.Reset(3);
  ep.set_run_past_end(true);
  while (!ep.done()) ep.Step(hold);
  EXPECT_EQ(ep.world().tick(), 6);
}

TEST(Collect, ADemoIsAPureFunctionOfItsSeed) {
  LocalEpisode ep(World("lift"), controller::TeleopGains());
  const dataset::Demo a = CollectDemo(&ep, "lift", 5, {});
  const dataset::Demo b = CollectDemo(&ep, "lift", 5, {});
  const dataset::Demo c = CollectDemo(&ep, "lift", 6, {});
  EXPECT_EQ(a.actions, b.actions);
  EXPECT_EQ(a.actions_reached, b.actions_reached);
  EXPECT_EQ(a.obs.at("object"), b.obs.at("object"));
  EXPECT_FALSE(a.actions.rows() == c.actions.rows() && a.actions == c.actions);
}

TEST(Collect, ArraysLineUp) {
  LocalEpisode ep(World("stack"), controller::TeleopGains());
  const dataset::Demo d = CollectDemo(&ep, "stack", 3, {});
  ASSERT_TRUE(d.success);
  const int n = d.num_samples();
  ASSERT_GT(n, 40);
  // 20 Hz samples.
  for (int i = 1; i < n; ++i)
    EXPECT_NEAR(d.timestamps_s[static_cast<size_t>(i)] - d.timestamps_s[static_cast<size_t>(i - 1)],
                kDemoPeriodS, 1e-9);
  // The reached action of sample i is the observed pose of sample i + 1.
  const dataset::RowMatrix& pos = d.obs.at("robot0_eef_pos");
  for (int i = 0; i + 1 < n; ++i)
    for (int k = 0; k < 3; ++k) EXPECT_DOUBLE_EQ(d.actions_reached(i, k), pos(i + 1, k));
  // The gripper column repeats the commanded width.
  for (int i = 0; i < n; ++i) EXPECT_EQ(d.actions_reached(i, 9), d.actions(i, 9));
  // The robot is observed with the object positions training derives.
  EXPECT_EQ(d.obs.at("object_pos"), policy::ObjectPositions(d.obs.at("object")));
  EXPECT_TRUE(d.obs.at("object_rel_pos")
                  .isApprox(policy::ObjectRelativePositions(d.obs.at("object"), {pos})));
  // Commanded and reached differ under the low-gain controller, but not wildly.
  double max_gap = 0, sum_gap = 0;
  for (int i = 0; i + 1 < n; ++i) {
    const double gap = (d.actions.row(i).head<3>() - d.actions_reached.row(i).head<3>()).norm();
    max_gap = std::max(max_gap, gap);
    sum_gap += gap;
  }
  EXPECT_GT(sum_gap / n, 0.002) << "the teleop controller should lag its commands";
  EXPECT_LT(max_gap, 0.08);
  // Rotations are orthonormal 6-D columns.
  for (int i = 0; i < n; ++i) {
    const Eigen::Isometry3d p = UnpackPose(d.actions.row(i).data());
    EXPECT_NEAR(
        p.linear().col(0).dot(Eigen::Vector3d(d.actions(i, 3), d.actions(i, 4), d.actions(i, 5))),
        1.0, 1e-9);
  }
}

TEST(Collect, ADemoRecordedPastSuccessKeepsItsPrefixAndShowsTheLiftHeld) {
  LocalEpisode ep(World("lift"), controller::TeleopGains());
  const dataset::Demo at_success = CollectDemo(&ep, "lift", 3, {});
  CollectOptions o;
  o.record_after_success_s = 0.5;
  const dataset::Demo after = CollectDemo(&ep, "lift", 3, o);
  ASSERT_TRUE(at_success.success);
  ASSERT_TRUE(after.success);
  // The same episode up to success, then 0.5 s (10 samples) more.
  const int n = at_success.num_samples();
  ASSERT_EQ(after.num_samples(), n + 10);
  EXPECT_EQ(after.actions.topRows(n - 1), at_success.actions.topRows(n - 1));
  EXPECT_NEAR(after.timestamps_s.back() - at_success.timestamps_s.back(), 0.5, 1e-9);
  // Ended at success the cube is still rising; past it the script's lift
  // slows to its hold.
  const auto z_speed = [](const dataset::Demo& d, int row) {
    return (d.actions_reached(row, 2) - d.actions_reached(row - 1, 2)) / 0.05;
  };
  EXPECT_GT(z_speed(at_success, n - 2), 0.05) << "the demo ended mid-lift";
  EXPECT_LT(z_speed(after, after.num_samples() - 2), z_speed(at_success, n - 2) / 2);
}

TEST(Collect, CamerasAreRecordedAtTheSampleRate) {
  LocalEpisode ep(World("lift"), controller::TeleopGains());
  auto frames = MakeFrameSource(ep.world());
  CollectOptions o;
  o.cameras = {"wrist"};
  const dataset::Demo d = CollectDemo(&ep, "lift", 2, o, frames.get());
  ASSERT_EQ(d.images.count("wrist"), 1u);
  EXPECT_EQ(d.images.at("wrist").frames(), d.num_samples());
  EXPECT_EQ(d.images.at("wrist").width_px, 128);
}

TEST(Replay, ReachedPosesAtDemoSpeedRepeatTheDemo) {
  LocalEpisode ep(World("lift"), controller::TeleopGains());
  const dataset::Demo d = CollectDemo(&ep, "lift", 9, {});
  ASSERT_TRUE(d.success);
  const ReplayResult r = ReplayDemo(&ep, d, ReplayTarget::kReached, 1.0,
                                    controller::OscGains::FromStiffness(1000, 1000, 1.0));
  EXPECT_TRUE(r.success);
  EXPECT_LT(r.rms_tracking_m, 0.01);
  EXPECT_LT(r.time_s, d.timestamps_s.back() + 1.0);
  // Twice as fast finishes sooner.
  const ReplayResult fast = ReplayDemo(&ep, d, ReplayTarget::kReached, 0.5,
                                       controller::OscGains::FromStiffness(1000, 1000, 1.0));
  EXPECT_TRUE(fast.success);
  EXPECT_LT(fast.time_s, r.time_s - 1.0);
}

// A reached pose is recorded one sample after the command that led to it,
// but the gripper command still went out at its own sample: replaying either
// target closes the gripper at the same time.
TEST(Replay, ReachedPosesKeepTheGripperCommandsAtTheirOwnTimes) {
  LocalEpisode ep(World("lift"), controller::TeleopGains());
  const dataset::Demo d = CollectDemo(&ep, "lift", 9, {});
  ASSERT_TRUE(d.success);
  int first = 1;
  while (first < d.num_samples() && d.actions(first, 9) == d.actions(first - 1, 9)) ++first;
  ASSERT_LT(first, d.num_samples());
  const double demo_s = d.timestamps_s[static_cast<size_t>(first)];
  const auto gains = controller::OscGains::FromStiffness(1000, 1000, 1.0);
  for (const double c : {1.0, 0.5}) {
    const ReplayResult commanded = ReplayDemo(&ep, d, ReplayTarget::kCommanded, c, gains);
    const ReplayResult reached = ReplayDemo(&ep, d, ReplayTarget::kReached, c, gains);
    EXPECT_NEAR(commanded.first_gripper_change_s, c * demo_s, 0.0015) << "c " << c;
    EXPECT_NEAR(reached.first_gripper_change_s, commanded.first_gripper_change_s, 0.0015)
        << "c " << c;
  }
  // Gripper times must be as many as the widths, finite and ascending.
  const std::vector<controller::TimedPose> poses{{0.0, Eigen::Isometry3d::Identity()},
                                                 {1.0, Eigen::Isometry3d::Identity()}};
  EXPECT_THROW(client::TrajectoryTarget(poses, {0.08, 0.0}, 1.0, false, {0.0}), Error);
  EXPECT_THROW(client::TrajectoryTarget(poses, {0.08, 0.0}, 1.0, false, {0.5, 0.2}), Error);
  client::TrajectoryTarget t(poses, {0.08, 0.0}, 0.5, false, {0.0, 0.6});
  EXPECT_DOUBLE_EQ(t.At(0.29).gripper.width_m, 0.08);
  EXPECT_DOUBLE_EQ(t.At(0.31).gripper.width_m, 0.0);
}

TEST(Replay, MismatchedDemoIsRefused) {
  LocalEpisode lift(World("lift"), controller::TeleopGains());
  LocalEpisode serve(World("bimanual_serve"), controller::TeleopGains());
  const dataset::Demo d = CollectDemo(&lift, "lift", 1, {});
  EXPECT_THROW(ReplayDemo(&serve, d, ReplayTarget::kReached, 1.0, controller::TeleopGains()),
               Error);
  EXPECT_THROW(ReplayDemo(&lift, d, ReplayTarget::kReached, 0.0, controller::TeleopGains()), Error);
}

}  // namespace
}  // namespace sail::rollout

// The policy runtime (client/policy_runtime.h) on episodes in this process.
namespace sail::rollout {
namespace {

using client::ChunkRecord;
using client::PolicyRolloutOptions;
using client::PolicyRolloutResult;
using client::RunPolicyEpisode;

TEST(PolicyRollout, ExecutesChunksAtTheDemoRate) {
  LocalEpisode ep(World("lift"), controller::TeleopGains());
  const dataset::Demo demo = CollectDemo(&ep, "lift", 4, {});
  ASSERT_TRUE(demo.success);
  policy::PolicyConfig config;
  config.obs_keys = {"robot0_eef_pos", "object"};
  DemoOracle oracle(demo, WorldLayout(ep.world(), config, "lift"), config);
  EXPECT_EQ(oracle.layout().obs_dim, 3 + 7);
  EXPECT_EQ(oracle.layout().action_dim, 10);
  PolicyRolloutOptions dp;
  dp.check_action_source = false;  // the oracle replays reached poses
  const PolicyRolloutResult r = RunPolicyEpisode(&ep, &oracle, 4, dp);
  EXPECT_TRUE(r.success);
  // One chunk per 8 x 50 ms of sim time.
  EXPECT_NEAR(r.inferences, std::ceil(r.time_s / 0.4), 1.0);
  EXPECT_EQ(r.inferences, oracle.calls);
}

// A policy that always asks for the same small displacement per action, as
// an Aggregated Actions policy would (delta poses), keeping the start
// orientation and an open gripper.
// A hand-written policy for one arm: chunks at the start orientation, gripper
// open, with positions the subclass writes.
class ScriptedPolicy : public policy::Policy {
 public:
  ScriptedPolicy(policy::PolicyLayout layout, policy::PolicyConfig config, Eigen::Isometry3d start)
      : layout_(std::move(layout)), config_(std::move(config)), start_(start) {}
  const policy::PolicyLayout& layout() const override { return layout_; }
  const policy::PolicyConfig& config() const override { return config_; }
  const Eigen::Isometry3d& start() const { return start_; }

 protected:
  // H_p rows at the start pose.
  policy::PolicyOutput StartChunk() const {
    policy::PolicyOutput out;
    out.actions.resize(config_.pred_horizon, policy::kActionDimsPerArm);
    double packed[policy::kActionDimsPerArm];
    policy::PackAction(start_, 0.08, packed);
    for (int k = 0; k < config_.pred_horizon; ++k)
      for (int i = 0; i < policy::kActionDimsPerArm; ++i) out.actions(k, i) = packed[i];
    out.critical = Eigen::VectorXd::Zero(config_.pred_horizon);
    return out;
  }

 private:
  policy::PolicyLayout layout_;
  policy::PolicyConfig config_;
  Eigen::Isometry3d start_;
};

// Delta poses: every action a 2 mm step along +x.
class ConstantStep : public ScriptedPolicy {
 public:
  using ScriptedPolicy::ScriptedPolicy;
  policy::PolicyOutput Predict(const policy::PolicyInput&, const Eigen::MatrixXd*, double,
                               uint64_t) override {
    policy::PolicyOutput out = StartChunk();
    for (Eigen::Index k = 0; k < out.actions.rows(); ++k)
      out.actions.block<1, 3>(k, 0) << kStep_m, 0.0, 0.0;
    return out;
  }
  static constexpr double kStep_m = 0.002;
};

// A scripted policy P for Lift, observing the end-effector position, with
// `source` actions, starting at the tool pose after ep->Reset(seed).
template <typename P>
P LiftScripted(LocalEpisode* ep, uint64_t seed, const std::string& source) {
  ep->Reset(seed);
  policy::PolicyConfig config;
  config.obs_keys = {"robot0_eef_pos"};
  config.action_source = ParseEnum<policy::ActionSource>(source);
  return P(WorldLayout(ep->world(), config, "lift"), config, ep->Observe().arms[0].tcp_pose);
}

TEST(PolicyRollout, AggregatedActionsMoveOnFromTheTargetInEffect) {
  LocalEpisode ep(World("lift"), controller::TeleopGains());
  ConstantStep pi = LiftScripted<ConstantStep>(&ep, 3, "aggregated");
  const Eigen::Isometry3d start = ep.Observe().arms[0].tcp_pose;
  PolicyRolloutOptions o;
  o.method = client::MethodByName("aggregated_actions");
  o.record = true;
  const PolicyRolloutResult r = RunPolicyEpisode(&ep, &pi, 3, o);
  ASSERT_GE(r.chunks.size(), 3u);
  // The first chunk starts at the start pose; each later one at the target
  // in effect when it was observed: the first chunk's action 8 (DP executes
  // eight intervals, then observes).
  const double x0 = start.translation().x(), step = ConstantStep::kStep_m;
  for (int k = 0; k < pi.config().pred_horizon; ++k) {
    EXPECT_NEAR(r.chunks[0].actions(k, 0), x0 + (k + 1) * step, 1e-9) << "action " << k;
    EXPECT_NEAR(r.chunks[0].actions(k, 1), start.translation().y(), 1e-9);
  }
  EXPECT_NEAR(r.chunks[1].actions(0, 0), r.chunks[0].actions(8, 0) + step, 1e-9);
  // The arm follows: 8 steps of 2 mm per chunk.
  const double moved_m = r.tool_positions_m.back()[0] - x0;
  EXPECT_GT(moved_m, 0.5 * 8 * step * static_cast<double>(r.chunks.size()));
}

// Always a pre-shape width a little off the demos' 45 mm, as a diffusion
// policy predicts it.
class PreShape : public ScriptedPolicy {
 public:
  using ScriptedPolicy::ScriptedPolicy;
  policy::PolicyOutput Predict(const policy::PolicyInput&, const Eigen::MatrixXd*, double,
                               uint64_t) override {
    policy::PolicyOutput out = StartChunk();
    out.actions.col(policy::kGripperIndex).setConstant(0.047);
    return out;
  }
};

TEST(PolicyRollout, PredictedGripperWidthsSnapToTheWidthsTheDemosCommanded) {
  LocalEpisode ep(World("lift"), controller::TeleopGains());
  PolicyRolloutOptions o;
  o.record = true;
  auto first_width = [&](PreShape pi) {
    const PolicyRolloutResult r = RunPolicyEpisode(&ep, &pi, 3, o);
    EXPECT_FALSE(r.chunks.empty());
    return r.chunks.empty() ? -1.0 : r.chunks[0].actions(0, policy::kGripperIndex);
  };
  // The checkpoint lists the demos' widths: the pre-shape is kept.
  PreShape listed = LiftScripted<PreShape>(&ep, 3, "commanded");
  policy::PolicyLayout layout = listed.layout();
  layout.gripper_levels_m = {{0.0, 0.045, 0.08}};
  EXPECT_DOUBLE_EQ(first_width(PreShape(layout, listed.config(), listed.start())), 0.045);
  // Without the list (older checkpoints): open or closed, the nearer.
  EXPECT_DOUBLE_EQ(first_width(LiftScripted<PreShape>(&ep, 3, "commanded")), ep.gripper_open_m(0));
}

TEST(PolicyRollout, RefusesAPolicyForAnotherLayout) {
  LocalEpisode ep(World("bimanual_serve"), controller::TeleopGains());
  LocalEpisode lift(World("lift"), controller::TeleopGains());
  policy::PolicyConfig config;
  config.obs_keys = {"robot0_eef_pos"};
  DemoOracle oracle(CollectDemo(&lift, "lift", 1, {}), WorldLayout(lift.world(), config, "lift"),
                    config);
  PolicyRolloutOptions dp;
  dp.check_action_source = false;
  EXPECT_THROW(RunPolicyEpisode(&ep, &oracle, 1, dp), Error);
}

// Moves the tool along +x from where it is observed, at a lateral offset
// (-1, 0 or +1 cm in y) that the sampling seed picks: a policy with three
// modes, which DP may switch between from one chunk to the next.
class ThreeModes : public ScriptedPolicy {
 public:
  using ScriptedPolicy::ScriptedPolicy;
  policy::PolicyOutput Predict(const policy::PolicyInput& in, const Eigen::MatrixXd*, double,
                               uint64_t seed) override {
    ++calls;
    policy::PolicyOutput out = StartChunk();
    const double offset_m = 0.01 * (static_cast<double>(seed % 3) - 1.0);
    const double x = in.obs(in.obs.rows() - 1, 0);
    for (Eigen::Index k = 0; k < out.actions.rows(); ++k) {
      out.actions(k, 0) = x + 0.002 * static_cast<double>(k + 1);
      out.actions(k, 1) = start().translation().y() + offset_m;
    }
    return out;
  }
  int calls = 0;
};

// How many chunks start at another lateral offset than the one before.
int ModeSwitches(const PolicyRolloutResult& r) {
  int switches = 0;
  for (size_t k = 1; k < r.chunks.size(); ++k)
    if (std::abs(r.chunks[k].actions(0, 1) - r.chunks[k - 1].actions(0, 1)) > 1e-6) ++switches;
  return switches;
}

TEST(PolicyRollout, BidFastKeepsOneModeWhereDpFastSwitches) {
  LocalEpisode ep(World("lift"), controller::TeleopGains());
  ThreeModes pi = LiftScripted<ThreeModes>(&ep, 2, "commanded");
  PolicyRolloutOptions o;
  o.record = true;
  o.method = client::MethodByName("dp_fast", 0.5);
  const PolicyRolloutResult dp = RunPolicyEpisode(&ep, &pi, 2, o);
  ASSERT_GE(dp.chunks.size(), 10u);
  EXPECT_GT(ModeSwitches(dp), static_cast<int>(dp.chunks.size()) / 2);
  EXPECT_EQ(pi.calls, dp.inferences);
  // BID: 8 samples per decision; the first the consensus (no offset), then
  // always the mode the last chunk planned.
  o.method = client::MethodByName("bid_fast", 0.5);
  pi.calls = 0;
  const PolicyRolloutResult bid = RunPolicyEpisode(&ep, &pi, 2, o);
  EXPECT_EQ(ModeSwitches(bid), 0);
  EXPECT_EQ(pi.calls, 8 * bid.inferences);
  EXPECT_NEAR(bid.chunks[0].actions(0, 1), ep.Observe().arms[0].tcp_pose.translation().y(), 0.02);
  // Backward coherence alone keeps whichever mode the first chunk took.
  o.method.bid.forward_weight = 0.0;
  const PolicyRolloutResult backward = RunPolicyEpisode(&ep, &pi, 2, o);
  EXPECT_EQ(ModeSwitches(backward), 0);
  o.method.bid.forward_weight = 1.0;
  // A pure function of the seed.
  const PolicyRolloutResult again = RunPolicyEpisode(&ep, &pi, 2, o);
  ASSERT_EQ(again.chunks.size(), bid.chunks.size());
  for (size_t k = 0; k < bid.chunks.size(); ++k)
    EXPECT_EQ(again.chunks[k].actions, bid.chunks[k].actions);
  // A weak policy is sampled as often as the policy.
  ThreeModes weak = pi;
  weak.calls = 0;
  o.bid_weak = &weak;
  const PolicyRolloutResult contrasted = RunPolicyEpisode(&ep, &pi, 2, o);
  EXPECT_EQ(weak.calls, 8 * contrasted.inferences);
}

// Commanded poses along one line, indexed by how many actions the method
// executed before it observed: chunk i's action j is the line's point
// 8 i + j. Consecutive chunks agree exactly when they are compared at the
// same point of the motion.
class LineByProgress : public ScriptedPolicy {
 public:
  using ScriptedPolicy::ScriptedPolicy;
  policy::PolicyOutput Predict(const policy::PolicyInput&, const Eigen::MatrixXd*, double,
                               uint64_t) override {
    policy::PolicyOutput out = StartChunk();
    for (Eigen::Index k = 0; k < out.actions.rows(); ++k)
      out.actions(k, 0) += kStep_m * static_cast<double>(8 * calls + k);
    ++calls;
    return out;
  }
  static constexpr double kStep_m = 0.002;
  int calls = 0;
};

// DP holds while it waits for a chunk. The rows of a chunk that it never
// executed belong after that hold, so they meet the next chunk's rows for
// the same motion, and CON and WED of chunks that agree are zero.
TEST(PolicyRollout, RecordedChunksLineUpByMotionAcrossTheHoldsOfDiffusionPolicy) {
  LocalEpisode ep(World("lift"), controller::TeleopGains());
  LineByProgress pi = LiftScripted<LineByProgress>(&ep, 3, "commanded");
  PolicyRolloutOptions o;
  o.inference_delay_s = 0.1;
  o.record = true;
  const PolicyRolloutResult r = RunPolicyEpisode(&ep, &pi, 3, o);
  ASSERT_GE(r.chunks.size(), 5u);
  int compared = 0;
  for (size_t k = 1; k < r.chunks.size(); ++k) {
    const ChunkRecord &before = r.chunks[k - 1], &now = r.chunks[k];
    EXPECT_NEAR(now.times_s.front(), now.t_arrive_s, 1e-9);  // DP starts at the arrival
    for (size_t j = 0; j < now.times_s.size(); ++j)
      for (size_t i = 0; i < before.times_s.size(); ++i)
        if (std::abs(before.times_s[i] - now.times_s[j]) < 1e-9) {
          EXPECT_NEAR(before.actions(static_cast<Eigen::Index>(i), 0),
                      now.actions(static_cast<Eigen::Index>(j), 0), 1e-12)
              << "chunk " << k << " row " << j << " against row " << i;
          ++compared;
        }
  }
  EXPECT_GT(compared, 5 * static_cast<int>(r.chunks.size()));
}

TEST(PolicyRollout, BidRefusesDeltaActions) {
  LocalEpisode ep(World("lift"), controller::TeleopGains());
  ConstantStep pi = LiftScripted<ConstantStep>(&ep, 3, "aggregated");
  PolicyRolloutOptions o;
  o.method = client::MethodByName("aggregated_actions");
  o.method.bid.samples = 4;
  EXPECT_THROW(RunPolicyEpisode(&ep, &pi, 3, o), Error);
}

TEST(SailRollout, RunsFasterThanTheDemoUnderDelayWithoutRunningOut) {
  LocalEpisode ep(World("lift"), controller::TeleopGains());
  const dataset::Demo demo = CollectDemo(&ep, "lift", 4, {});
  ASSERT_TRUE(demo.success);
  policy::PolicyConfig config;
  config.obs_keys = {"robot0_eef_pos", "object"};
  config.action_source = policy::ActionSource::kReached;
  DemoOracle oracle(demo, WorldLayout(ep.world(), config, "lift"), config);
  PolicyRolloutOptions o;
  o.method = client::MethodByName("sail", 0.5);
  o.inference_delay_s = 0.1;
  o.record = true;
  const PolicyRolloutResult r = RunPolicyEpisode(&ep, &oracle, 4, o);
  EXPECT_TRUE(r.success);
  EXPECT_LT(r.time_s, 0.85 * demo.timestamps_s.back());  // faster than the demo
  EXPECT_EQ(r.schedule.exhaustions, 0);
  EXPECT_GT(r.guided_inferences, r.inferences / 2);  // the oracle tracks: mostly guided
  EXPECT_EQ(r.guided_inferences, oracle.guided);
  EXPECT_GT(r.mean_speed_factor, 0.5);  // slowed down around the grasp
  EXPECT_LT(r.mean_speed_factor, 0.9);
  ASSERT_EQ(static_cast<int>(r.chunks.size()), r.inferences);
  for (const ChunkRecord& c : r.chunks) EXPECT_NEAR(c.t_arrive_s - c.t_obs_s, 0.1, 1e-9);
  // The first chunk waited for its arrival with the robot holding: its
  // rows are recorded where the scheduler put them, after the arrival.
  const double first_interval_s = r.chunks[0].times_s.front() - r.chunks[0].t_arrive_s;
  EXPECT_TRUE(std::abs(first_interval_s - 0.025) < 1e-9 || std::abs(first_interval_s - 0.05) < 1e-9)
      << first_interval_s;
  EXPECT_EQ(r.stale_guided_inferences, 0);  // 100 ms is 4 intervals of 25 ms: H_c
  EXPECT_EQ(r.t_s.size(), r.tool_positions_m.size());

  // The same method and seed give the same episode.
  DemoOracle again(demo, oracle.layout(), config);
  const PolicyRolloutResult r2 = RunPolicyEpisode(&ep, &again, 4, o);
  EXPECT_EQ(r2.time_s, r.time_s);
  EXPECT_EQ(r2.tool_positions_m.back(), r.tool_positions_m.back());

  // DP with the same delay waits for every chunk; a policy for another
  // action source is refused.
  PolicyRolloutOptions dp;
  dp.inference_delay_s = 0.1;
  dp.check_action_source = false;
  dp.record = true;
  DemoOracle slow(demo, oracle.layout(), config);
  const PolicyRolloutResult d = RunPolicyEpisode(&ep, &slow, 4, dp);
  EXPECT_GE(d.schedule.exhaustions, d.inferences - 2);
  EXPECT_GT(d.time_s, r.time_s);
  // DP executes 8 intervals of a chunk; the record keeps all 16 actions,
  // 50 ms apart, so consecutive chunks overlap in time. These are reached
  // poses: action j is where the robot should be at the end of its
  // interval, the first one interval after the arrival. The 8 it did not
  // execute come after the 100 ms it then held waiting for the next chunk.
  ASSERT_GE(d.chunks.size(), 2u);
  ASSERT_EQ(d.chunks[0].actions.rows(), config.pred_horizon);
  EXPECT_NEAR(d.chunks[0].times_s.front() - d.chunks[0].t_arrive_s, kDemoPeriodS, 1e-9);
  EXPECT_NEAR(d.chunks[0].times_s[7] - d.chunks[0].t_arrive_s, 8 * kDemoPeriodS, 1e-9);
  EXPECT_NEAR(d.chunks[0].times_s.back() - d.chunks[0].t_arrive_s,
              config.pred_horizon * kDemoPeriodS + 0.1, 1e-9);
  EXPECT_NEAR(d.chunks[0].times_s[8], d.chunks[1].times_s[0], 1e-9);
  EXPECT_GT(d.chunks[0].times_s.back(), d.chunks[1].t_arrive_s);
  PolicyRolloutOptions strict;
  EXPECT_THROW(RunPolicyEpisode(&ep, &slow, 4, strict), Error);
}

// The paper's simulated delay: a chunk arrives once the robot has executed
// the next 4 actions of its plan, so the delay scales with the speed.
TEST(SailRollout, ADelayInActionsLastsAsLongAsTheRobotsNextActions) {
  LocalEpisode ep(World("lift"), controller::TeleopGains());
  const dataset::Demo demo = CollectDemo(&ep, "lift", 4, {});
  policy::PolicyConfig config;
  config.obs_keys = {"robot0_eef_pos", "object"};
  config.action_source = policy::ActionSource::kReached;
  DemoOracle oracle(demo, WorldLayout(ep.world(), config, "lift"), config);
  PolicyRolloutOptions o;
  o.method = client::MethodByName("sail_no_as", 0.5);  // 25 ms intervals throughout
  o.delay_actions = 4;
  o.inference_delay_s = 1.0;  // not used with a delay in actions
  o.record = true;
  const PolicyRolloutResult r = RunPolicyEpisode(&ep, &oracle, 4, o);
  EXPECT_TRUE(r.success);
  ASSERT_GE(r.chunks.size(), 5u);
  for (const ChunkRecord& c : r.chunks) EXPECT_NEAR(c.t_arrive_s - c.t_obs_s, 0.1, 1e-9);
  EXPECT_EQ(r.schedule.exhaustions, 0);
  EXPECT_EQ(r.stale_guided_inferences, 0);  // 4 actions: as many as guidance conditions on
  EXPECT_GT(r.guided_inferences, r.inferences / 2);
  // Observed every 8 actions of motion, each chunk's executed part starting
  // after the 4 its guidance covered; the first chunk's 8 began when it
  // arrived, after the 100 ms the robot held at the start.
  for (size_t k = 1; k < r.chunks.size(); ++k)
    EXPECT_NEAR(r.chunks[k].t_obs_s - r.chunks[k - 1].t_obs_s, k == 1 ? 0.3 : 0.2, 0.0025) << k;
  // Diffusion Policy placed latency-aware (as in the paper's simulation):
  // at c = 1 the delay is 4 intervals of 50 ms, and it never waits.
  LineByProgress line = LiftScripted<LineByProgress>(&ep, 3, "commanded");
  PolicyRolloutOptions dp;
  dp.method.placement = client::ChunkPlacement::kLatencyAware;
  dp.delay_actions = 4;
  dp.record = true;
  const PolicyRolloutResult d = RunPolicyEpisode(&ep, &line, 3, dp);
  ASSERT_GE(d.chunks.size(), 3u);
  for (const ChunkRecord& c : d.chunks) EXPECT_NEAR(c.t_arrive_s - c.t_obs_s, 0.2, 1e-9);
  EXPECT_EQ(d.schedule.exhaustions, 0);
  // More than H_p actions of delay is refused.
  dp.delay_actions = 16;
  EXPECT_THROW(RunPolicyEpisode(&ep, &line, 3, dp), Error);
}

// Guidance conditions a chunk's first H_c actions. At c 0.25 a 100 ms delay
// spans 8 intervals of 12.5 ms: those actions would all be past on arrival.
TEST(SailRollout, RefusesADelayThatLeavesTheGuidedActionsStale) {
  LocalEpisode ep(World("lift"), controller::TeleopGains());
  const dataset::Demo demo = CollectDemo(&ep, "lift", 4, {});
  policy::PolicyConfig config;
  config.obs_keys = {"robot0_eef_pos", "object"};
  config.action_source = policy::ActionSource::kReached;
  DemoOracle oracle(demo, WorldLayout(ep.world(), config, "lift"), config);
  PolicyRolloutOptions o;
  o.method = client::MethodByName("sail", 0.25);
  o.inference_delay_s = 0.1;
  try {
    RunPolicyEpisode(&ep, &oracle, 4, o);
    ADD_FAILURE() << "a 100 ms delay at c 0.25 with H_c = 4 was not refused";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("spans 8 action intervals"), std::string::npos) << what;
    EXPECT_NE(what.find("H_c = 4"), std::string::npos) << what;
    EXPECT_NE(what.find("at most 50 ms"), std::string::npos) << what;
  }
  EXPECT_EQ(oracle.calls, 0);
  // Jitter counts with its planning bound.
  o.inference_delay_s = 0.03;
  o.inference_jitter = ParseLatencySpec("uniform_s=0.04", "inference");
  EXPECT_THROW(RunPolicyEpisode(&ep, &oracle, 4, o), Error);
  o.inference_jitter = {};
  // Within H_c intervals it runs and no guided chunk arrives stale; so does
  // a method without guidance at any delay, and a policy whose H_c covers it.
  o.inference_delay_s = 0.05;
  EXPECT_EQ(RunPolicyEpisode(&ep, &oracle, 4, o).stale_guided_inferences, 0);
  o.inference_delay_s = 0.1;
  o.method = client::MethodByName("sail_no_c", 0.25);
  EXPECT_NO_THROW(RunPolicyEpisode(&ep, &oracle, 4, o));
  o.method = client::MethodByName("sail", 0.25);
  policy::PolicyConfig long_condition = config;
  long_condition.cond_horizon = 8;
  DemoOracle covered(demo, oracle.layout(), long_condition);
  EXPECT_EQ(RunPolicyEpisode(&ep, &covered, 4, o).stale_guided_inferences, 0);
}

// With --measured-delay in lockstep each chunk arrives after the wall time
// the inference took: the schedule must plan for it (the next request,
// delta_lb), not for the modelled delay alone.
TEST(SailRollout, AMeasuredDelayInLockstepMovesTheNextRequestEarlier) {
  worlds::WorldSpec spec = World("lift");
  spec.t_max_s = 1.0;  // 20 or so inferences of 0.1 s
  LocalEpisode ep(spec, controller::TeleopGains());
  LocalEpisode full(World("lift"), controller::TeleopGains());
  const dataset::Demo demo = CollectDemo(&full, "lift", 4, {});
  policy::PolicyConfig config;
  config.obs_keys = {"robot0_eef_pos", "object"};
  config.action_source = policy::ActionSource::kReached;
  DemoOracle oracle(demo, WorldLayout(ep.world(), config, "lift"), config);
  oracle.sleep_s = 0.1;
  PolicyRolloutOptions o;
  o.method = client::MethodByName("sail_no_as", 0.25);  // 12.5 ms intervals throughout
  o.measured_delay = true;
  o.record = true;
  const PolicyRolloutResult r = RunPolicyEpisode(&ep, &oracle, 4, o);
  ASSERT_GE(r.chunks.size(), 4u);
  // Planned for 0 ms, the next request would come after 8 intervals (100
  // ms); planned for the >= 100 ms measured, 12 intervals minus that delay
  // before the chunk's last H_c actions: 50 ms or less.
  for (size_t k = 1; k < r.chunks.size(); ++k) {
    EXPECT_GE(r.chunks[k].t_arrive_s - r.chunks[k].t_obs_s, 0.1 - 1e-9);
    EXPECT_LT(r.chunks[k].t_obs_s - r.chunks[k - 1].t_obs_s, 0.075) << "request " << k;
  }
  // 100 ms is 8 intervals: these guided chunks arrive stale (counted).
  EXPECT_GT(r.stale_guided_inferences, 0);
}

TEST(SailRollout, JitteredDelaysAreDrawnFromTheSeedAndKeepChunksInOrder) {
  LocalEpisode ep(World("lift"), controller::TeleopGains());
  const dataset::Demo demo = CollectDemo(&ep, "lift", 4, {});
  policy::PolicyConfig config;
  config.obs_keys = {"robot0_eef_pos", "object"};
  config.action_source = policy::ActionSource::kReached;
  PolicyRolloutOptions o;
  o.method = client::MethodByName("sail", 0.5);
  // At most 100 ms in all: 4 intervals of 25 ms, as many as guidance covers.
  o.inference_delay_s = 0.02;
  o.inference_jitter = ParseLatencySpec("uniform_s=0.08", "inference");
  o.record = true;
  DemoOracle a(demo, WorldLayout(ep.world(), config, "lift"), config);
  const PolicyRolloutResult r = RunPolicyEpisode(&ep, &a, 4, o);
  EXPECT_TRUE(r.success);
  EXPECT_EQ(r.schedule.exhaustions, 0) << "the schedule plans for 20 ms + the 80 ms jitter";
  ASSERT_GE(r.chunks.size(), 5u);
  double lo = 1, hi = 0;
  for (size_t i = 0; i < r.chunks.size(); ++i) {
    const double d = r.chunks[i].t_arrive_s - r.chunks[i].t_obs_s;
    lo = std::min(lo, d);
    hi = std::max(hi, d);
    EXPECT_GE(d, 0.02 - 1e-9);
    if (i > 0) {
      EXPECT_GE(r.chunks[i].t_arrive_s, r.chunks[i - 1].t_arrive_s);
    }
  }
  EXPECT_GT(hi - lo, 0.03) << "the delays should vary";
  // The same seed and trial: the same draws; another trial: others.
  DemoOracle b(demo, a.layout(), config);
  const PolicyRolloutResult r2 = RunPolicyEpisode(&ep, &b, 4, o);
  ASSERT_EQ(r2.chunks.size(), r.chunks.size());
  for (size_t i = 0; i < r.chunks.size(); ++i)
    EXPECT_EQ(r2.chunks[i].t_arrive_s, r.chunks[i].t_arrive_s);
  o.trial = 1;
  DemoOracle c(demo, a.layout(), config);
  const PolicyRolloutResult r3 = RunPolicyEpisode(&ep, &c, 4, o);
  EXPECT_NE(r3.chunks[1].t_arrive_s - r3.chunks[1].t_obs_s,
            r.chunks[1].t_arrive_s - r.chunks[1].t_obs_s);
  // Measured delays add the inference's wall time; drops are refused.
  o.inference_jitter = LatencySpec{};
  o.measured_delay = true;
  DemoOracle m(demo, a.layout(), config);
  const PolicyRolloutResult rm = RunPolicyEpisode(&ep, &m, 4, o);
  for (const ChunkRecord& ch : rm.chunks) EXPECT_GE(ch.t_arrive_s - ch.t_obs_s, 0.02);
  o.inference_jitter = ParseLatencySpec("drop=0.1", "inference");
  DemoOracle d(demo, a.layout(), config);
  EXPECT_THROW(RunPolicyEpisode(&ep, &d, 4, o), Error);
}

}  // namespace
}  // namespace sail::rollout
