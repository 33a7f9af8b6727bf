// The operational-space controller in closed loop against the server over
// DDS: a step response, circle tracking with and without high gains and
// feed-forward, and a soak of random targets that must never reach a joint
// limit.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <random>

#include "sail/client/control_loop.h"
#include "sail/client/dds_episode.h"
#include "sail/client/trajectories.h"
#include "server_fixture.h"

namespace sail {
namespace {

class ControlTest : public testing::ServerProcessTest {
 protected:
  void SetUp() override {
    StartServer();
    Connect(controller::HighGains());
  }

  // A client episode of the served world with `gains`, reset from seed 1.
  void Connect(const controller::OscGains& gains) {
    client::DdsEpisodeConfig config;
    config.object_wait_s = 0.0;  // the references ignore the objects
    episode_ = std::make_unique<client::DdsEpisode>(
        *participant_, worlds::LoadWorldSpec("franka_table"), gains, config);
    episode_->Reset(1);
    start_ = episode_->Observe().arms.front().tcp_pose;
  }

  client::TrackingStats Run(client::TargetProvider* targets, double duration_s,
                            std::vector<client::ControlLoop::Sample>* log = nullptr,
                            bool measure_periods = false) {
    client::ControlLoopOptions options;
    options.joint_limits = {episode_->model(0).limits()};
    options.measure_periods = measure_periods;
    client::ControlLoop loop(episode_.get(), {targets}, options);
    const client::TrackingStats stats = loop.Run(duration_s);
    if (log) *log = loop.log();
    return stats;
  }

  std::unique_ptr<client::DdsEpisode> episode_;
  Eigen::Isometry3d start_ = Eigen::Isometry3d::Identity();
};

TEST_F(ControlTest, CriticallyDampedStepSettlesWithoutOvershoot) {
  client::TrajectoryTarget step(client::StepTrajectory(start_, Eigen::Vector3d(0.1, 0, 0), 2.0), {},
                                1.0, true);
  std::vector<client::ControlLoop::Sample> log;
  const client::TrackingStats stats = Run(&step, 1.5, &log);
  ASSERT_GT(log.size(), 500u);
  const double x0 = log.front().reached_m.x(), goal = x0 + 0.1;
  double overshoot = 0, settled_at = -1;
  for (const auto& s : log) {
    overshoot = std::max(overshoot, s.reached_m.x() - goal);
    const bool inside = (s.target_m - s.reached_m).norm() < 0.002;
    if (inside && settled_at < 0) settled_at = s.t_s;
    if (!inside) settled_at = -1;
  }
  std::cerr << "step 10 cm: overshoot " << overshoot * 1e3 << " mm, settled (2 mm) at "
            << settled_at << " s, orientation max " << stats.max_rot_rad * 180 / M_PI << " deg\n";
  EXPECT_LT(overshoot, 0.005) << "overshoot beyond 5% of the step";
  EXPECT_GE(settled_at, 0.0) << "never settled within 2 mm";
  // Kp 300, critically damped: omega = 17.3 rad/s, 2% settling ~ 5.8 / omega = 0.34 s.
  EXPECT_LT(settled_at, 0.6);
  EXPECT_LT(stats.max_rot_rad, 0.02);
}

// What a client of world `spec` is told when it resets against the
// fixture's server; "" when it is served.
std::string ResetError(const protocol::Participant& participant, const worlds::WorldSpec& spec) {
  client::DdsEpisodeConfig config;
  config.object_wait_s = 0.0;
  client::DdsEpisode other(participant, spec, controller::HighGains(), config);
  try {
    other.Reset(1);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST_F(ControlTest, AClientWhoseWorldFileDiffersFromTheServersIsToldWhatDiffers) {
  worlds::WorldSpec moon = worlds::LoadWorldSpec("franka_table");
  moon.physics.gravity_m_s2 = {0.0, 0.0, -1.62};
  moon.file = "moon_table.yaml";
  const std::string what = ResetError(*participant_, moon);
  ASSERT_NE(what, "") << "a client with another gravity was served";
  EXPECT_NE(what.find("gravity_m_s2"), std::string::npos) << what;
  EXPECT_NE(what.find("moon_table.yaml"), std::string::npos) << what;
  EXPECT_NE(what.find("-1.62"), std::string::npos) << what;
}

// The server rejects a command beyond its limits and the client keeps to
// its own: a client whose robot file gives the gripper another force limit
// is told so before it commands anything.
TEST_F(ControlTest, AClientWhoseGripperLimitsDifferFromTheServersIsToldWhich) {
  const std::string data = SAIL_TEST_DATA_DIR;
  const std::string yaml = log_ + ".robot.yaml";
  {
    std::ofstream f(yaml);
    f << "name: franka_panda\nurdf: " << data << "/robots/franka_panda/franka_panda.urdf\n"
      << "base_link: panda_link0\nee_link: panda_hand_tcp\ngripper:\n"
      << "  joints: [panda_finger_joint1, panda_finger_joint2]\n"
      << "  max_width_m: 0.08\n  max_force_n: 50.0\n"
      << "home_q_rad: [0.0, -0.785398163, 0.0, -2.356194490, 0.0, 1.570796327, 0.785398163]\n";
  }
  worlds::WorldSpec weak = worlds::LoadWorldSpec("franka_table");
  weak.robots[0].robot = yaml;
  const std::string what = ResetError(*participant_, weak);
  std::remove(yaml.c_str());
  ASSERT_NE(what, "") << "a client with another gripper force limit was served";
  EXPECT_NE(what.find("the gripper's max force of robot 'panda' is 70 there, 50 here"),
            std::string::npos)
      << what;
}

TEST_F(ControlTest, HighGainsWithFeedForwardTrackACircleBetterThanTheTeleopController) {
  const auto circle = client::CircleTrajectory(start_, 0.1, 0.5, 1.0);
  client::TrajectoryTarget with_ff(circle, {}, 1.0, true);
  const client::TrackingStats a = Run(&with_ff, with_ff.duration_s());
  Connect(controller::TeleopGains());
  client::TrajectoryTarget without_ff(circle, {}, 1.0, false);
  const client::TrackingStats b = Run(&without_ff, without_ff.duration_s());
  std::cerr << "circle r=10 cm at 0.5 m/s: high gains + feed-forward RMS " << a.rms_pos_m() * 1e3
            << " mm, teleop gains without feed-forward RMS " << b.rms_pos_m() * 1e3 << " mm\n";
  EXPECT_LT(a.rms_pos_m(), 0.5 * b.rms_pos_m());
  EXPECT_LT(a.rms_pos_m(), 0.01);
}

TEST_F(ControlTest, RealTimeLoopKeepsItsPeriodAgainstARealTimeServer) {
  StartServer({"--clock", "realtime"});  // replaces the lockstep server of SetUp
  Connect(controller::HighGains());
  client::FixedTarget hold({start_, controller::Vector6d::Zero(), {}});
  const client::TrackingStats stats = Run(&hold, 1.0, nullptr, /*measure_periods=*/true);
  ASSERT_GT(stats.periods_s.size(), 400u);
  std::vector<double> p = stats.periods_s;
  std::sort(p.begin(), p.end());
  std::cerr << "real-time loop against the 500 Hz server: median period " << p[p.size() / 2] * 1e3
            << " ms, p99 " << p[p.size() * 99 / 100] * 1e3 << " ms; tracking RMS "
            << stats.rms_pos_m() * 1e3 << " mm\n";
  EXPECT_NEAR(p[p.size() / 2], 0.002, 0.0003);
  EXPECT_LT(stats.max_pos_m, 0.005) << "the held pose drifted";
}

// Jumps between random reachable targets; never touches a joint limit.
class RandomTargets : public client::TargetProvider {
 public:
  RandomTargets(const Eigen::Isometry3d& centre, double hold_s)
      : centre_(centre), hold_s_(hold_s) {}
  client::ControlTarget At(double t_s) override {
    const int k = static_cast<int>(t_s / hold_s_);
    while (static_cast<int>(targets_.size()) <= k) {
      std::uniform_real_distribution<double> d(-1.0, 1.0);
      client::ControlTarget t;
      t.pose = centre_;
      t.pose.translation() += Eigen::Vector3d(0.15 * d(rng_), 0.25 * d(rng_), 0.15 * d(rng_));
      t.pose.linear() = (Eigen::AngleAxisd(0.6 * d(rng_), Eigen::Vector3d::UnitZ()) *
                         Eigen::AngleAxisd(0.3 * d(rng_), Eigen::Vector3d::UnitY()) *
                         Eigen::AngleAxisd(0.3 * d(rng_), Eigen::Vector3d::UnitX()))
                            .toRotationMatrix() *
                        centre_.linear();
      targets_.push_back(t);
    }
    return targets_[static_cast<size_t>(k)];
  }
  size_t count() const { return targets_.size(); }

 private:
  Eigen::Isometry3d centre_;
  double hold_s_;
  std::mt19937 rng_{17};
  std::vector<client::ControlTarget> targets_;
};

TEST_F(ControlTest, TwoHundredRandomTargetsNeverReachAJointLimit) {
  // 0.14 s per target: the arm is always on the move, and 200 targets fit in
  // the world's 30 s episode.
  RandomTargets targets(start_, 0.14);
  // A robot the server held would end the run with an error.
  const client::TrackingStats stats = Run(&targets, 200 * 0.14);
  EXPECT_GE(targets.count(), 200u);
  EXPECT_EQ(stats.joint_limit_hits, 0);
}

}  // namespace
}  // namespace sail
