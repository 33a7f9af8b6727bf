// A stand-alone client process for the integration tests and benchmarks:
// holds the robots of one world with the model's gravity torques over DDS,
// in lockstep, for a given sim time, then either exits or kills itself (a
// client that vanishes). One process serves every robot it is given, as one
// bimanual policy would, and takes the frames of every camera it is given
// (camera=<name>:<width>x<height>) each tick, as a vision policy's client.
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <string>

#include "sail/client/dds_camera.h"
#include "sail/client/dds_robot.h"
#include "sail/common/process.h"
#include "sail/robots/robot_model.h"
#include "sail/worlds/world_spec.h"

namespace {

struct Arm {
  std::unique_ptr<sail::client::DdsRobot> link;
  std::unique_ptr<sail::robots::RobotModel> model;
};

}  // namespace

int main(int argc, char** argv) {
  sail::TuneAllocator();
  if (argc < 6) {
    std::cerr << "usage: gravity_client <domain> <world> <sim-seconds> exit|kill "
                 "<robot>:<robot-type>... [camera=<name>:<width>x<height>...]\n";
    return 2;
  }
  sail::protocol::DdsConfig dds;
  dds.domain_id = std::atoi(argv[1]);
  dds.shared_memory = sail::protocol::SharedMemoryFromEnvironment();
  const std::string world = argv[2];
  const double seconds = std::atof(argv[3]);
  const bool kill = std::string(argv[4]) == "kill";
  sail::protocol::Participant participant(dds);
  const sail::worlds::WorldSpec world_spec = sail::worlds::LoadWorldSpec(world);
  std::vector<Arm> arms;
  std::vector<std::unique_ptr<sail::client::DdsCamera>> cameras;
  for (int i = 5; i < argc; ++i) {
    const std::string spec = argv[i];
    if (spec.rfind("camera=", 0) == 0) {
      const auto colon = spec.find(':'), x = spec.find('x', colon);
      if (colon == std::string::npos || x == std::string::npos) return 2;
      cameras.push_back(std::make_unique<sail::client::DdsCamera>(
          participant, world, spec.substr(7, colon - 7), std::atoi(spec.c_str() + colon + 1),
          std::atoi(spec.c_str() + x + 1), 4));
      continue;
    }
    const auto colon = spec.find(':');
    if (colon == std::string::npos) return 2;
    Arm a;
    a.link = std::make_unique<sail::client::DdsRobot>(participant, world, spec.substr(0, colon));
    a.model = std::make_unique<sail::robots::RobotModel>(sail::robots::RobotModel::FromDescription(
        sail::robots::LoadRobotDescription(spec.substr(colon + 1))));
    for (const auto& r : world_spec.robots)  // the world's gravity, as the server's models have it
      if (r.name == spec.substr(0, colon))
        a.model->SetGravity(sail::worlds::GravityInBase(world_spec, r));
    if (!a.link->Connect(10.0)) {
      std::cerr << "gravity_client: no state from " << world << "/" << spec << "\n";
      return 1;
    }
    arms.push_back(std::move(a));
  }
  // Lockstep: each round, every arm's state for the same tick is answered.
  sail::protocol::RobotStateMsg s;
  double start = -1;
  bool done = false;
  while (!done) {
    for (auto& a : arms) {
      while (!a.link->read(&s, 2.0)) a.link->RepeatLast();
      if (start < 0) start = s.stamp_s;
      if (s.stamp_s - start >= seconds) done = true;
      const Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(
          s.q_rad.data(), static_cast<Eigen::Index>(s.q_rad.size()));
      const Eigen::VectorXd g = a.model->GravityTorques(q);
      sail::protocol::JointCommandMsg c;
      c.tick = s.tick;
      c.stamp_s = s.stamp_s;
      c.tau_nm.assign(g.data(), g.data() + g.size());
      c.gripper_width_m = 0.08;
      a.link->write(c);
    }
    for (auto& c : cameras) c->Poll(s.stamp_s);
  }
  std::cerr << "gravity_client: done at sim time " << s.stamp_s << "\n";
  for (const auto& c : cameras)
    std::cerr << "gravity_client: camera " << c->camera() << ": " << c->health().samples
              << " frames" << (c->zero_copy() ? ", in place from shared memory" : "") << "\n";
  if (kill) std::raise(SIGKILL);
  return 0;
}
