// DdsRobot's connection over Cyclone DDS on loopback, with a stand-in for the
// server's side of one robot's topics (its state publisher and command reader).
#include "sail/client/dds_robot.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "../test_domain.h"
#include "sail/protocol/topics.h"

namespace sail::client {
namespace {

protocol::DdsConfig TestDomain() {
  protocol::DdsConfig c;
  c.domain_id = testing::ClaimTestDomain();  // parallel tests never share a domain
  c.config_file = std::string(SAIL_TEST_DATA_DIR) + "/protocol/config/cyclonedds-loopback.xml";
  return c;
}

// An idle server repeats its last state (one tick) until an episode starts.
// When that state reaches the client before discovery has matched the
// server's command reader, Connect must still succeed once the reader
// appears: it used to wait for a state of another tick, which an idle
// server never sends (eval workers under ASan: "no state within 120 s").
TEST(DdsRobot, ConnectsOnARepeatedStateOnceTheCommandReaderAppears) {
  protocol::Participant server(TestDomain()), client(TestDomain());
  protocol::Publisher<protocol::RobotStateMsg> states(
      server, protocol::topics::RobotState("w", "panda"), protocol::Qos::kSensor);
  DdsRobot robot(client, "w", "panda");
  protocol::RobotStateMsg idle;
  idle.robot = "panda";
  idle.tick = 42;
  idle.stamp_s = 0.042;
  idle.q_rad.assign(7, 0.1);
  std::atomic<bool> stop{false};
  std::thread repeat([&] {
    while (!stop) {
      states.Publish(idle);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
  // No reader of our commands yet: not connected, though the state is heard.
  EXPECT_FALSE(robot.Connect(1.0));
  EXPECT_TRUE(robot.heard()) << "the idle state should have arrived within 1 s";
  // The server's command reader appears; the state stays the same tick.
  protocol::Subscriber<protocol::JointCommandMsg> commands(
      server, protocol::topics::JointCommand("w", "panda"), protocol::Qos::kReliable);
  EXPECT_TRUE(robot.Connect(5.0));
  // The first read after connecting returns that state.
  protocol::RobotStateMsg got;
  EXPECT_TRUE(robot.read(&got, 0.5));
  EXPECT_EQ(got.tick, 42);
  stop = true;
  repeat.join();
}

}  // namespace
}  // namespace sail::client
