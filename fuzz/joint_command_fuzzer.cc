// The server's command path: a JointCommand_ sample as the bytes a remote
// writer puts on the wire, decoded as a DataReader does, then validated and
// applied by the simulated Franka for two physics ticks.
#include "fuzz_support.h"
#include "sail/common/check.h"
#include "sail/protocol/dds.h"
#include "sail/server/physics_world.h"
#include "sail/server/sim_robot.h"

namespace {

struct Bench {
  sail::server::PhysicsWorld world;
  sail::server::SimRobot robot{"panda", "franka_panda", Eigen::Isometry3d::Identity(), &world};
};

Bench& TheBench() {
  static Bench bench;
  return bench;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace sail;
  protocol::JointCommandMsg msg;
  try {
    msg = protocol::DeserializeSample<protocol::JointCommandMsg>(data, size);
  } catch (const Error& e) {
    fuzz::ExpectNamesInput(e.what(), "JointCommand_");
    return 0;
  }
  Bench& b = TheBench();
  b.robot.Reset(b.robot.description().home_q_rad, 0.04);
  server::RobotCommand command;
  command.tau_nm = Eigen::Map<const Eigen::VectorXd>(msg.tau_nm.data(),
                                                     static_cast<Eigen::Index>(msg.tau_nm.size()));
  command.gripper = {msg.gripper_width_m, msg.gripper_speed_m_s, msg.gripper_force_n};
  const server::CommandCheck check = b.robot.SetCommand(command);
  if (!check.accepted) {
    SAIL_FUZZ_ASSERT(!check.reason.empty(), "a command was rejected without a reason");
    return 0;
  }
  SAIL_FUZZ_ASSERT(command.tau_nm.size() == b.robot.dof() && command.tau_nm.allFinite(),
                   "a command with " + std::to_string(command.tau_nm.size()) +
                       " torques or a non-finite one was accepted");
  for (int k = 0; k < 2; ++k) {
    b.robot.PreStep(b.world.config().dt_s);
    b.world.Step();
  }
  const server::RobotState s = b.robot.State();
  SAIL_FUZZ_ASSERT(s.q_rad.allFinite() && s.qd_rad_s.allFinite() && s.tau_nm.allFinite(),
                   "an accepted command made the robot non-finite");
  SAIL_FUZZ_ASSERT(std::isfinite(s.gripper_setpoint_m), "an accepted command's gripper setpoint");
  return 0;
}
