// DDS Security on the robot command path: a real-time Franka served with
// `sail server --security` (keys from scripts/make-robot-keys.sh) moves
// only for a commander of the robot's CA. A participant without keys, an
// observer of the same CA (authenticated, without permission to publish
// commands), an observer that forged itself a grant to command (signed by
// a CA of its own, with the robot's governance) and a commander of another
// CA each publish
// commands that would drive joint 2 with +40 N m: none is accepted, the
// robot stays held and does not move. The same commands with the
// commander's keys are accepted and move the arm, which shows that the
// attack would work if the server let it through. A commander of another
// world is refused a writer for this one; and episode stop requests from a
// participant without keys, an observer or another world's commander leave
// the episode running, while the commander's stop it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "sail/common/check.h"
#include "sail/protocol/topics.h"
#include "server_fixture.h"

namespace sail {
namespace {

namespace fs = std::filesystem;
using protocol::EpisodeStatusMsg;
using protocol::RobotStateMsg;

class RobotSecurity : public testing::ServerProcessTest {
 protected:
  static void SetUpTestSuite() {
    keys_ = fs::temp_directory_path() / ("sail_robot_keys_" + std::to_string(::getpid()));
    fs::remove_all(keys_);
    const std::string scripts = std::string(SAIL_TEST_DATA_DIR) + "/scripts/";
    const std::string quiet = " >/dev/null";
    ASSERT_EQ(std::system((scripts + "make-robot-keys.sh " + (keys_ / "robot").string() +
                           " server:sim commander:policy@franka_table observer:watch "
                           "ros-commander:rosnode@franka_table commander:lifter@lift" +
                           quiet)
                              .c_str()),
              0);
    // A CA of the intruder's own, with the same governance: a commander of
    // it, and a grant to command for the robot CA's observer, signed by it.
    ASSERT_EQ(std::system((scripts + "make-robot-keys.sh " + (keys_ / "other").string() +
                           " commander:intruder" + quiet)
                              .c_str()),
              0);
    const fs::path forged = keys_ / "forged";
    fs::create_directories(forged);
    for (const char* f : {"identity_ca.pem", "identity.pem", "identity_key.pem"})
      fs::copy_file(keys_ / "robot/watch" / f, forged / f);
    for (const char* f : {"permissions_ca.pem", "governance.p7s"})
      fs::copy_file(keys_ / "other/intruder" / f, forged / f);
    const std::string sign =
        "sed 's|<subject_name>.*</subject_name>|<subject_name>CN=watch,O=sail-sim "
        "robot</subject_name>|' " +
        (keys_ / "other/intruder/permissions.xml").string() + " | openssl smime -sign -text -out " +
        (forged / "permissions.p7s").string() + " -signer " + (keys_ / "other/ca/ca.pem").string() +
        " -inkey " + (keys_ / "other/ca/ca_key.pem").string();
    ASSERT_EQ(std::system(sign.c_str()), 0);
  }
  static void TearDownTestSuite() { fs::remove_all(keys_); }

  void SetUp() override {
    domain_.security_dir = (keys_ / "robot/watch").string();
    StartServer(
        {"--clock", "realtime", "--autostart", "--security", (keys_ / "robot/sim").string()});
    status_ = std::make_unique<protocol::Subscriber<EpisodeStatusMsg>>(
        *participant_, protocol::topics::EpisodeStatus("franka_table"), protocol::Qos::kLatched);
    state_ = std::make_unique<protocol::Subscriber<RobotStateMsg>>(
        *participant_, protocol::topics::RobotState("franka_table", "panda"),
        protocol::Qos::kSensor);
  }

  // The newest status and panda state, waiting up to timeout_s for both.
  bool Observe(EpisodeStatusMsg* status, RobotStateMsg* state, double timeout_s = 20.0) {
    std::vector<EpisodeStatusMsg> statuses;
    std::vector<RobotStateMsg> states;
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    bool have_status = false, have_state = false;
    while (std::chrono::steady_clock::now() < until && !(have_status && have_state)) {
      status_->Wait(0.05);
      statuses.clear();
      states.clear();
      if (status_->Take(&statuses) > 0) {
        *status = statuses.back();
        have_status = !status->robots.empty();
      }
      if (state_->Take(&states) > 0) {
        *state = states.back();
        have_state = state->q_rad.size() == 7;
      }
    }
    return have_status && have_state;
  }

  struct Attack {
    int exit_code = -1;
    std::string log;
    uint64_t accepted = 0;  // commands the server accepted during it
    double joint2_moved_rad = 0.0;
    bool held_after = false;
    protocol::EpisodeState episode_before = protocol::EpisodeState::kIdle;
    protocol::EpisodeState episode_after = protocol::EpisodeState::kIdle;
  };

  // Runs the command peer with the keys `bundle` ("" = none) for 3 s; with
  // `stop`, publishing episode stop requests instead of commands.
  Attack Run(const std::string& bundle, bool stop = false) {
    Attack a;
    EpisodeStatusMsg s0, s1;
    RobotStateMsg q0, q1;
    EXPECT_TRUE(Observe(&s0, &q0)) << "no status or state from the secured server";
    {
      std::vector<std::string> argv = {SAIL_ROBOT_COMMAND_PEER,
                                       std::to_string(domain_.domain_id),
                                       domain_.config_file,
                                       bundle.empty() ? "-" : (keys_ / bundle).string(),
                                       "franka_table",
                                       "panda",
                                       "3"};
      if (stop) argv.push_back("stop");
      ChildProcess peer(argv, log_ + ".peer");
      EXPECT_TRUE(peer.Wait(60.0)) << peer.log();
      a.exit_code = peer.exit_code();
      a.log = peer.log();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    EXPECT_TRUE(Observe(&s1, &q1));
    a.accepted = s1.robots.at(0).commands_accepted - s0.robots.at(0).commands_accepted;
    a.joint2_moved_rad = std::abs(q1.q_rad.at(1) - q0.q_rad.at(1));
    a.held_after = q1.safe_stop;
    a.episode_before = s0.state;
    a.episode_after = s1.state;
    return a;
  }

  // What every refused participant must leave: the peer's exit code and a
  // line of its log as expected, no command accepted, the robot held and
  // still.
  static void ExpectRefused(const Attack& a, int exit_code, const std::string& says) {
    EXPECT_EQ(a.exit_code, exit_code) << a.log;
    EXPECT_NE(a.log.find(says), std::string::npos) << a.log;
    EXPECT_EQ(a.accepted, 0u) << a.log;
    EXPECT_LT(a.joint2_moved_rad, 0.01) << a.log;
    EXPECT_TRUE(a.held_after) << a.log;
  }

  // What stop requests that are refused leave: the episode running.
  static void ExpectStopRefused(const Attack& a) {
    EXPECT_NE(a.exit_code, 1) << a.log;
    EXPECT_EQ(a.episode_before, protocol::EpisodeState::kRunning) << a.log;
    EXPECT_EQ(a.episode_after, protocol::EpisodeState::kRunning) << a.log;
  }

  static fs::path keys_;
  std::unique_ptr<protocol::Subscriber<EpisodeStatusMsg>> status_;
  std::unique_ptr<protocol::Subscriber<RobotStateMsg>> state_;
};
fs::path RobotSecurity::keys_;

TEST_F(RobotSecurity, TheRobotCAsCommanderMovesTheRobot) {
  const Attack a = Run("robot/policy");
  EXPECT_EQ(a.exit_code, 0) << a.log;
  EXPECT_GT(a.accepted, 100u) << a.log;
  EXPECT_GT(a.joint2_moved_rad, 0.05) << a.log;
}

TEST_F(RobotSecurity, AParticipantWithoutKeysCannotCommand) {
  ExpectRefused(Run(""), 0, "matched 0");
}

TEST_F(RobotSecurity, AnObserverIsRefusedAWriterForCommands) {
  ExpectRefused(Run("robot/watch"), 3, "writer refused");
}

TEST_F(RobotSecurity, AnObserverWithAForgedGrantIsNotMatched) {
  // Its own CA accepts the grant, so DDS gives it a writer here; the
  // server checks the grant against the robot CA and never matches it.
  ExpectRefused(Run("forged"), 0, "matched 0");
}

TEST_F(RobotSecurity, AMemberOfAnotherCACannotCommand) {
  ExpectRefused(Run("other/intruder"), 0, "matched 0");
}

// Grants are per world: the robot CA's commander of world lift may not
// write franka_table's commands.
TEST_F(RobotSecurity, ACommanderOfAnotherWorldIsRefusedAWriterForThisOne) {
  ExpectRefused(Run("robot/lifter"), 3, "writer refused");
}

// Stopping the episode is commanding too: stop requests from anyone but
// the commander leave it running; the commander's stop it. One server per
// case (SetUp), so the episode's time limit never ends it first.

TEST_F(RobotSecurity, AParticipantWithoutKeysCannotStopTheEpisode) {
  ExpectStopRefused(Run("", /*stop=*/true));
}

TEST_F(RobotSecurity, AnObserverCannotStopTheEpisode) {
  ExpectStopRefused(Run("robot/watch", /*stop=*/true));
}

TEST_F(RobotSecurity, AnotherWorldsCommanderCannotStopTheEpisode) {
  ExpectStopRefused(Run("robot/lifter", /*stop=*/true));
}

TEST_F(RobotSecurity, TheCommanderStopsTheEpisode) {
  const Attack a = Run("robot/policy", /*stop=*/true);
  EXPECT_EQ(a.exit_code, 0) << a.log;
  EXPECT_EQ(a.episode_before, protocol::EpisodeState::kRunning) << a.log;
  EXPECT_EQ(a.episode_after, protocol::EpisodeState::kStopped) << a.log;
}

// An rclcpp node writes ROS 2's own topics besides the commands: the
// ros-commander role may, a plain commander may not (DDS Security checks a
// writer by its topic name, so any type stands in for ROS 2's here).
TEST_F(RobotSecurity, ARosCommanderMayWriteTheTopicsEveryRos2NodeWrites) {
  const std::vector<std::string> ros_topics = {
      "ros_discovery_info", "rt/rosout", "rt/parameter_events", "rq/policy/get_parametersRequest",
      "rr/policy/get_parametersReply"};
  for (const char* member : {"robot/rosnode", "robot/policy"}) {
    SCOPED_TRACE(member);
    // The second domain of the test's pair: on the fixture's domain, where
    // its observer participant lives, Cyclone 0.10 refused a second secured
    // participant of this process every writer, its own grants included.
    protocol::DdsConfig dds = domain_;
    dds.domain_id = domain_.domain_id + 1;
    dds.security_dir = (keys_ / member).string();
    protocol::Participant p(dds);
    const bool ros = std::string(member) == "robot/rosnode";
    for (const std::string& topic : ros_topics) {
      SCOPED_TRACE(topic);
      if (ros) {
        EXPECT_NO_THROW(
            protocol::Publisher<protocol::ClockMsg>(p, topic, protocol::Qos::kReliable));
      } else {
        EXPECT_THROW(protocol::Publisher<protocol::ClockMsg>(p, topic, protocol::Qos::kReliable),
                     Error);
      }
    }
    // Both command their world.
    EXPECT_NO_THROW(protocol::Publisher<protocol::JointCommandMsg>(
        p, protocol::topics::JointCommand("franka_table", "panda"), protocol::Qos::kReliable));
  }
}

}  // namespace
}  // namespace sail
