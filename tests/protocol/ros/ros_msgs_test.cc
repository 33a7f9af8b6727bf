// The ROS 2 interface package (protocol/ros/sail_msgs) is the contract: the
// IDL that ROS 2 makes of its .msg files gives every type the XTypes type
// information (names, members, their types, extensibility, keys) of
// protocol/idl/sail_msgs.idl, so DDS matches a ROS 2 node's readers and
// writers with sail-sim's; and a client built from the .msg files alone,
// configured only by CYCLONEDDS_URI, decodes a robot state, a clock and an
// image that sail-sim publishes, and a ROS tool the ROS layouts of --ros
// (clock, colour and depth images, camera info).
#include <gtest/gtest.h>
#include <stdlib.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../../test_domain.h"
#include "sail/common/child_process.h"
#include "sail/protocol/dds.h"
#include "sail/protocol/ros_layout.h"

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

// The names of the robot-side structs the contract's IDL declares in its
// sail_msgs module ("Image" for `struct Image_ {`). The evaluation channel's
// Eval* types are sail-sim's runner protocol on a domain of its own, not a
// topic a ROS 2 node reads, and have no .msg file; the modules after
// sail_msgs are ROS 2's own types.
std::vector<std::string> ContractStructs() {
  std::ifstream idl(std::string(SAIL_TEST_DATA_DIR) + "/protocol/idl/sail_msgs.idl");
  EXPECT_TRUE(idl.good());
  std::vector<std::string> names;
  std::string word, previous;
  while (idl >> word) {
    if (previous == "module" && word != "sail_msgs" && word != "msg" && word != "dds_") break;
    if (previous == "struct" && word.size() > 1 && word.back() == '_' && word.rfind("Eval", 0) != 0)
      names.push_back(word.substr(0, word.size() - 1));
    previous = word;
  }
  return names;
}

TEST(RosMsgs, TheMsgFilesGiveEveryTypeTheContractsTypeInformation) {
  const auto from_msg = Types(SAIL_MSG_PEER_FROM_MSG);
  const auto from_idl = Types(SAIL_MSG_PEER_FROM_IDL);
  ASSERT_EQ(from_msg.size(), 25u);
  // Every type of the contract is compared, not only those the peers list.
  const auto structs = ContractStructs();
  EXPECT_EQ(structs.size(), 19u);
  for (const std::string& name : structs)
    EXPECT_TRUE(from_idl.count(name)) << name << " (protocol/idl/sail_msgs.idl) is not compared: "
                                      << "add it to the peers' types (msg_peer.cc) and a .msg file";
  for (const auto& [type, info] : from_idl) {
    ASSERT_TRUE(from_msg.count(type)) << type;
    EXPECT_EQ(from_msg.at(type), info) << type << ": the .msg file and the IDL have drifted apart";
    const size_t slash = type.find('/');
    const std::string dds_name =
        slash == std::string::npos
            ? "sail_msgs::msg::dds_::" + type + "_"
            : type.substr(0, slash) + "::msg::dds_::" + type.substr(slash + 1) + "_";
    EXPECT_NE(info.find(dds_name), std::string::npos) << info;
  }
}

// Runs the .msg-built peer on `topic` and publishes `msg` until it has
// taken one; returns what it printed.
template <typename Msg, typename Wire = Msg>
std::string Decoded(const std::string& type, const std::string& topic, const Msg& msg) {
  DdsConfig c;
  c.domain_id = testing::ClaimTestDomain();
  c.config_file = std::string(SAIL_TEST_DATA_DIR) + "/protocol/config/cyclonedds-loopback.xml";
  Participant p(c);
  Publisher<Msg, Wire> pub(p, topic, Qos::kSensor);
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

// A 4x2 rgb8 frame of camera "front" whose bytes sum to 2760.
ImageMsg SmallFrame() {
  ImageMsg image;
  image.camera = "front";
  image.width = 4;
  image.height = 2;
  image.encoding = "rgb8";
  for (int i = 0; i < 24; ++i) image.data.push_back(static_cast<uint8_t>(10 * i));
  return image;
}

TEST(RosMsgs, AClientBuiltFromTheMsgFilesDecodesAClockAndAnImage) {
  ClockMsg clock{"ros_test", 40, 0.04, 1.0, 0};
  const std::string c = Decoded("Clock", "rt/ros_test/clock", clock);
  EXPECT_NE(c.find("world ros_test\ntick 40\nsim_time_s 0.040000000000000001\n"), std::string::npos)
      << c;
  const ImageMsg image = SmallFrame();
  const std::string m = Decoded("Image", "rt/ros_test/front/image", image);
  EXPECT_NE(m.find("camera front\nwidth 4\nheight 2\nencoding rgb8\nbytes 24\nbyte_sum 2760\n"),
            std::string::npos)
      << m;
}

TEST(RosMsgs, AClientBuiltFromTheMsgFilesDecodesAnImageChunk) {
  const ImageMsg image = SmallFrame();
  const std::string m =
      Decoded<ImageMsg, ImageChunkWire>("ImageChunk", "rt/ros_test/front/image_chunk", image);
  EXPECT_NE(m.find("camera front\nwidth 4\nheight 2\nencoding rgb8\nbytes 24\nbyte_sum 2760\n"),
            std::string::npos)
      << m;
}

TEST(RosMsgs, ARosToolDecodesTheServersRosClockAndImage) {
  const std::string c =
      Decoded("rosgraph_msgs/Clock", "rt/clock", ToRosClock(ClockMsg{"w", 1500, 1.5, 1.0, 0}));
  EXPECT_NE(c.find("sec 1\nnanosec 500000000\n"), std::string::npos) << c;
  ImageMsg image = SmallFrame();
  image.stamp_s = 2.25;
  const std::string m = Decoded("sensor_msgs/Image", "rt/ros_test/front/color/image_raw",
                                ToRosImage(image, "ros_test/front"));
  EXPECT_NE(m.find("sec 2\nnanosec 250000000\nframe_id ros_test/front\nwidth 4\nheight 2\n"
                   "encoding rgb8\nstep 12\nbytes 24\nbyte_sum 2760\n"),
            std::string::npos)
      << m;
}

// A 2x1 depth frame: one hit at 0.75 m, one pixel at the far plane.
ImageMsg DepthFrame(float far_m) {
  ImageMsg depth;
  depth.camera = "front";
  depth.stamp_s = 0.5;
  depth.width = 2;
  depth.height = 1;
  depth.encoding = "32FC1";
  const float z[2] = {0.75f, far_m};
  depth.data.resize(sizeof z);
  std::memcpy(depth.data.data(), z, sizeof z);
  return depth;
}

CameraInfoMsg FrontInfo() {
  CameraInfoMsg info;
  info.camera = "front";
  info.stamp_s = 0.5;
  info.width = 96;
  info.height = 64;
  info.fx = 80;
  info.fy = 81;
  info.cx = 48;
  info.cy = 32;
  info.near_m = 0.02;
  info.far_m = 5;
  return info;
}

TEST(RosMsgs, ARosToolDecodesTheServersCameraInfoAndDepthImage) {
  const std::string info = Decoded("sensor_msgs/CameraInfo", "rt/ros_test/front/color/camera_info",
                                   ToRosCameraInfo(FrontInfo(), "ros_test/front"));
  for (const char* line : {"sec 0\nnanosec 500000000\nframe_id ros_test/front\nwidth 96\n"
                           "height 64\ndistortion_model plumb_bob\nd 0 0 0 0 0\n",
                           "k 80 0 47.5 0 81 31.5 0 0 1\n", "r 1 0 0 0 1 0 0 0 1\n",
                           "p 80 0 47.5 0 0 81 31.5 0 0 0 1 0\n", "binning 0 0\nroi 0 0 0 0 0\n"})
    EXPECT_NE(info.find(line), std::string::npos) << line << " not in:\n" << info;
  const std::string depth = Decoded("sensor_msgs/Image", "rt/ros_test/front/depth/image_raw",
                                    ToRosDepthImage(DepthFrame(5.0f), 5.0, "ros_test/front"));
  EXPECT_NE(depth.find("frame_id ros_test/front\nwidth 2\nheight 1\nencoding 32FC1\nstep 8\n"
                       "bytes 8\n"),
            std::string::npos)
      << depth;
  EXPECT_NE(depth.find("depth 0.75\ndepth inf\n"), std::string::npos)
      << "nothing hit is +Inf (REP 118):\n"
      << depth;
}

TEST(RosLayout, ADepthFrameKeepsItsHitsAndMarksTheFarPlaneInfinite) {
  const RosImageMsg r = ToRosDepthImage(DepthFrame(5.0f), 5.0, "w/front");
  float z[2];
  ASSERT_EQ(r.data.size(), sizeof z);
  std::memcpy(z, r.data.data(), sizeof z);
  EXPECT_EQ(z[0], 0.75f);
  EXPECT_TRUE(std::isinf(z[1]) && z[1] > 0);
  // A pixel just short of the far plane is a hit.
  const RosImageMsg near_far = ToRosDepthImage(DepthFrame(4.99f), 5.0, "w/front");
  std::memcpy(z, near_far.data.data(), sizeof z);
  EXPECT_EQ(z[1], 4.99f);
  // Not depth, or the wrong size: refused, naming the camera.
  ImageMsg rgb = DepthFrame(5.0f);
  rgb.encoding = "rgb8";
  EXPECT_THROW(ToRosDepthImage(rgb, 5.0, "w/front"), Error);
  ImageMsg short_frame = DepthFrame(5.0f);
  short_frame.data.pop_back();
  try {
    ToRosDepthImage(short_frame, 5.0, "w/front");
    FAIL() << "a short depth frame was published";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'front'"), std::string::npos) << e.what();
  }
  CameraInfoMsg no_intrinsics = FrontInfo();
  no_intrinsics.fx = 0;
  EXPECT_THROW(ToRosCameraInfo(no_intrinsics, "w/front"), Error);
}

TEST(RosLayout, TimesSplitIntoSecondsAndNanosecondsAndBadFramesAreRefused) {
  int32_t sec = 0;
  uint32_t ns = 0;
  ToRosTime(0.9999999999, &sec, &ns);  // rounds up to the next second, never to 1e9 ns
  EXPECT_EQ(sec, 1);
  EXPECT_EQ(ns, 0u);
  ToRosTime(12.000000001, &sec, &ns);
  EXPECT_EQ(sec, 12);
  EXPECT_EQ(ns, 1u);
  EXPECT_THROW(ToRosTime(-0.001, &sec, &ns), Error);
  ImageMsg jpeg;
  jpeg.camera = "front";
  jpeg.encoding = "jpeg";
  try {
    ToRosImage(jpeg, "w/front");
    FAIL() << "a jpeg frame became a raw image";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("rgb8 only"), std::string::npos) << e.what();
  }
  ImageMsg short_frame;
  short_frame.encoding = "rgb8";
  short_frame.width = 2;
  short_frame.height = 2;
  short_frame.data.assign(11, 0);
  EXPECT_THROW(ToRosImage(short_frame, "w/front"), Error);
}

}  // namespace
}  // namespace sail::protocol
