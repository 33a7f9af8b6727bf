// Messages survive a round trip through Cyclone DDS on loopback, field by field.
#include "sail/protocol/dds.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "../test_domain.h"
#include "sail/common/check.h"
#include "sail/protocol/topics.h"

namespace sail::protocol {
namespace {

DdsConfig TestDomain() {
  DdsConfig c;
  c.domain_id = testing::ClaimTestDomain();  // parallel tests never share a domain
  c.config_file = std::string(SAIL_TEST_DATA_DIR) + "/protocol/config/cyclonedds-loopback.xml";
  return c;
}

template <typename Msg>
Msg RoundTrip(const Msg& sent, const std::string& topic, Qos qos) {
  Participant a(TestDomain()), b(TestDomain());
  Subscriber<Msg> sub(b, topic, qos);
  Publisher<Msg> pub(a, topic, qos);
  for (int i = 0; i < 200 && pub.matched() == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_GT(pub.matched(), 0) << "discovery failed on loopback";
  std::vector<Msg> got;
  for (int i = 0; i < 50 && got.empty(); ++i) {
    pub.Publish(sent);
    sub.Wait(0.1);
    sub.Take(&got);
  }
  EXPECT_FALSE(got.empty());
  return got.empty() ? Msg{} : got.back();
}

TEST(Dds, RobotStateRoundTrip) {
  RobotStateMsg m;
  m.robot = "panda";
  m.tick = 42;
  m.stamp_s = 0.042;
  m.q_rad = {0.1, -0.2, 0.3, -2.0, 0.0, 1.5, 0.7};
  m.qd_rad_s = {1, 2, 3, 4, 5, 6, 7};
  m.tau_nm = {-1, -2, -3, -4, -5, -6, -7};
  m.ee_position_m = {0.3, 0.0, 0.5};
  m.ee_orientation_xyzw = {1, 0, 0, 0};
  m.ee_twist = {1, 2, 3, 4, 5, 6};
  m.gripper_width_m = 0.05;
  m.safe_stop = true;
  const RobotStateMsg r = RoundTrip(m, topics::RobotState("w", "panda"), Qos::kSensor);
  EXPECT_EQ(r.robot, "panda");
  EXPECT_EQ(r.tick, 42);
  EXPECT_EQ(r.q_rad, m.q_rad);
  EXPECT_EQ(r.qd_rad_s, m.qd_rad_s);
  EXPECT_EQ(r.tau_nm, m.tau_nm);
  EXPECT_EQ(r.ee_position_m, m.ee_position_m);
  EXPECT_EQ(r.ee_orientation_xyzw, m.ee_orientation_xyzw);
  EXPECT_EQ(r.ee_twist, m.ee_twist);
  EXPECT_DOUBLE_EQ(r.gripper_width_m, 0.05);
  EXPECT_TRUE(r.safe_stop);
}

TEST(Dds, CommandObjectsAndStatusRoundTrip) {
  JointCommandMsg c;
  c.robot = "arm_a";
  c.tick = 7;
  c.seq = 99;
  c.tau_nm = {1.5, 2.5};
  c.gripper_force_n = 33;
  const JointCommandMsg rc = RoundTrip(c, topics::JointCommand("w", "arm_a"), Qos::kReliable);
  EXPECT_EQ(rc.seq, 99u);
  EXPECT_EQ(rc.tau_nm, c.tau_nm);
  EXPECT_DOUBLE_EQ(rc.gripper_force_n, 33);

  ObjectStatesMsg o;
  o.tick = 3;
  o.objects = {{"cube", {1, 2, 3}, {0, 0, 0, 1}, {}},
               {"cup", {4, 5, 6}, {0, 1, 0, 0}, {1, 1, 1, 1, 1, 1}}};
  const ObjectStatesMsg ro = RoundTrip(o, topics::ObjectStates("w"), Qos::kSensor);
  ASSERT_EQ(ro.objects.size(), 2u);
  EXPECT_EQ(ro.objects[1].name, "cup");
  EXPECT_EQ(ro.objects[1].position_m, o.objects[1].position_m);

  EpisodeStatusMsg s;
  s.world = "w";
  s.state = EpisodeState::kTimedOut;
  s.message = "hello";
  s.robots = {{"panda", true, "no command", 1, 2, 3}};
  const EpisodeStatusMsg rs = RoundTrip(s, topics::EpisodeStatus("w"), Qos::kLatched);
  EXPECT_EQ(rs.state, EpisodeState::kTimedOut);
  ASSERT_EQ(rs.robots.size(), 1u);
  EXPECT_EQ(rs.robots[0].reason, "no command");
  EXPECT_EQ(rs.robots[0].torques_clamped, 3u);
}

TEST(Dds, BadConfigurationIsAClearError) {
  DdsConfig c = TestDomain();
  c.config_file = "/nonexistent/cyclone.xml";
  EXPECT_THROW(Participant p(c), Error);
}

}  // namespace
}  // namespace sail::protocol
