// The server as a real process, clients over DDS: gravity compensation holds
// the Franka, zero torques let it fall as the model predicts, lockstep runs
// are reproducible, and the watchdog and input checks behave as specified.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "sail/client/dds_robot.h"
#include "sail/protocol/topics.h"
#include "sail/robots/robot_model.h"
#include "server_fixture.h"

namespace sail {
namespace {

using protocol::EpisodeState;
using protocol::JointCommandMsg;
using protocol::RobotStateMsg;
using testing::ChildProcess;

const std::string kHelper = SAIL_GRAVITY_CLIENT;

Eigen::VectorXd Q(const RobotStateMsg& s) {
  return Eigen::Map<const Eigen::VectorXd>(s.q_rad.data(),
                                           static_cast<Eigen::Index>(s.q_rad.size()));
}

// The latched descriptions of franka_table a new reader gets (up to 10 s).
std::vector<protocol::WorldDescriptionMsg> Descriptions(const protocol::Participant& participant) {
  protocol::Subscriber<protocol::WorldDescriptionMsg> sub(
      participant, protocol::topics::WorldDescription("franka_table"), protocol::Qos::kLatched);
  std::vector<protocol::WorldDescriptionMsg> got;
  for (int i = 0; i < 100 && got.empty(); ++i) {
    sub.Wait(0.1);
    sub.Take(&got);
  }
  return got;
}

class ServerTest : public testing::ServerProcessTest {
 protected:
  // Answers every state with torques from `policy` until sim time `until_s`,
  // starting with `first` when given (a state already read but not
  // answered); returns the first state at or after until_s, unanswered.
  template <typename Policy>
  RobotStateMsg Drive(client::DdsRobot* robot, double until_s, Policy policy,
                      const RobotStateMsg* first = nullptr) {
    RobotStateMsg s;
    bool have = first != nullptr;
    if (have) s = *first;
    while (true) {
      if (!have && !robot->read(&s, 2.0)) {
        robot->RepeatLast();  // our command or its state was lost: answer again
        if (!server_->running()) break;
        continue;
      }
      have = false;
      if (s.stamp_s >= until_s - 1e-9) break;
      JointCommandMsg c;
      c.tick = s.tick;
      c.stamp_s = s.stamp_s;
      const Eigen::VectorXd tau = policy(s);
      c.tau_nm.assign(tau.data(), tau.data() + tau.size());
      c.gripper_width_m = 0.08;
      robot->write(c);
    }
    return s;
  }

  robots::RobotModel panda_ = robots::RobotModel::FromDescription(robots::LoadRobotDescription(
      std::string(SAIL_TEST_DATA_DIR) + "/robots/franka_panda/robot.yaml"));
};

TEST_F(ServerTest, GravityCompensationHoldsTheFrankaWithin1mmFor5s) {
  StartServer();
  client::EpisodeClient episode(*participant_, "franka_table");
  client::DdsRobot robot(*participant_, "franka_table", "panda");
  EXPECT_EQ(episode.Reset(1).state, EpisodeState::kIdle);
  ASSERT_TRUE(robot.Connect(10.0));
  EXPECT_EQ(episode.Start().state, EpisodeState::kRunning);
  RobotStateMsg first;
  ASSERT_TRUE(robot.read(&first, 5.0));
  const Eigen::Vector3d p0(first.ee_position_m[0], first.ee_position_m[1], first.ee_position_m[2]);
  double max_dev = 0;
  const auto wall = std::chrono::steady_clock::now();
  const RobotStateMsg last = Drive(
      &robot, 5.0,
      [&](const RobotStateMsg& s) {
        const Eigen::Vector3d p(s.ee_position_m[0], s.ee_position_m[1], s.ee_position_m[2]);
        max_dev = std::max(max_dev, (p - p0).norm());
        return panda_.GravityTorques(Q(s));
      },
      &first);
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall).count();
  EXPECT_GE(last.stamp_s, 5.0 - 1e-9);
  EXPECT_LT(max_dev, 1e-3) << "end effector moved " << max_dev * 1e3 << " mm";
  EXPECT_FALSE(last.safe_stop);
  std::cerr << "lockstep over DDS: 5 s of sim in " << wall_s << " s wall (" << 5.0 / wall_s
            << "x real time)\n";
}

TEST_F(ServerTest, ZeroTorquesLetTheFrankaFallAsTheModelPredicts) {
  StartServer();
  client::EpisodeClient episode(*participant_, "franka_table");
  client::DdsRobot robot(*participant_, "franka_table", "panda");
  episode.Reset(2);
  ASSERT_TRUE(robot.Connect(10.0));
  episode.Start();
  RobotStateMsg s0;
  ASSERT_TRUE(robot.read(&s0, 5.0));
  const Eigen::VectorXd q0 = Q(s0);
  // From rest with tau = 0: qdd = -M^-1 g, so q(t) - q0 ~ qdd t^2 / 2.
  const Eigen::VectorXd qdd = -panda_.MassMatrix(q0).ldlt().solve(panda_.GravityTorques(q0));
  const double t = 0.02;
  const RobotStateMsg s = Drive(
      &robot, s0.stamp_s + t, [](const RobotStateMsg&) { return Eigen::VectorXd::Zero(7); }, &s0);
  const Eigen::VectorXd predicted = 0.5 * qdd * t * t;
  const Eigen::VectorXd moved = Q(s) - q0;
  EXPECT_GT(moved.norm(), 1e-4) << "the arm did not fall";
  EXPECT_LT((moved - predicted).norm(), 0.1 * predicted.norm())
      << "moved " << moved.transpose() << "\npredicted " << predicted.transpose();
}

TEST_F(ServerTest, LockstepEpisodesRepeatBitForBitAndSeedsChangeObjects) {
  StartServer();
  client::EpisodeClient episode(*participant_, "franka_table");
  client::DdsRobot robot(*participant_, "franka_table", "panda");
  protocol::Subscriber<protocol::ObjectStatesMsg> objects(
      *participant_, "rt/franka_table/object_states", protocol::Qos::kSensor);
  auto run = [&](uint64_t seed) {
    episode.Reset(seed);
    EXPECT_TRUE(robot.Connect(10.0));
    episode.Start();
    const RobotStateMsg s = Drive(&robot, 0.5, [&](const RobotStateMsg& st) {
      Eigen::VectorXd tau = panda_.GravityTorques(Q(st));
      tau[0] += 3.0 * std::sin(20.0 * st.stamp_s);
      return tau;
    });
    std::vector<protocol::ObjectStatesMsg> got;
    objects.Wait(1.0);
    objects.Take(&got);
    EXPECT_FALSE(got.empty());
    episode.Stop();
    return std::make_pair(s, got.empty() ? protocol::ObjectStatesMsg{} : got.back());
  };
  const auto a = run(11), b = run(11), c = run(12);
  EXPECT_EQ(a.first.tick, b.first.tick);
  EXPECT_EQ(a.first.q_rad, b.first.q_rad);  // bit-identical
  EXPECT_EQ(a.first.qd_rad_s, b.first.qd_rad_s);
  ASSERT_FALSE(a.second.objects.empty());
  ASSERT_FALSE(c.second.objects.empty());
  EXPECT_NE(a.second.objects[0].position_m, c.second.objects[0].position_m);
}

TEST_F(ServerTest, LockstepEpisodesRepeatAcrossServerRestarts) {
  auto run = [&](uint64_t seed) {
    StartServer();
    client::EpisodeClient episode(*participant_, "franka_table");
    client::DdsRobot robot(*participant_, "franka_table", "panda");
    episode.Reset(seed);
    EXPECT_TRUE(robot.Connect(10.0));
    episode.Start();
    const RobotStateMsg s = Drive(&robot, 0.3, [&](const RobotStateMsg& st) {
      Eigen::VectorXd tau = panda_.GravityTorques(Q(st));
      tau[1] += 5.0 * std::cos(15.0 * st.stamp_s);
      return tau;
    });
    server_.reset();  // a fresh server process next time
    participant_.reset();
    return s;
  };
  const RobotStateMsg a = run(21), b = run(21);
  EXPECT_EQ(a.tick, b.tick);
  EXPECT_EQ(a.q_rad, b.q_rad);
  EXPECT_EQ(a.qd_rad_s, b.qd_rad_s);
  EXPECT_EQ(a.ee_position_m, b.ee_position_m);
}

TEST_F(ServerTest, AClientThatJoinsLateGetsTheWorldDescription) {
  StartServer();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // well after it was published
  const std::vector<protocol::WorldDescriptionMsg> got = Descriptions(*participant_);
  ASSERT_EQ(got.size(), 1u);
  const protocol::WorldDescriptionMsg& d = got.front();
  EXPECT_EQ(d.world, "franka_table");
  EXPECT_TRUE(d.lockstep);
  EXPECT_EQ(d.command_timeout_s, kCommandTimeout_s);  // the fixture's --command-timeout-s
  ASSERT_EQ(d.robots.size(), 1u);
  EXPECT_EQ(d.robots[0].robot, "panda");
  ASSERT_EQ(d.robots[0].joints.size(), 7u);
  EXPECT_EQ(d.robots[0].joints[0].name, "panda_joint1");
  // Enough to build the client's model from the sample alone.
  const robots::Urdf urdf = robots::ParseUrdf(d.robots[0].urdf, d.robots[0].urdf_path);
  const robots::RobotModel model(urdf, d.robots[0].base_link, d.robots[0].tool_link);
  EXPECT_EQ(model.dof(), 7);
  EXPECT_EQ(model.joint_names(), panda_.joint_names());
}

// What `ss` lists of `pid`'s sockets: "<local address> <local port>" per
// socket, for `ss_options` such as "-Hunap" (UDP) or "-Htlnp" (TCP listening).
std::vector<std::pair<std::string, int>> SocketsOf(pid_t pid, const std::string& ss_options) {
  std::vector<std::pair<std::string, int>> sockets;
  FILE* ss = ::popen(("ss " + ss_options + " 2>/dev/null").c_str(), "r");
  if (!ss) return sockets;
  char line[1024];
  const std::string owner = "pid=" + std::to_string(pid) + ",";
  while (std::fgets(line, sizeof line, ss)) {
    std::istringstream fields(line);
    std::string state, recv_q, send_q, local;
    fields >> state >> recv_q >> send_q >> local;
    if (std::string(line).find(owner) == std::string::npos) continue;
    const size_t colon = local.rfind(':');
    if (colon == std::string::npos) continue;
    sockets.emplace_back(local.substr(0, colon), std::atoi(local.c_str() + colon + 1));
  }
  ::pclose(ss);
  return sockets;
}

// On the default (loopback) configuration every UDP socket of the server is
// on a loopback address or bound to the loopback device (`ss` writes
// `0.0.0.0%lo:7410`; sail/protocol/loopback_sockets.h), and it listens on no
// TCP port. A socket on every address, as Cyclone 0.10 opens them, fails.
TEST_F(ServerTest, ItsSocketsAreOnLoopbackOnly) {
  StartServer();
  const pid_t pid = server_->pid();
  const auto udp = SocketsOf(pid, "-Hunap");
  ASSERT_FALSE(udp.empty()) << "ss lists no UDP socket of the server (pid " << pid << ")";
  for (const auto& [address, port] : udp) {
    SCOPED_TRACE(address + ":" + std::to_string(port));
    const bool loopback =
        address.rfind("127.", 0) == 0 || address == "[::1]" ||
        (address.size() > 3 && address.compare(address.size() - 3, 3, "%lo") == 0);
    EXPECT_TRUE(loopback) << "a server socket that other interfaces reach";
  }
  EXPECT_TRUE(SocketsOf(pid, "-Htlnp").empty()) << "the server listens on TCP";
}

// Without --command-timeout-s the watchdog takes its clock's default, and
// the description tells a client which it is.
TEST_F(ServerTest, WithoutTheOptionTheWatchdogTimeoutIsTheClocksDefault) {
  for (const bool realtime : {true, false}) {
    SCOPED_TRACE(realtime ? "realtime" : "lockstep");
    StartServer(
        realtime ? std::vector<std::string>{"--clock", "realtime"} : std::vector<std::string>{},
        -1.0);
    const std::vector<protocol::WorldDescriptionMsg> got = Descriptions(*participant_);
    ASSERT_EQ(got.size(), 1u);
    EXPECT_EQ(got.front().lockstep, !realtime);
    EXPECT_EQ(got.front().command_timeout_s, realtime ? 0.05 : 0.5);
  }
}

TEST_F(ServerTest, RealTimeClockPacesToTheWallAndTheWatchdogHoldsASilentRobot) {
  StartServer({"--clock", "realtime"}, 0.3);
  client::EpisodeClient episode(*participant_, "franka_table");
  client::DdsRobot robot(*participant_, "franka_table", "panda");
  episode.Reset(6);
  ASSERT_TRUE(robot.Connect(10.0));
  episode.Start();
  RobotStateMsg s, first;
  ASSERT_TRUE(robot.read(&first, 2.0));
  const auto wall0 = std::chrono::steady_clock::now();
  // Command as fast as states come, for one wall second.
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count() < 1.0) {
    if (!robot.read(&s, 0.1)) continue;
    JointCommandMsg c;
    c.tick = s.tick;
    const Eigen::VectorXd g = panda_.GravityTorques(Q(s));
    c.tau_nm.assign(g.data(), g.data() + g.size());
    c.gripper_width_m = 0.08;
    robot.write(c);
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const double sim_s = s.stamp_s - first.stamp_s;
  // Never faster than the wall clock; slower only by the ticks a loaded
  // machine starts late (it does not catch up: docs/dds.md), which on the
  // 2-core CI machine beside other tests costs up to about 20 %.
  EXPECT_LT(sim_s / wall_s, 1.1) << "sim " << sim_s << " s in " << wall_s << " s wall";
  EXPECT_GT(sim_s / wall_s, 0.6) << "sim " << sim_s << " s in " << wall_s << " s wall";
  EXPECT_FALSE(s.safe_stop);
  // Silence: within the 0.3 s timeout (plus slack) the robot is held.
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  ASSERT_TRUE(robot.read(&s, 1.0));
  EXPECT_TRUE(s.safe_stop);
  protocol::EpisodeStatusMsg st;
  ASSERT_TRUE(episode.Latest(&st, 1.0));
  ASSERT_FALSE(st.robots.empty());
  EXPECT_NE(st.robots[0].reason.find("no valid command"), std::string::npos) << st.robots[0].reason;
}

TEST_F(ServerTest, WatchdogHoldsARobotWhoseClientWasKilledAndANewClientTakesOver) {
  StartServer();
  client::EpisodeClient episode(*participant_, "franka_table");
  episode.Reset(3);
  episode.Start();
  ChildProcess helper({kHelper, std::to_string(domain_.domain_id), "franka_table", "1.0", "kill",
                       "panda:franka_panda"},
                      log_ + ".client");
  ASSERT_TRUE(helper.Wait(30.0)) << "client did not finish";
  EXPECT_NE(helper.exit_code(), 0);  // killed
  // The server holds the robot and says why.
  const auto held = WaitForStatus(
      &episode, [](const auto& s) { return !s.robots.empty() && s.robots[0].safe_stop; }, 5.0);
  ASSERT_FALSE(held.robots.empty());
  EXPECT_TRUE(held.robots[0].safe_stop);
  EXPECT_NE(held.robots[0].reason.find("no command"), std::string::npos) << held.robots[0].reason;
  EXPECT_TRUE(server_->running());
  // Held in place: the arm does not sag while nobody commands it.
  client::DdsRobot robot(*participant_, "franka_table", "panda");
  RobotStateMsg a, b;
  ASSERT_TRUE(robot.read(&a, 2.0));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  ASSERT_TRUE(robot.read(&b, 2.0));
  EXPECT_GT(b.stamp_s, a.stamp_s) << "a held world keeps its clock running";
  EXPECT_LT((Q(a) - Q(b)).norm(), 2e-3);
  EXPECT_TRUE(b.safe_stop);
  // A new client resumes control cleanly.
  const RobotStateMsg resumed = Drive(
      &robot, b.stamp_s + 0.2, [&](const RobotStateMsg& s) { return panda_.GravityTorques(Q(s)); });
  EXPECT_FALSE(resumed.safe_stop);
}

TEST_F(ServerTest, BadCommandsAreRejectedWithAReasonAndTheRobotIsHeld) {
  StartServer();
  client::EpisodeClient episode(*participant_, "franka_table");
  client::DdsRobot robot(*participant_, "franka_table", "panda");
  episode.Reset(4);
  ASSERT_TRUE(robot.Connect(10.0));
  episode.Start();
  // A few good ticks, then NaN.
  RobotStateMsg s =
      Drive(&robot, 0.01, [&](const RobotStateMsg& st) { return panda_.GravityTorques(Q(st)); });
  JointCommandMsg c;
  c.tick = s.tick;
  c.tau_nm.assign(7, std::nan(""));
  robot.write(c);
  auto st = WaitForStatus(
      &episode,
      [](const auto& x) { return !x.robots.empty() && x.robots[0].commands_rejected >= 1; }, 5.0);
  ASSERT_FALSE(st.robots.empty());
  EXPECT_NE(st.robots[0].reason.find("NaN"), std::string::npos) << st.robots[0].reason;
  EXPECT_TRUE(st.robots[0].safe_stop);
  // Wrong length: the next tick's state asks again.
  ASSERT_TRUE(robot.read(&s, 2.0));
  c.tick = s.tick;
  c.tau_nm.assign(3, 0.0);
  robot.write(c);
  st = WaitForStatus(
      &episode,
      [](const auto& x) { return !x.robots.empty() && x.robots[0].commands_rejected >= 2; }, 5.0);
  EXPECT_NE(st.message.find("3 values"), std::string::npos) << st.message;
  // A second command for a past control tick (the rejected one answered it)
  // is ignored, not counted; the current tick's command still applies.
  ASSERT_TRUE(robot.read(&s, 2.0));
  c.tick = s.tick - 2;
  c.tau_nm.assign(7, 0.0);
  robot.write(c);
  s = Drive(
      &robot, s.stamp_s + 0.01, [&](const RobotStateMsg& x) { return panda_.GravityTorques(Q(x)); },
      &s);
  EXPECT_FALSE(s.safe_stop) << "valid commands did not resume control";
  st = WaitForStatus(
      &episode, [](const auto& x) { return !x.robots.empty() && !x.robots[0].safe_stop; }, 5.0);
  ASSERT_FALSE(st.robots.empty());
  EXPECT_EQ(st.robots[0].commands_rejected, 2u) << "the past tick's command was counted";
  EXPECT_TRUE(server_->running());
}

TEST_F(ServerTest, OneServerHostsTwoWorldsThatRunIndependently) {
  StartServer({"--world", "franka_table", "--world", "dual_ur5_table"});
  client::EpisodeClient franka(*participant_, "franka_table"),
      dual(*participant_, "dual_ur5_table");
  franka.Reset(5);
  dual.Reset(5);
  dual.Start();  // nobody commands its arms: the watchdog holds them, the world keeps time
  client::DdsRobot panda(*participant_, "franka_table", "panda");
  ASSERT_TRUE(panda.Connect(10.0));
  franka.Start();
  const RobotStateMsg s =
      Drive(&panda, 1.0, [&](const RobotStateMsg& st) { return panda_.GravityTorques(Q(st)); });
  EXPECT_GE(s.stamp_s, 1.0 - 1e-9);
  const auto st = WaitForStatus(
      &dual,
      [](const auto& x) { return x.time_s > 0.2 && x.robots.size() == 2 && x.robots[1].safe_stop; },
      5.0);
  EXPECT_GT(st.time_s, 0.2) << "the uncommanded world stalled";
  ASSERT_EQ(st.robots.size(), 2u);
  EXPECT_TRUE(st.robots[0].safe_stop && st.robots[1].safe_stop);
}

}  // namespace
}  // namespace sail
