// Robot descriptions (URDF): the loader, the kinematic and dynamic model, and
// the simulated robot built from what it accepts. The fuzzed URDF stands in
// for the Franka's in a robot folder of its own whose meshes/ is the
// Franka's, with the Franka's robot.yaml naming its links.
#include <filesystem>

#include "fuzz_support.h"
#include "sail/common/check.h"
#include "sail/common/data_paths.h"
#include "sail/robots/robot_description.h"
#include "sail/robots/robot_model.h"
#include "sail/robots/urdf.h"
#include "sail/server/physics_world.h"
#include "sail/server/sim_robot.h"

namespace fs = std::filesystem;

namespace {

std::string RobotFolder() {
  const std::string dir = sail::fuzz::ScratchDir() + "/robot";
  if (!fs::exists(dir)) {
    fs::create_directories(dir);
    const std::string franka = sail::DataPath("robots/franka_panda");
    fs::create_directory_symlink(franka + "/meshes", dir + "/meshes");
    std::string yaml = sail::fuzz::ReadFile(franka + "/robot.yaml");
    const std::string from = "urdf: franka_panda.urdf";
    const size_t at = yaml.find(from);
    if (at == std::string::npos)
      sail::fuzz::Fail("robots/franka_panda/robot.yaml has no urdf line");
    yaml.replace(at, from.size(), "urdf: robot.urdf");
    sail::fuzz::WriteFile(dir + "/robot.yaml", yaml);
  }
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace sail;
  const std::string dir = RobotFolder();
  const std::string path = dir + "/robot.urdf";
  fuzz::WriteFile(path, data, size);
  try {
    const robots::Urdf urdf = robots::LoadUrdf(path);
    robots::MeshPaths(urdf);
  } catch (const Error& e) {
    fuzz::ExpectNamesInput(e.what(), path);
    return 0;
  }
  // What the loader accepts gives finite dynamics at the home pose, and a
  // simulated robot that holds itself finitely (the safe stop is gravity
  // compensation: the torques a bad model makes non-finite).
  try {
    const robots::RobotDescription d = robots::LoadRobotDescription(dir + "/robot.yaml");
    robots::RobotModel model = robots::RobotModel::FromDescription(d);
    const Eigen::VectorXd q =
        d.home_q_rad.size() == model.dof() ? d.home_q_rad : Eigen::VectorXd::Zero(model.dof());
    SAIL_FUZZ_ASSERT(model.GravityTorques(q).allFinite(), "gravity torques of an accepted URDF");
    SAIL_FUZZ_ASSERT(model.MassMatrix(q).allFinite(), "mass matrix of an accepted URDF");
    SAIL_FUZZ_ASSERT(model.TipPose(q).matrix().allFinite(), "tip pose of an accepted URDF");
    server::PhysicsWorld world;
    server::SimRobot robot("r", dir + "/robot.yaml", Eigen::Isometry3d::Identity(), &world);
    robot.EngageSafeStop();
    for (int k = 0; k < 3; ++k) {
      robot.PreStep(world.config().dt_s);
      world.Step();
    }
    const server::RobotState s = robot.State();
    SAIL_FUZZ_ASSERT(s.q_rad.allFinite() && s.tau_nm.allFinite(),
                     "a simulated robot from an accepted URDF went non-finite");
  } catch (const Error&) {
  }
  return 0;
}
