// A ROS 2 user's view of sail_msgs: the C++ and C message code that ROS 2's
// generators wrote from protocol/ros/sail_msgs has the contract's fields with
// the contract's types (checked at compile time), and messages can be made,
// filled and printed as a ROS 2 node would. Exits 1 with the reason when a
// value does not come back.
#include <array>
#include <cstdint>
#include <cstdio>
#include <string>
#include <type_traits>
#include <vector>

#include "rosidl_runtime_c/primitives_sequence_functions.h"
#include "sail_msgs/msg/clock.h"
#include "sail_msgs/msg/clock.hpp"
#include "sail_msgs/msg/episode_control.hpp"
#include "sail_msgs/msg/image.hpp"
#include "sail_msgs/msg/image_chunk.hpp"
#include "sail_msgs/msg/joint_command.hpp"
#include "sail_msgs/msg/robot_state.h"
#include "sail_msgs/msg/robot_state.hpp"
#include "sail_msgs/msg/world_description.hpp"

namespace {

template <typename A, typename B>
constexpr bool kSame = std::is_same_v<A, B>;

using sail_msgs::msg::JointCommand;
using sail_msgs::msg::RobotState;
using sail_msgs::msg::WorldDescription;
static_assert(kSame<decltype(RobotState::robot), std::string>);
static_assert(kSame<decltype(RobotState::episode), uint32_t>);
static_assert(kSame<decltype(RobotState::tick), int64_t>);
static_assert(kSame<decltype(RobotState::q_rad), std::vector<double>>);
static_assert(kSame<decltype(RobotState::ee_position_m), std::array<double, 3>>);
static_assert(kSame<decltype(RobotState::ee_orientation_xyzw), std::array<double, 4>>);
static_assert(kSame<decltype(RobotState::ee_twist), std::array<double, 6>>);
static_assert(kSame<decltype(RobotState::safe_stop), bool>);
static_assert(kSame<decltype(JointCommand::seq), uint64_t>);
static_assert(kSame<decltype(JointCommand::tau_nm), std::vector<double>>);
static_assert(kSame<decltype(JointCommand::gripper_force_n), double>);
static_assert(kSame<decltype(WorldDescription::gravity_m_s2), std::array<double, 3>>);
static_assert(kSame<decltype(WorldDescription::control_period_ticks), int32_t>);
static_assert(
    kSame<decltype(WorldDescription::robots), std::vector<sail_msgs::msg::RobotDescription>>);
static_assert(kSame<decltype(sail_msgs::msg::RobotDescription::joints),
                    std::vector<sail_msgs::msg::JointDescription>>);
static_assert(kSame<decltype(sail_msgs::msg::Image::data), std::vector<uint8_t>>);
static_assert(kSame<decltype(sail_msgs::msg::EpisodeControl::request_id), uint64_t>);
// The fixed-size frame: no string, no unbounded array (a 1 MB message, so a
// node holds it on the heap or in a loan, not on its stack).
using sail_msgs::msg::ImageChunk;
static_assert(kSame<decltype(ImageChunk::camera), std::array<uint8_t, 64>>);
static_assert(kSame<decltype(ImageChunk::encoding), std::array<uint8_t, 16>>);
static_assert(kSame<decltype(ImageChunk::size), uint32_t>);
static_assert(kSame<decltype(ImageChunk::data), std::array<uint8_t, 1000000>>);

int Fail(const char* what) {
  std::fprintf(stderr, "ros2_check: %s\n", what);
  return 1;
}

}  // namespace

int main() {
  // C++: fill a state and print it the way `ros2 topic echo` does.
  RobotState s;
  s.robot = "panda";
  s.tick = 42;
  s.q_rad = {0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785};
  s.ee_position_m = {0.307, 0.0, 0.487};
  s.safe_stop = true;
  const std::string yaml = sail_msgs::msg::to_yaml(s);
  std::printf("%s", yaml.c_str());
  if (yaml.find("robot: \"panda\"") == std::string::npos)
    return Fail("no robot: \"panda\" in to_yaml");
  if (yaml.find("tick: 42") == std::string::npos) return Fail("no 'tick: 42' in to_yaml");
  if (yaml.find("safe_stop: true") == std::string::npos) return Fail("no 'safe_stop: true'");

  WorldDescription w;
  w.robots.resize(1);
  w.robots[0].joints.resize(7);
  w.robots[0].joints[1].name = "panda_joint2";
  const WorldDescription copy = w;
  if (!(copy == w) || copy.robots[0].joints[1].name != "panda_joint2")
    return Fail("a copied world description differs");

  // C: the generated functions make, copy and free a message.
  sail_msgs__msg__RobotState* c = sail_msgs__msg__RobotState__create();
  if (c == nullptr) return Fail("sail_msgs__msg__RobotState__create failed");
  if (!rosidl_runtime_c__float64__Sequence__init(&c->q_rad, 7)) return Fail("sequence init");
  c->q_rad.data[1] = -0.785;
  c->tick = 42;
  sail_msgs__msg__RobotState* d = sail_msgs__msg__RobotState__create();
  if (!sail_msgs__msg__RobotState__copy(c, d) || !sail_msgs__msg__RobotState__are_equal(c, d) ||
      d->q_rad.size != 7 || d->q_rad.data[1] != -0.785)
    return Fail("a copied C robot state differs");
  sail_msgs__msg__RobotState__destroy(c);
  sail_msgs__msg__RobotState__destroy(d);
  sail_msgs__msg__Clock clock;
  if (!sail_msgs__msg__Clock__init(&clock)) return Fail("sail_msgs__msg__Clock__init failed");
  sail_msgs__msg__Clock__fini(&clock);
  std::printf("ros2_check: sail_msgs built by ROS 2's generators has the contract's fields\n");
  return 0;
}
