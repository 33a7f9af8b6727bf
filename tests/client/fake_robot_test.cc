// The robot-side runtime on a robot that is neither the simulator nor DDS:
// a fake arm implementing client::RobotEpisode (what a bridge to a real
// robot implements; docs/dds.md, "On a real robot") runs the whole SAIL
// runtime (scheduler, guidance, speed modulation, the methods) with a
// scripted pick-and-lift policy, and the control loop for a given reference.
// The test links sail_runtime only.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "sail/client/control_loop.h"
#include "sail/client/policy_runtime.h"
#include "sail/client/robot_episode.h"
#include "sail/client/trajectories.h"
#include "sail/common/check.h"
#include "sail/policy/action_encoding.h"
#include "sail/policy/observation_keys.h"

namespace sail::client {
namespace {

// A kinematic arm over a table with one cube: the tool follows its target
// with a first-order lag, the gripper moves at its commanded speed, and a
// gripper closed on the cube carries it. Lifting the cube 10 cm succeeds.
class FakeArm final : public RobotEpisode {
 public:
  static constexpr double kControlDt_s = 0.002, kLag_s = 0.03, kTimeLimit_s = 20.0;
  static constexpr double kOpen_m = 0.08, kCube_m = 0.04;

  void Reset(uint64_t seed) override {
    t_s_ = 0.0;
    tool_ = Eigen::Isometry3d::Identity();
    tool_.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
    tool_.translation() = Eigen::Vector3d(0.3, 0.0, 0.4);
    width_m_ = kOpen_m;
    // The seed places the cube, as a world's randomisation would.
    cube_ = Eigen::Isometry3d::Identity();
    cube_.translation() = Eigen::Vector3d(0.5 + 0.01 * static_cast<double>(seed % 5),
                                          -0.1 + 0.02 * static_cast<double>(seed % 7), 0.02);
    grasped_ = success_ = false;
    max_error_m_.assign(1, 0.0);
    ++resets;
  }
  void set_gains(const controller::OscGains&) override { ++gain_changes; }
  void Step(const std::vector<ControlTarget>& targets) override {
    SAIL_THROW_UNLESS(targets.size() == 1, "the fake arm takes one target");
    const ControlTarget& t = targets[0];
    target_log.emplace_back(t_s_, t.pose.translation());
    max_error_m_[0] =
        std::max(max_error_m_[0], (t.pose.translation() - tool_.translation()).norm());
    const double a = kControlDt_s / (kLag_s + kControlDt_s);
    const Eigen::Vector3d before = tool_.translation();
    tool_.translation() += a * (t.pose.translation() - tool_.translation());
    tool_.linear() = t.pose.linear();
    const double step_m = t.gripper.speed_m_s * kControlDt_s;
    width_m_ += std::clamp(t.gripper.width_m - width_m_, -step_m, step_m);
    const Eigen::Vector3d to_cube = cube_.translation() - tool_.translation();
    if (!grasped_ && width_m_ <= kCube_m && to_cube.head<2>().norm() < 0.015 &&
        std::abs(to_cube.z()) < 0.02)
      grasped_ = true;
    if (grasped_ && width_m_ > kCube_m + 0.005) grasped_ = false;
    if (grasped_) cube_.translation() += tool_.translation() - before;
    t_s_ += kControlDt_s;
    if (cube_.translation().z() > 0.12) success_ = true;
  }
  worlds::DemoObservation Observe() const override {
    worlds::DemoObservation o;
    o.t_s = t_s_;
    o.arms.push_back({tool_, width_m_});
    o.object_names = {"cube"};
    o.object_poses = {cube_};
    return o;
  }
  ObservationValues ObserveValues(const ObservationValues* previous) const override {
    ArmReading arm;
    arm.ee_pose = tool_;
    arm.gripper_width_m = width_m_;
    arm.q_rad = arm.qd_rad_s = Eigen::VectorXd::Zero(7);
    worlds::DemoObservation scene;
    scene.object_poses = {cube_};
    return MakeObservationValues({arm}, scene, previous);
  }
  std::string world_name() const override { return "fake_lift"; }
  int num_arms() const override { return 1; }
  double control_dt_s() const override { return kControlDt_s; }
  double time_s() const override { return t_s_; }
  double gripper_open_m(int) const override { return kOpen_m; }
  bool done() const override { return success_ || t_s_ >= kTimeLimit_s; }
  bool success() const override { return success_; }
  const std::vector<double>& max_tracking_error_m() const override { return max_error_m_; }

  int resets = 0, gain_changes = 0;
  std::vector<std::pair<double, Eigen::Vector3d>> target_log;  // (t, target position) per step

 private:
  double t_s_ = 0.0, width_m_ = kOpen_m;
  Eigen::Isometry3d tool_ = Eigen::Isometry3d::Identity(), cube_ = Eigen::Isometry3d::Identity();
  bool grasped_ = false, success_ = false;
  std::vector<double> max_error_m_{0.0};
};

// Pick and lift from the newest observation, like a demonstrator at 20 Hz:
// 1 cm per action to above the cube and down to it, close, then 1 cm per
// action up. The actions around the grasp are critical.
class PickAndLift final : public policy::Policy {
 public:
  explicit PickAndLift(const RobotEpisode& ep) {
    config_.obs_keys = {"robot0_eef_pos", "robot0_gripper_width", policy::kObjectKey};
    config_.action_source = policy::ActionSource::kReached;
    layout_ = EpisodeLayout(ep, config_, "fake_lift");
  }
  policy::PolicyOutput Predict(const policy::PolicyInput& in, const Eigen::MatrixXd*, double,
                               uint64_t) override {
    ++calls;
    const Eigen::VectorXd o = in.obs.row(in.obs.rows() - 1).transpose();
    Eigen::Vector3d p = o.head<3>();
    const double width_m = o[3];
    const Eigen::Vector3d cube = o.segment<3>(4);
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
    policy::PolicyOutput out;
    out.actions.resize(config_.pred_horizon, policy::kActionDimsPerArm);
    out.critical = Eigen::VectorXd::Zero(config_.pred_horizon);
    const bool holding = width_m < FakeArm::kCube_m + 0.002;
    for (int k = 0; k < config_.pred_horizon; ++k) {
      double grip_m = FakeArm::kOpen_m;
      if (holding) {
        p.z() += 0.01;  // lift
        grip_m = 0.0;
      } else if ((p - cube).norm() < 0.006) {
        grip_m = 0.0;  // close where we are
        out.critical[k] = 1.0;
      } else {
        const Eigen::Vector3d above = cube + Eigen::Vector3d(0, 0, 0.05);
        const Eigen::Vector3d goal = (p - cube).head<2>().norm() > 0.005 ? above : cube;
        const Eigen::Vector3d d = goal - p;
        p += d.norm() > 0.01 ? (0.01 * d.normalized()).eval() : d;
        out.critical[k] = (p - cube).norm() < 0.03 ? 1.0 : 0.0;
      }
      pose.translation() = p;
      Eigen::Matrix<double, 1, policy::kActionDimsPerArm> row;
      policy::PackAction(pose, grip_m, row.data());
      out.actions.row(k) = row;
    }
    return out;
  }
  const policy::PolicyLayout& layout() const override { return layout_; }
  const policy::PolicyConfig& config() const override { return config_; }
  int calls = 0;

 private:
  policy::PolicyConfig config_;
  policy::PolicyLayout layout_;
};

PolicyRolloutResult RunOnFakeArm(const std::string& method, uint64_t seed, double delay_s,
                                 FakeArm* arm = nullptr) {
  FakeArm own;
  FakeArm& ep = arm ? *arm : own;
  ep.Reset(seed);
  PickAndLift policy(ep);
  PolicyRolloutOptions o;
  o.method = MethodByName(method);
  o.inference_delay_s = delay_s;
  o.check_action_source = false;  // one scripted policy for every method
  return RunPolicyEpisode(&ep, &policy, seed, o);
}

TEST(FakeRobot, TheSailRuntimeLiftsTheCubeOnARobotThatIsNeitherSimulatorNorDds) {
  FakeArm arm;
  const PolicyRolloutResult r = RunOnFakeArm("sail", 3, 0.1, &arm);
  EXPECT_TRUE(r.success) << "ended at " << r.time_s << " s";
  EXPECT_GT(r.inferences, 5);
  EXPECT_EQ(arm.resets, 2) << "the runtime resets the episode with the seed";
  EXPECT_EQ(arm.gain_changes, 1) << "and sets the method's gains";
  EXPECT_EQ(r.schedule.exhaustions, 0);
}

TEST(FakeRobot, EveryMethodLiftsAndSailIsFasterThanDiffusionPolicyAtDemoSpeed) {
  for (uint64_t seed : {1u, 2u, 5u}) {
    const PolicyRolloutResult dp = RunOnFakeArm("dp", seed, 0.1);
    const PolicyRolloutResult dp_fast = RunOnFakeArm("dp_fast", seed, 0.1);
    const PolicyRolloutResult sail = RunOnFakeArm("sail", seed, 0.1);
    ASSERT_TRUE(dp.success && dp_fast.success && sail.success) << "seed " << seed;
    EXPECT_LT(sail.time_s, 0.8 * dp.time_s) << "seed " << seed;
    EXPECT_GT(sail.guided_inferences, 0);
  }
}

// The other loop of the runtime on the same interface: the control loop for
// a given reference (what `sail client` runs over DDS) drives the fake arm
// along a 10 cm step, from the arm's own start pose.
TEST(FakeRobot, TheControlLoopTracksAStepOnTheSameInterface) {
  FakeArm arm;
  arm.Reset(0);
  const Eigen::Isometry3d start = arm.Observe().arms.front().tcp_pose;
  TrajectoryTarget step(StepTrajectory(start, Eigen::Vector3d(0, 0, 0.1), 2.0), {}, 1.0, true);
  robots::JointLimits limits;
  limits.lower_rad = Eigen::VectorXd::Constant(7, -1.0);  // the fake arm reports q = 0
  limits.upper_rad = Eigen::VectorXd::Constant(7, 1.0);
  ControlLoopOptions options;
  options.joint_limits = {limits};
  ControlLoop loop(&arm, {&step}, options);
  const TrackingStats stats = loop.Run(1.0);
  ASSERT_EQ(loop.log().size(), 500u) << "one sample per 2 ms control period for 1 s";
  EXPECT_EQ(stats.samples, 500);
  EXPECT_DOUBLE_EQ(loop.log().front().t_s, 0.0);
  EXPECT_NEAR(loop.log().back().t_s, 0.998, 1e-9);
  // The step moves the target up 10 cm at once; the arm's 30 ms lag follows.
  EXPECT_NEAR(stats.max_pos_m, 0.1, 1e-3);
  EXPECT_NEAR(loop.log().back().reached_m.z() - start.translation().z(), 0.1, 1e-3);
  EXPECT_EQ(stats.joint_limit_hits, 0);
  EXPECT_NEAR(arm.time_s(), 1.0, 1e-9);
  // Near-contacts come from the joint positions the episode reports.
  options.joint_limits[0].upper_rad[3] = 0.001;
  arm.Reset(0);
  ControlLoop near_limit(&arm, {&step}, options);
  EXPECT_EQ(near_limit.Run(0.1).joint_limit_hits, 50);
  // One provider per arm, and joint limits for each or none.
  EXPECT_THROW(ControlLoop(&arm, {}), Error);
  options.joint_limits.push_back(limits);
  EXPECT_THROW(ControlLoop(&arm, {&step}, options), Error);
}

// A policy that knows the clock: every chunk puts the tool on one line in
// time, x(t) = 0.3 m + 0.05 m/s * t, at the times its rows are scheduled
// for at speed c (row j of a chunk observed at t_obs: t_obs + j c delta*,
// one interval later for reached poses), and adds a y offset that
// alternates between +1 cm and -1 cm from one call to the next.
class TimedLine final : public policy::Policy {
 public:
  TimedLine(const FakeArm& arm, double c, policy::Backbone backbone, policy::ActionSource source)
      : arm_(arm), c_(c) {
    config_.obs_keys = {"robot0_eef_pos"};
    config_.backbone = backbone;
    config_.action_source = source;
    config_.cond_horizon = 0;
    layout_ = EpisodeLayout(arm, config_, "fake_lift");
  }
  static double X(double t_s) { return 0.3 + 0.05 * t_s; }
  policy::PolicyOutput Predict(const policy::PolicyInput&, const Eigen::MatrixXd*, double,
                               uint64_t) override {
    const double y_m = calls++ % 2 == 0 ? 0.01 : -0.01;
    const double first = config_.action_source == policy::ActionSource::kReached ? 1.0 : 0.0;
    policy::PolicyOutput out;
    out.actions.resize(config_.pred_horizon, policy::kActionDimsPerArm);
    out.critical = Eigen::VectorXd::Zero(config_.pred_horizon);
    for (int j = 0; j < config_.pred_horizon; ++j) {
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
      const double t_s = arm_.time_s() + (j + first) * c_ * 0.05;
      pose.translation() = Eigen::Vector3d(X(t_s), y_m, 0.4);
      Eigen::Matrix<double, 1, policy::kActionDimsPerArm> row;
      policy::PackAction(pose, FakeArm::kOpen_m, row.data());
      out.actions.row(j) = row;
    }
    return out;
  }
  const policy::PolicyLayout& layout() const override { return layout_; }
  const policy::PolicyConfig& config() const override { return config_; }
  int calls = 0;

 private:
  const FakeArm& arm_;
  double c_;
  policy::PolicyConfig config_;
  policy::PolicyLayout layout_;
};

// ACT's temporal ensembling in the runtime, at a speed factor c: the
// chunks agree on the line by their scheduled times (matched by index
// instead, two chunks one step apart would disagree by 1 mm), so the
// targets lie on it; the alternating offsets average out, which they do
// not when each chunk replaces the last.
TEST(FakeRobot, TemporalEnsemblingAveragesChunksByTheirScheduledTimesAtSpeedC) {
  constexpr double kC = 0.4;  // 20 ms intervals: 10 control periods, no holds
  for (const char* name : {"act_fast", "sail_act"}) {
    const MethodSpec method = MethodByName(name, kC);
    const auto run = [&](double ensemble_m, double* max_x_error_m, double* max_y_m) {
      FakeArm arm;
      arm.Reset(0);
      TimedLine policy(arm, kC, method.backbone, method.action_source);
      PolicyRolloutOptions o;
      o.method = method;
      o.method.ensemble_m = ensemble_m;
      o.method.speed.max_tool_speed_m_s = o.method.speed.max_tool_angular_speed_rad_s = 0.0;
      RunPolicyEpisode(&arm, &policy, 0, o);  // to the time limit: the line lifts nothing
      EXPECT_GT(policy.calls, 900) << name << ": a chunk every 20 ms step for 20 s";
      *max_x_error_m = *max_y_m = 0.0;
      for (const auto& [t_s, p] : arm.target_log) {
        if (t_s < 0.4) continue;  // after the first chunks (the start pose is off the line)
        *max_x_error_m = std::max(*max_x_error_m, std::abs(p.x() - TimedLine::X(t_s)));
        *max_y_m = std::max(*max_y_m, std::abs(p.y()));
      }
    };
    double x_error_m = 0, y_m = 0;
    run(method.ensemble_m, &x_error_m, &y_m);
    EXPECT_EQ(method.ensemble_m, 0.01) << name;
    EXPECT_LT(x_error_m, 1e-6) << name << ": the targets follow the line in time";
    EXPECT_LT(y_m, 0.002) << name << ": the +-1 cm offsets average out";
    run(-1.0, &x_error_m, &y_m);
    EXPECT_GT(y_m, 0.008) << name << " without ensembling: each chunk's offset is executed";
  }
}

TEST(FakeRobot, ARolloutIsAPureFunctionOfSeedMethodAndDelay) {
  const PolicyRolloutResult a = RunOnFakeArm("sail", 4, 0.05), b = RunOnFakeArm("sail", 4, 0.05);
  EXPECT_EQ(a.time_s, b.time_s);
  EXPECT_EQ(a.inferences, b.inferences);
  EXPECT_EQ(a.guided_inferences, b.guided_inferences);
  EXPECT_NE(RunOnFakeArm("sail", 4, 0.1).time_s, a.time_s);
}

}  // namespace
}  // namespace sail::client
