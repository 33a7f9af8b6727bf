// Cost of one 1 ms physics step with an arm under gravity compensation.
#include <benchmark/benchmark.h>

#include "sail/common/gravity.h"
#include "sail/robots/robot_model.h"
#include "sail/server/physics_world.h"
#include "sail/server/urdf_multibody.h"

namespace {

void BM_ArmStep(benchmark::State& state, const char* robot) {
  const auto d = sail::robots::LoadRobotDescription(std::string(SAIL_BENCH_DATA_DIR) + "/robots/" +
                                                    robot + "/robot.yaml");
  const auto urdf = sail::robots::LoadUrdf(d.urdf_path);
  const sail::robots::RobotModel model(urdf, d.base_link, d.ee_link);
  sail::server::PhysicsWorld world(sail::server::PhysicsConfig{
      0.001, static_cast<int>(state.range(0)), {0, 0, -sail::kStandardGravity_m_s2}});
  sail::server::UrdfMultibody arm(urdf, world.world());
  Eigen::VectorXd q = Eigen::VectorXd::Zero(arm.num_joints());
  q.head(model.dof()) = d.home_q_rad;
  arm.SetJointPositions(q);
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(arm.num_joints());
  for (auto _ : state) {
    tau.head(model.dof()) = model.GravityTorques(arm.JointPositions().head(model.dof()));
    arm.AddJointTorques(tau);
    world.Step();
  }
  state.counters["sim_s_per_wall_s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * 0.001, benchmark::Counter::kIsRate);
}

BENCHMARK_CAPTURE(BM_ArmStep, franka_panda, "franka_panda")
    ->Arg(10)
    ->Arg(50)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ArmStep, ur5e, "ur5e")->Arg(10)->Arg(50)->Unit(benchmark::kMicrosecond);

}  // namespace
