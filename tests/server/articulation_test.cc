// Articulated fixtures (worlds::ArticulationSpec) in a SimWorld: Mug
// Cleanup's drawer starts where its seed puts it, stays where it is left
// (joint friction), slides when pushed harder than its friction and stops
// at its limits, its frame follows its joint, and a rollout with it is a
// pure function of the seed; a hinged door (a revolute joint) swings
// under its weight past its friction and stops at its limit; and Baking's
// oven door starts where its seed swings it and rolls out deterministically.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "../temp_path.h"
#include "idle_hashes.h"
#include "sail/common/check.h"
#include "sail/server/sim_world.h"

namespace sail::server {
namespace {

const std::string kData = SAIL_TEST_DATA_DIR;

worlds::WorldSpec MugCleanup() { return worlds::LoadWorldSpec(kData + "/worlds/mug_cleanup.yaml"); }

double Drawer(const SimWorld& w) { return w.articulation_state(0).q[0]; }

TEST(Articulation, TheDrawerStartsWhereItsSeedPutsItAndItsFrameFollowsItsSlide) {
  SimWorld w(MugCleanup());
  ASSERT_EQ(w.num_articulations(), 1);
  const ArticulationState s = w.articulation_state(0);
  EXPECT_EQ(s.name, "cabinet");
  EXPECT_EQ(s.joint_names, std::vector<std::string>{"drawer_slide"});
  std::vector<double> starts;
  for (uint64_t seed = 0; seed < 10; ++seed) {
    w.Reset(seed);
    const double q = Drawer(w);
    EXPECT_GE(q, 0.0);
    EXPECT_LE(q, 0.02);
    starts.push_back(q);
    // The drawer's frame: the joint's origin moved by q along the cabinet's -x.
    const Eigen::Isometry3d expected =
        w.spec().articulations[0].base_pose * Eigen::Translation3d(-q, 0.0, 0.0225);
    EXPECT_LT((w.ArticulationLinkPose(0, "drawer").matrix() - expected.matrix()).norm(), 1e-9);
  }
  EXPECT_NE(starts.front(), starts.back());
  try {
    w.ArticulationLinkPose(0, "door");
    ADD_FAILURE() << "a link the cabinet lacks was found";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("links: cabinet drawer"), std::string::npos) << e.what();
  }
}

// Steps `ticks` with no robot command (the arm holds itself in safe stop).
void StepIdle(SimWorld* w, int ticks) {
  for (int k = 0; k < ticks; ++k) w->Step();
}

// Gravity tilted along the drawer's slide pulls it with m g_x: below its
// 1.5 N friction it stays, above it slides to the end of its travel.
TEST(Articulation, TheDrawerStaysBelowItsFrictionSlidesAboveItAndStopsAtItsLimits) {
  const double mass_kg = 0.6, friction_n = 1.5;
  auto tilted = [&](double pull_n) {
    worlds::WorldSpec spec = MugCleanup();
    spec.physics.gravity_m_s2.x() = -pull_n / mass_kg;  // -x opens the drawer
    return spec;
  };
  {
    SimWorld w(tilted(0.6 * friction_n));
    const double q0 = Drawer(w);
    StepIdle(&w, 1500);
    EXPECT_NEAR(Drawer(w), q0, 1e-4) << "a pull below the friction moved the drawer";
  }
  {
    SimWorld w(tilted(3.0 * friction_n));
    StepIdle(&w, 3000);
    EXPECT_NEAR(Drawer(w), 0.22, 0.003) << "pulled open, it stops at its upper limit";
    EXPECT_LT(std::abs(w.articulation_state(0).qd[0]), 0.01);
  }
  {
    SimWorld w(tilted(-3.0 * friction_n));
    w.Reset(3);
    StepIdle(&w, 3000);
    EXPECT_NEAR(Drawer(w), 0.0, 0.003) << "pushed shut, it stops at its lower limit";
  }
}

TEST(Articulation, ARolloutWithADrawerIsAPureFunctionOfTheSeed) {
  worlds::WorldSpec spec = MugCleanup();
  spec.physics.gravity_m_s2.x() = -6.0;  // the drawer moves, so its state matters
  SimWorld a(spec), b(spec);
  const auto first = IdleHashes(&a, 7, 400);
  EXPECT_EQ(first, IdleHashes(&b, 7, 400));
  EXPECT_EQ(first, IdleHashes(&a, 7, 400));
  EXPECT_NE(first, IdleHashes(&a, 8, 400));
}

// The drawer's draws come after every object's: a world with the cabinet
// places the mug of a seed where the same world without it does.
TEST(Articulation, AddingAnArticulationMovesNoObjectOfASeed) {
  worlds::WorldSpec with = MugCleanup(), without = MugCleanup();
  without.articulations.clear();
  without.success = {};
  SimWorld a(with), b(without);
  for (uint64_t seed : {0u, 11u, 42u}) {
    a.Reset(seed);
    b.Reset(seed);
    EXPECT_EQ(a.object_state(0).pose.matrix(), b.object_state(0).pose.matrix()) << seed;
  }
}

// An oven's door on a hinge along its bottom edge (a revolute joint about
// -y: q = 0 closed and upright, q > 0 open towards -x, limits [0, 1.5] rad),
// 1 kg with its centre 11 cm above the hinge, so gravity turns it open with
// 1.08 sin(q) N m, against Coulomb friction `friction_n_m`. Written to a
// file of this test process; the frame stands 0.5 m in front of the arm.
worlds::WorldSpec HingedDoor(double friction_n_m, double initial_rad) {
  const std::string urdf = sail::testing::TempPath("hinged_door.urdf");
  std::ofstream(urdf) << R"(<?xml version="1.0"?>
<robot name="hinged_door">
  <link name="frame">
    <inertial><mass value="5.0"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
    <visual><origin xyz="0.1 0 0.01"/><geometry><box size="0.2 0.34 0.02"/></geometry></visual>
    <collision><origin xyz="0.1 0 0.01"/><geometry><box size="0.2 0.34 0.02"/></geometry></collision>
  </link>
  <joint name="door_hinge" type="revolute">
    <parent link="frame"/>
    <child link="door"/>
    <origin xyz="0 0 0.03"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="1.5" effort="100" velocity="3.0"/>
    <dynamics damping="0.05" friction=")" +
                             std::to_string(friction_n_m) + R"("/>
  </joint>
  <link name="door">
    <inertial><origin xyz="0 0 0.11"/><mass value="1.0"/><inertia ixx="0.005" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.008"/></inertial>
    <visual><origin xyz="-0.01 0 0.11"/><geometry><box size="0.02 0.3 0.22"/></geometry></visual>
    <collision><origin xyz="-0.01 0 0.11"/><geometry><box size="0.02 0.3 0.22"/></geometry></collision>
  </link>
</robot>
)";
  worlds::WorldSpec spec = worlds::LoadWorldSpec(kData + "/worlds/franka_table.yaml");
  spec.objects.clear();
  spec.success = {};
  worlds::ArticulationSpec oven;
  oven.name = "oven";
  oven.urdf_path = urdf;
  oven.base_pose = Eigen::Isometry3d(Eigen::Translation3d(0.75, 0.0, 0.0));
  worlds::ArticulationJointSpec hinge;
  hinge.joint = "door_hinge";
  hinge.initial = initial_rad;
  oven.joints = {hinge};
  spec.articulations = {oven};
  return spec;
}

double Hinge(const SimWorld& w) { return w.articulation_state(0).q[0]; }

TEST(Articulation, AHingedDoorSwingsOpenPastItsFrictionAndStopsAtItsLimit) {
  // At 0.3 rad gravity turns it with 0.32 N m.
  {
    SimWorld w(HingedDoor(0.6, 0.3));
    ASSERT_EQ(w.articulation_state(0).joint_names, std::vector<std::string>{"door_hinge"});
    StepIdle(&w, 1500);
    EXPECT_NEAR(Hinge(w), 0.3, 1e-3) << "held by a friction above its weight's torque";
  }
  {
    SimWorld w(HingedDoor(0.1, 0.3));
    StepIdle(&w, 3000);
    EXPECT_NEAR(Hinge(w), 1.5, 0.01) << "past its friction it falls open to its limit";
    EXPECT_LT(std::abs(w.articulation_state(0).qd[0]), 0.01);
    // Its frame turned with it: the door's top edge now points towards -x.
    const Eigen::Vector3d up = w.ArticulationLinkPose(0, "door").linear().col(2);
    EXPECT_NEAR(up.x(), -std::sin(1.5), 0.02);
    EXPECT_NEAR(up.z(), std::cos(1.5), 0.02);
  }
  // Started closed it stays closed: upright, gravity has no torque.
  SimWorld w(HingedDoor(0.1, 0.0));
  StepIdle(&w, 1500);
  EXPECT_NEAR(Hinge(w), 0.0, 1e-3);
}

// Baking's oven: the door starts where its seed swings it (1.45 to 1.70 rad
// open), its frame turned about the vertical hinge by q; with gravity tilted
// across the open door the door swings shut (a vertical hinge feels none
// upright), and that rollout is a pure function of the seed.
worlds::WorldSpec Baking() { return worlds::LoadWorldSpec(kData + "/worlds/baking.yaml"); }

TEST(Articulation, TheOvenDoorStartsWhereItsSeedSwingsItAndARolloutWithItIsAPureFunctionOfTheSeed) {
  SimWorld w(Baking());
  ASSERT_EQ(w.articulation_state(0).joint_names, std::vector<std::string>{"door_hinge"});
  std::vector<double> starts;
  for (uint64_t seed = 0; seed < 10; ++seed) {
    w.Reset(seed);
    const double q = Hinge(w);
    EXPECT_GE(q, 1.45);
    EXPECT_LE(q, 1.70);
    starts.push_back(q);
    const Eigen::Isometry3d expected = w.spec().articulations[0].base_pose *
                                       Eigen::Translation3d(-0.18, -0.17, 0.0) *
                                       Eigen::AngleAxisd(q, Eigen::Vector3d::UnitZ());
    EXPECT_LT((w.ArticulationLinkPose(0, "door").matrix() - expected.matrix()).norm(), 1e-9);
  }
  EXPECT_NE(starts.front(), starts.back());
  worlds::WorldSpec tilted = Baking();
  tilted.physics.gravity_m_s2.y() = 4.0;  // across the open door: 1.4 N m, over its 0.3
  SimWorld a(tilted), b(tilted);
  a.Reset(5);
  const double open = Hinge(a);
  StepIdle(&a, 400);
  EXPECT_LT(Hinge(a), open - 0.01) << "the tilt swings the door";
  const auto first = IdleHashes(&a, 7, 400);
  EXPECT_EQ(first, IdleHashes(&b, 7, 400));
  EXPECT_EQ(first, IdleHashes(&a, 7, 400));
  EXPECT_NE(first, IdleHashes(&a, 8, 400));
}

}  // namespace
}  // namespace sail::server
