// Physics step cost of the shipped worlds with an in-process lockstep client
// (gravity compensation from the robot model, computed every tick), the
// share of it an articulated fixture takes (Mug Cleanup with and without its
// cabinet, Baking with and without its oven), deformable worlds (Folding
// Cloth; Pack Chicken with and without its soft breasts), a board whose
// marks are being wiped (Wiping Board with the eraser pressed on the line),
// and the parts of a tick that are not stepSimulation.
#include <benchmark/benchmark.h>

#include "sail/server/sim_world.h"

namespace {

using sail::server::RobotCommand;
using sail::server::SimWorld;

// `without_articulations`: the world's articulated fixtures removed (and
// the success conditions that read them), to price them.
SimWorld MakeWorld(const std::string& name, int solver_iterations,
                   bool without_articulations = false) {
  auto spec =
      sail::worlds::LoadWorldSpec(std::string(SAIL_BENCH_DATA_DIR) + "/worlds/" + name + ".yaml");
  if (solver_iterations > 0) spec.physics.solver_iterations = solver_iterations;
  if (without_articulations) {
    spec.articulations.clear();
    spec.success = {};
  }
  return SimWorld(spec);
}

// One tick as a lockstep client sees it: read state, compute g(q), command, step.
void LockstepTicks(benchmark::State& state, SimWorld& w) {
  RobotCommand c;
  for (auto _ : state) {
    for (int r = 0; r < w.num_robots(); ++r) {
      auto& robot = w.robot(r);
      c.tau_nm = robot.model().GravityTorques(robot.State().q_rad);
      c.gripper.width_m = 0.08;
      robot.SetCommand(c);
    }
    w.Step();
  }
  state.counters["real_time_factor"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * w.dt_s(), benchmark::Counter::kIsRate);
}

void BM_LockstepInProcess(benchmark::State& state, const char* world_name) {
  SimWorld w = MakeWorld(world_name, static_cast<int>(state.range(0)));
  LockstepTicks(state, w);
}

void BM_LockstepWithoutArticulations(benchmark::State& state, const char* world_name) {
  SimWorld w = MakeWorld(world_name, 0, /*without_articulations=*/true);
  LockstepTicks(state, w);
}

// The world with its soft objects removed (and its success conditions):
// the rigid share of a soft world's tick, and what is left is the
// deformable world's (its soft bodies, their contacts, its solver).
void BM_LockstepWithoutSoftObjects(benchmark::State& state, const char* world_name) {
  auto spec = sail::worlds::LoadWorldSpec(std::string(SAIL_BENCH_DATA_DIR) + "/worlds/" +
                                          world_name + ".yaml");
  std::vector<sail::worlds::ObjectSpec> rigid;
  for (const auto& o : spec.objects)
    if (!o.soft) rigid.push_back(o);
  spec.objects = rigid;
  spec.success = {};
  SimWorld w(spec);
  LockstepTicks(state, w);
}

// Wiping Board with the eraser standing on the line's middle, heavy enough
// (0.5 kg, 4.9 N) that every tick tests the line's cells under it.
void BM_LockstepWhileWiping(benchmark::State& state) {
  auto spec =
      sail::worlds::LoadWorldSpec(std::string(SAIL_BENCH_DATA_DIR) + "/worlds/wiping_board.yaml");
  sail::worlds::MarkSpec& line = spec.marks.at(0);
  line.x_m = line.y_m = line.yaw_rad = sail::worlds::Range{};
  sail::worlds::ObjectSpec& eraser = spec.objects.at(0);
  eraser.randomize = sail::worlds::RandomizationSpec{};
  eraser.mass_kg = 0.5;
  const Eigen::Vector2d middle = (line.start_m + line.end_m) / 2;
  eraser.pose = Eigen::Isometry3d(Eigen::Translation3d(middle.x(), middle.y(), 0.027));
  spec.success = {};
  SimWorld w(spec);
  LockstepTicks(state, w);
  state.counters["cells_left"] = w.mark_state(0).remaining;
}

// The server-side work per tick besides physics: building every state.
void BM_StateReadout(benchmark::State& state, const char* world_name) {
  SimWorld w = MakeWorld(world_name, 0);
  for (auto _ : state) {
    for (int r = 0; r < w.num_robots(); ++r) benchmark::DoNotOptimize(w.robot(r).State());
    for (int i = 0; i < w.num_objects(); ++i) benchmark::DoNotOptimize(w.object_state(i));
    for (int a = 0; a < w.num_articulations(); ++a)
      benchmark::DoNotOptimize(w.articulation_state(a));
  }
}

BENCHMARK_CAPTURE(BM_LockstepInProcess, franka_table, "franka_table")
    ->Arg(0)
    ->Arg(20)
    ->Arg(10)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_LockstepInProcess, dual_ur5_table, "dual_ur5_table")
    ->Arg(0)
    ->Arg(20)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_LockstepInProcess, mug_cleanup, "mug_cleanup")
    ->Arg(0)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_LockstepWithoutArticulations, mug_cleanup, "mug_cleanup")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_LockstepInProcess, baking, "baking")->Arg(0)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_LockstepWithoutArticulations, baking, "baking")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_LockstepInProcess, folding_cloth, "folding_cloth")
    ->Arg(0)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_LockstepInProcess, pack_chicken, "pack_chicken")
    ->Arg(0)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_LockstepWithoutSoftObjects, pack_chicken, "pack_chicken")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_LockstepInProcess, wiping_board, "wiping_board")
    ->Arg(0)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LockstepWhileWiping)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_StateReadout, franka_table, "franka_table")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_StateReadout, dual_ur5_table, "dual_ur5_table")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_StateReadout, mug_cleanup, "mug_cleanup")->Unit(benchmark::kMicrosecond);

}  // namespace
