// SimWorld: the shipped worlds build, rest quietly, reset deterministically
// from a seed, hold robots in safe stop, clamp torques, and let a gripper
// grasp and lift a cube.
#include "sail/server/sim_world.h"

#include <gtest/gtest.h>

#include "sail/common/check.h"

namespace sail::server {
namespace {

const std::string kData = SAIL_TEST_DATA_DIR;

worlds::WorldSpec World(const std::string& name) {
  return worlds::LoadWorldSpec(kData + "/worlds/" + name + ".yaml");
}

// A physics world that fails to build (the loader refuses these settings,
// but a program can still fill a WorldSpec by hand) throws with the reason,
// and the partly built scene is torn down without touching it.
TEST(SimWorld, AWorldWhosePhysicsCannotBeBuiltThrowsInsteadOfCrashing) {
  worlds::WorldSpec spec = World("lift");
  spec.physics.solver_iterations = 0;
  try {
    SimWorld world(spec);
    ADD_FAILURE() << "a world with 0 solver iterations was built";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("solver_iterations must be positive"), std::string::npos)
        << e.what();
  }
}

TEST(SimWorld, ACameraOnALinkTheRobotLacksIsRefusedAtLoad) {
  worlds::WorldSpec spec = World("franka_table");
  ASSERT_FALSE(spec.cameras.empty());
  worlds::CameraSpec* wrist = nullptr;
  for (auto& c : spec.cameras)
    if (!c.attach_robot.empty()) wrist = &c;
  ASSERT_NE(wrist, nullptr) << "franka_table has a wrist camera";
  wrist->attach_link = "panda_elbow_of_nowhere";
  try {
    SimWorld world(spec);
    ADD_FAILURE() << "a camera on a missing link was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("attaches to link 'panda_elbow_of_nowhere', which robot"),
              std::string::npos)
        << e.what();
  }
}

TEST(SimWorld, ShippedWorldsBuildAndRestQuietly) {
  for (const std::string name : {"franka_table", "dual_ur5_table", "mug_cleanup"}) {
    SimWorld w(World(name));
    std::vector<Eigen::Vector3d> start;
    for (int i = 0; i < w.num_objects(); ++i) start.push_back(w.object_state(i).pose.translation());
    std::vector<Eigen::VectorXd> q0;
    for (int r = 0; r < w.num_robots(); ++r) q0.push_back(w.robot(r).State().q_rad);
    for (int k = 0; k < 1000; ++k) w.Step();
    EXPECT_EQ(w.tick(), 1000);
    for (int i = 0; i < w.num_objects(); ++i) {
      const ObjectState s = w.object_state(i);
      EXPECT_LT((s.pose.translation() - start[static_cast<size_t>(i)]).norm(), 0.005)
          << name << " " << s.name;
      EXPECT_LT(s.twist.head<3>().norm(), 0.01) << name << " " << s.name;
    }
    // No command yet: every robot holds itself in safe stop.
    for (int r = 0; r < w.num_robots(); ++r) {
      EXPECT_TRUE(w.robot(r).State().safe_stop);
      EXPECT_LT((w.robot(r).State().q_rad - q0[static_cast<size_t>(r)]).cwiseAbs().maxCoeff(), 0.01)
          << name;
    }
  }
}

// Gravity compensation from the model plus a deterministic torque wiggle,
// recorded as one hash per tick.
std::vector<uint64_t> Rollout(SimWorld* w, uint64_t seed, int ticks) {
  w->Reset(seed);
  std::vector<uint64_t> hashes;
  for (int k = 0; k < ticks; ++k) {
    for (int r = 0; r < w->num_robots(); ++r) {
      SimRobot& robot = w->robot(r);
      RobotCommand c;
      c.tau_nm = robot.model().GravityTorques(robot.State().q_rad);
      c.tau_nm[0] += 2.0 * std::sin(0.01 * k);
      c.gripper.width_m = 0.02;
      EXPECT_TRUE(robot.SetCommand(c).accepted);
    }
    w->Step();
    hashes.push_back(w->StateHash());
  }
  return hashes;
}

TEST(SimWorld, LockstepRolloutsArePureFunctionsOfSeedAndCommands) {
  SimWorld a(World("franka_table")), b(World("franka_table"));
  const auto first = Rollout(&a, 5, 300);
  EXPECT_EQ(first, Rollout(&b, 5, 300));  // another instance
  EXPECT_EQ(first, Rollout(&a, 5, 300));  // the same instance after a reset
  EXPECT_NE(first, Rollout(&a, 6, 300));
}

TEST(SimWorld, SeedsRandomiseObjectsWithinTheirRanges) {
  SimWorld w(World("franka_table"));
  const auto& spec = w.spec();
  const int red = w.ObjectIndex("cube_red");
  w.Reset(1);
  const Eigen::Vector3d p1 = w.object_state(red).pose.translation();
  w.Reset(2);
  const Eigen::Vector3d p2 = w.object_state(red).pose.translation();
  EXPECT_GT((p1 - p2).norm(), 1e-4);
  for (uint64_t seed = 0; seed < 20; ++seed) {
    w.Reset(seed);
    const auto& o = spec.objects[static_cast<size_t>(red)];
    const Eigen::Vector3d d = w.object_state(red).pose.translation() - o.pose.translation();
    EXPECT_GE(d.x(), o.randomize.x_m.min);
    EXPECT_LE(d.x(), o.randomize.x_m.max);
    EXPECT_GE(d.y(), o.randomize.y_m.min);
    EXPECT_LE(d.y(), o.randomize.y_m.max);
  }
}

TEST(SimWorld, TorquesBeyondLimitsAreClampedAndReported) {
  SimWorld w(World("franka_table"));
  SimRobot& robot = w.robot(0);
  RobotCommand c;
  c.tau_nm = Eigen::VectorXd::Zero(7);
  c.tau_nm[0] = 500.0;
  c.tau_nm[6] = -50.0;
  const CommandCheck check = robot.SetCommand(c);
  EXPECT_TRUE(check.accepted);
  EXPECT_EQ(check.clamped_joints, 2);
  w.Step();
  EXPECT_DOUBLE_EQ(robot.State().tau_nm[0], 87.0);
  EXPECT_DOUBLE_EQ(robot.State().tau_nm[6], -12.0);
}

// Gravity comes from the world file: the physics applies it and the robot
// models' gravity torques use it, seen from each base.
TEST(SimWorld, TheWorldFilesGravityActsOnThePhysicsAndTheRobotModels) {
  worlds::WorldSpec spec = World("dual_ur5_table");
  spec.physics.gravity_m_s2 = Eigen::Vector3d(0.0, 0.0, -3.71);
  const SimWorld mars(spec);
  for (int i = 0; i < mars.num_robots(); ++i)
    EXPECT_TRUE(mars.robot(i).model().gravity().isApprox(
        worlds::GravityInBase(spec, spec.robots[static_cast<size_t>(i)])))
        << mars.robot(i).model().gravity().transpose();
  // An arm commanded zero torque for 0.2 s stays put without gravity and sags with it.
  auto sag_rad = [](const Eigen::Vector3d& gravity_m_s2) {
    worlds::WorldSpec s = World("franka_table");
    s.physics.gravity_m_s2 = gravity_m_s2;
    SimWorld w(s);
    const Eigen::VectorXd q0 = w.robot(0).State().q_rad;
    RobotCommand c;
    c.tau_nm = Eigen::VectorXd::Zero(q0.size());
    c.gripper.width_m = 0.08;
    for (int k = 0; k < 200; ++k) {
      EXPECT_TRUE(w.robot(0).SetCommand(c).accepted);
      w.Step();
    }
    return (w.robot(0).State().q_rad - q0).norm();
  };
  EXPECT_LT(sag_rad(Eigen::Vector3d::Zero()), 1e-3);
  EXPECT_GT(sag_rad(Eigen::Vector3d(0.0, 0.0, -kStandardGravity_m_s2)), 1e-2);
}

TEST(SimWorld, BadCommandsAreRejectedAndKeepTheRobotSafe) {
  SimWorld w(World("franka_table"));
  SimRobot& robot = w.robot(0);
  RobotCommand c;
  c.tau_nm = Eigen::VectorXd::Zero(6);
  EXPECT_FALSE(robot.SetCommand(c).accepted);
  EXPECT_NE(robot.SetCommand(c).reason.find("6 values"), std::string::npos);
  c.tau_nm = Eigen::VectorXd::Zero(7);
  c.tau_nm[3] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(robot.SetCommand(c).reason, "torque vector contains NaN or inf");
  EXPECT_TRUE(robot.State().safe_stop);
  EXPECT_THROW(w.RobotIndex("kuka"), Error);
}

TEST(SimWorld, SafeStopBringsAMovingArmToRest) {
  SimWorld w(World("franka_table"));
  SimRobot& robot = w.robot(0);
  RobotCommand c;
  c.tau_nm = robot.model().GravityTorques(robot.State().q_rad);
  c.tau_nm[0] += 20.0;  // spin joint 1 up
  robot.SetCommand(c);
  for (int k = 0; k < 200; ++k) w.Step();
  EXPECT_GT(std::abs(robot.State().qd_rad_s[0]), 0.3);
  robot.EngageSafeStop();
  for (int k = 0; k < 500; ++k) w.Step();
  EXPECT_LT(robot.State().qd_rad_s.norm(), 0.01);
}

// Task-space impedance (J^T) with gravity compensation: enough to script a
// pick for the test, independent of the controllers issue.
Eigen::VectorXd Impedance(const SimRobot& robot, const Eigen::Vector3d& target,
                          const Eigen::Matrix3d& target_rot) {
  const RobotState s = robot.State();
  const auto& m = robot.model();
  const Eigen::Isometry3d base = s.ee_pose * m.TipPose(s.q_rad).inverse();
  Eigen::Matrix<double, 6, 1> wrench;
  const Eigen::AngleAxisd err(target_rot * s.ee_pose.linear().transpose());
  wrench.head<3>() = 800.0 * (target - s.ee_pose.translation()) - 60.0 * s.ee_twist.head<3>();
  wrench.tail<3>() = 60.0 * err.angle() * err.axis() - 6.0 * s.ee_twist.tail<3>();
  Eigen::Matrix<double, 6, 1> wrench_base;
  wrench_base.head<3>() = base.linear().transpose() * wrench.head<3>();
  wrench_base.tail<3>() = base.linear().transpose() * wrench.tail<3>();
  return m.GravityTorques(s.q_rad) + m.TipJacobian(s.q_rad).transpose() * wrench_base -
         0.5 * s.qd_rad_s;
}

// A scripted top-down grasp of `cube`, lifted 20 cm (6.5 s).
void GraspAndLift(SimWorld* w, int cube) {
  SimRobot& robot = w->robot(0);
  const Eigen::Isometry3d cube0 = w->object_state(cube).pose;
  // Tool pointing down, fingers across the cube's faces.
  const double yaw = std::atan2(cube0.linear()(1, 0), cube0.linear()(0, 0));
  const Eigen::Matrix3d down = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()))
                                   .toRotationMatrix();
  const Eigen::Vector3d above = cube0.translation() + Eigen::Vector3d(0, 0, 0.12);
  const Eigen::Vector3d at = cube0.translation() + Eigen::Vector3d(0, 0, 0.005);
  struct Phase {
    double until_s;
    Eigen::Vector3d target;
    double width_m;
  };
  const std::vector<Phase> phases = {{2.0, above, 0.08},
                                     {3.5, at, 0.08},
                                     {4.5, at, 0.0},
                                     {6.5, above + Eigen::Vector3d(0, 0, 0.08), 0.0}};
  size_t phase = 0;
  while (w->time_s() < phases.back().until_s) {
    if (w->time_s() >= phases[phase].until_s) ++phase;
    // The target moves smoothly from the previous phase's.
    const Eigen::Vector3d from =
        phase == 0 ? robot.State().ee_pose.translation() : phases[phase - 1].target;
    const double t0 = phase == 0 ? 0.0 : phases[phase - 1].until_s;
    const double a = std::clamp((w->time_s() - t0) / 0.8, 0.0, 1.0);
    RobotCommand c;
    c.tau_nm = Impedance(robot, from + (phases[phase].target - from) * (a * a * (3 - 2 * a)), down);
    c.gripper = {phases[phase].width_m, 0.1, 40.0};
    ASSERT_TRUE(robot.SetCommand(c).accepted);
    w->Step();
  }
}

TEST(SimWorld, GripperGraspsAndLiftsACube) {
  SimWorld w(World("franka_table"));
  w.Reset(3);
  const SimRobot& robot = w.robot(0);
  const int cube = w.ObjectIndex("cube_red");
  const Eigen::Isometry3d cube0 = w.object_state(cube).pose;
  GraspAndLift(&w, cube);
  const Eigen::Vector3d cube_now = w.object_state(cube).pose.translation();
  const Eigen::Vector3d tcp = robot.State().ee_pose.translation();
  EXPECT_GT(cube_now.z() - cube0.translation().z(), 0.15) << "cube not lifted";
  EXPECT_LT((cube_now - tcp).norm(), 0.03) << "cube not in the gripper";
  EXPECT_NEAR(robot.State().gripper_width_m, 0.05, 0.005) << "fingers not on the cube's faces";
  EXPECT_TRUE(w.status().success) << "lift task not judged successful";
}

// `released` sees the fingers: a cube lifted in the gripper is not released,
// one nobody touches is.
TEST(SimWorld, AGraspedObjectIsNotReleased) {
  worlds::WorldSpec spec = World("franka_table");
  worlds::ConditionSpec lifted, released;
  lifted.kind = worlds::ConditionKind::kLifted;
  lifted.objects = {"cube_red"};
  lifted.height_m = 0.1;
  released.kind = worlds::ConditionKind::kReleased;
  released.objects = {"cube_red"};
  spec.success.all = {lifted, released};
  spec.success.hold_s = 0.3;
  SimWorld w(spec);
  w.Reset(3);
  GraspAndLift(&w, w.ObjectIndex("cube_red"));
  EXPECT_GT(w.object_state(w.ObjectIndex("cube_red")).pose.translation().z(), 0.15);
  EXPECT_FALSE(w.status().success) << "a cube held in the fingers counted as released";

  spec.success.all = {released};
  SimWorld idle(spec);
  idle.Reset(3);
  while (idle.time_s() < 0.5 && !idle.status().success) idle.Step();
  EXPECT_TRUE(idle.status().success) << "an untouched cube did not count as released";
}

}  // namespace
}  // namespace sail::server

namespace sail::server {
namespace {

TEST(SimWorld, JointPositionLimitsHoldAgainstFullTorque) {
  SimWorld w(World("franka_table"));
  SimRobot& robot = w.robot(0);
  const double upper = robot.model().limits().upper_rad[3];  // elbow: -0.0698 rad
  RobotCommand c;
  for (int k = 0; k < 1500; ++k) {
    c.tau_nm = robot.model().GravityTorques(robot.State().q_rad);
    c.tau_nm[3] = 87.0;  // drive the elbow open, into its upper limit
    robot.SetCommand(c);
    w.Step();
  }
  EXPECT_LT(robot.State().q_rad[3], upper + 0.01);
  EXPECT_GT(robot.State().q_rad[3], upper - 0.2) << "the elbow never reached its limit";
}

TEST(SimWorld, TheTimeLimitEndsTheEpisode) {
  auto spec = World("franka_table");
  spec.t_max_s = 0.05;
  SimWorld w(spec);
  for (int k = 0; k < 49; ++k) w.Step();
  EXPECT_FALSE(w.status().timed_out);
  w.Step();
  EXPECT_TRUE(w.status().timed_out);
  EXPECT_FALSE(w.status().success);
  EXPECT_TRUE(w.status().done());
}

TEST(SimWorld, UnknownRobotsAndBadInitialConfigurationsAreNamed) {
  auto spec = World("franka_table");
  spec.robots[0].robot = "kuka";
  EXPECT_THROW(SimWorld w(spec), Error);
  spec = World("franka_table");
  spec.robots[0].initial_q_rad = Eigen::VectorXd::Constant(7, 3.0);  // beyond joint 1's 2.8973 rad
  try {
    SimWorld w(spec);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("initial q[0] = 3 is outside"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace sail::server

namespace sail::server {
namespace {

// The seed's draws are in a fixed order: Lift's cube and Folding Cloth's
// cloth land, for seed 3, where they always have (the datasets and the
// evaluation scenarios of every shipped policy were drawn so), whichever
// order a compiler evaluates function arguments in.
TEST(SimWorld, ASeedPlacesTheSceneWhereItAlwaysHas) {
  SimWorld lift(World("lift"));
  lift.Reset(3);
  const Eigen::Vector3d cube = lift.object_state(0).pose.translation();
  EXPECT_NEAR(cube.x(), 0.51082895258735783, 1e-12);
  EXPECT_NEAR(cube.y(), -0.060847249047767643, 1e-12);
  EXPECT_NEAR(cube.z(), 0.025, 1e-12);
  SimWorld cloth(World("folding_cloth"));
  cloth.Reset(3);
  const Eigen::Vector3d c00 = cloth.ClothCorners()[0].position_m;
  EXPECT_NEAR(c00.x(), 0.33725683708509491, 1e-12);
  EXPECT_NEAR(c00.y(), -0.15178962995212303, 1e-12);
}

}  // namespace
}  // namespace sail::server
