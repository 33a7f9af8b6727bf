// The ROS 2 interface package (protocol/ros/sail_msgs) is the contract: the
// IDL that ROS 2 makes of its .msg files gives every type the XTypes type
// information (names, members, their types, extensibility, keys) of
// protocol/idl/sail_msgs.idl, so DDS matches a ROS 2 node's readers and
// writers with sail-sim's; and a client built from the .msg files alone,
// configured only by CYCLONEDDS_URI, decodes a robot state, a clock and an
// image that sail-sim publishes.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <chrono>
#include <map>
#include <sstream>
#include <string>
#include <thread>

#include "../../test_domain.h"
#include "sail/common/child_process.h"
#include "sail/protocol/dds.h"

namespace sail::protocol {
namespace {

// "<Type> -> <keys> <DDS type name> <type information>" as a peer prints them.
std::map<std::string, std::string> Types(const std::string& peer) {
  const std::string log = "/tmp/sail_msg_types_" + std::to_string(::getpid()) + ".log";
  ChildProcess p({peer, "types"}, log);
  EXPECT_TRUE(p.Wait(30.0));
  EXPECT_EQ(p.exit_code(), 0) << p.log();
  std::map<std::string, std::string> types;
  std::istringstream lines(p.log());
  std::string name, rest;
  while (lines >> name && std::getline(lines, rest)) types[name] = rest;
  return types;
}

TEST(RosMsgs, TheMsgFilesGiveEveryTypeTheContractsTypeInformation) {
  const auto from_msg = Types(SAIL_MSG_PEER_FROM_MSG);
  const auto from_idl = Types(SAIL_MSG_PEER_FROM_IDL);
  ASSERT_EQ(from_msg.size(), 15u);
  for (const auto& [type, info] : from_idl) {
    ASSERT_TRUE(from_msg.count(type)) << type;
    EXPECT_EQ(from_msg.at(type), info) << type << ": the .msg file and the IDL have drifted apart";
    EXPECT_NE(info.find("sail_msgs::msg::dds_::" + type + "_"), std::string::npos) << info;
  }
}

// Runs the .msg-built peer on `topic` and publishes `msg` until it has
// taken one; returns what it printed.
template <typename Msg>
std::string Decoded(const std::string& type, const std::string& topic, const Msg& msg) {
  DdsConfig c;
  c.domain_id = testing::ClaimTestDomain();
  c.config_file = std::string(SAIL_TEST_DATA_DIR) + "/protocol/config/cyclonedds-loopback.xml";
  Participant p(c);
  Publisher<Msg> pub(p, topic, Qos::kSensor);
  ::setenv("CYCLONEDDS_URI", ("file://" + c.config_file).c_str(), 1);
  ChildProcess peer(
      {SAIL_MSG_PEER_FROM_MSG, "listen", std::to_string(c.domain_id), type, topic, "20"},
      "/tmp/sail_msg_peer_" + std::to_string(::getpid()) + ".log");
  EXPECT_TRUE(peer.WaitForLog("listening", 20.0)) << peer.log();
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(25);
  while (peer.running() && std::chrono::steady_clock::now() < until) {
    pub.Publish(msg);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_TRUE(peer.Wait(5.0));
  EXPECT_EQ(peer.exit_code(), 0) << peer.log();
  return peer.log();
}

TEST(RosMsgs, AClientBuiltFromTheMsgFilesDecodesARobotState) {
  RobotStateMsg s;
  s.robot = "panda";
  s.tick = 1234;
  s.stamp_s = 1.234;
  s.q_rad = {0.1, -0.785, 0.3};
  s.ee_position_m = {0.5, -0.25, 0.125};
  s.gripper_width_m = 0.04;
  s.safe_stop = true;
  const std::string out = Decoded("RobotState", "rt/ros_test/panda/state", s);
  for (const char* line :
       {"robot panda\n", "tick 1234\n", "stamp_s 1.234\n", "q_rad 0.10000000000000001\n",
        "q_rad -0.78500000000000003\n", "ee_position_m 0.5 -0.25 0.125\n",
        "gripper_width_m 0.040000000000000001\n", "safe_stop 1\n"})
    EXPECT_NE(out.find(line), std::string::npos) << line << " not in:\n" << out;
}

TEST(RosMsgs, AClientBuiltFromTheMsgFilesDecodesAClockAndAnImage) {
  ClockMsg clock{"ros_test", 40, 0.04, 1.0, 0};
  const std::string c = Decoded("Clock", "rt/ros_test/clock", clock);
  EXPECT_NE(c.find("world ros_test\ntick 40\nsim_time_s 0.040000000000000001\n"), std::string::npos)
      << c;
  ImageMsg image;
  image.camera = "front";
  image.width = 4;
  image.height = 2;
  image.encoding = "rgb8";
  for (int i = 0; i < 24; ++i) image.data.push_back(static_cast<uint8_t>(10 * i));
  const std::string m = Decoded("Image", "rt/ros_test/front/image", image);
  EXPECT_NE(m.find("camera front\nwidth 4\nheight 2\nencoding rgb8\nbytes 24\nbyte_sum 2760\n"),
            std::string::npos)
      << m;
}

}  // namespace
}  // namespace sail::protocol
