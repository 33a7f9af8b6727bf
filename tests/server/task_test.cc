// Task success predicates of the shipped task worlds: true for a
// hand-constructed success state held long enough, false for near-misses.
#include "sail/server/task.h"

#include <gtest/gtest.h>

#include "sail/common/check.h"

namespace sail::server {
namespace {

const std::string kData = SAIL_TEST_DATA_DIR;

// A world's nominal object poses, objects at rest.
struct Scene {
  worlds::WorldSpec spec;
  TaskView view;
  explicit Scene(const std::string& world)
      : spec(worlds::LoadWorldSpec(kData + "/worlds/" + world + ".yaml")) {
    for (const auto& o : spec.objects) {
      view.object_poses.push_back(o.pose);
      view.object_velocities_m_s.push_back(Eigen::Vector3d::Zero());
    }
    view.touched_by_robot.assign(spec.objects.size(), false);  // nobody touches anything
  }
  int Index(const std::string& name) const {
    for (size_t i = 0; i < spec.objects.size(); ++i)
      if (spec.objects[i].name == name) return static_cast<int>(i);
    throw std::runtime_error("no object " + name);
  }
  Eigen::Isometry3d& Pose(const std::string& name) {
    return view.object_poses[static_cast<size_t>(Index(name))];
  }
  void Place(const std::string& name, const Eigen::Vector3d& p) { Pose(name).translation() = p; }
  void Move(const std::string& name, const Eigen::Vector3d& v) {
    view.object_velocities_m_s[static_cast<size_t>(Index(name))] = v;
  }
};

// Runs the predicate from `initial` with `now` held for `hold_s` seconds (1 ms ticks).
bool HoldsFor(const Scene& initial, const Scene& now, double hold_s) {
  auto p = MakeSuccessPredicate(initial.spec);
  p->Reset(initial.view);
  bool success = false;
  for (int k = 0; k < static_cast<int>(hold_s * 1000 + 0.5); ++k)
    success = p->Update(now.view, 0.001);
  return success;
}

TEST(Task, Lift) {
  Scene start("lift"), s("lift");
  s.Place("cube", start.Pose("cube").translation() + Eigen::Vector3d(0, 0, 0.12));
  EXPECT_TRUE(HoldsFor(start, s, 0.31));
  EXPECT_FALSE(HoldsFor(start, s, 0.2)) << "not held long enough";
  s.Place("cube", start.Pose("cube").translation() + Eigen::Vector3d(0, 0, 0.09));
  EXPECT_FALSE(HoldsFor(start, s, 1.0)) << "9 cm is below the 10 cm lift";
}

TEST(Task, Stack) {
  Scene start("stack"), s("stack");
  const Eigen::Vector3d b = start.Pose("cube_b").translation();
  s.Place("cube_a", b + Eigen::Vector3d(0.01, 0.0, 0.0525));
  EXPECT_TRUE(HoldsFor(start, s, 0.6));
  s.Place("cube_a", b + Eigen::Vector3d(0.04, 0.0, 0.0525));
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "hanging off the edge";
  s.Place("cube_a", b + Eigen::Vector3d(0.0, 0.0, 0.15));
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "held above, not resting on it";
  s.Place("cube_a", b + Eigen::Vector3d(0.0, 0.0, 0.0525));
  s.Move("cube_a", Eigen::Vector3d(0.1, 0, 0));
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "still sliding";
}

// Stack also needs cube_a let go: touched by a finger it does not count.
TEST(Task, StackNeedsTheCubeReleased) {
  Scene start("stack"), s("stack");
  const Eigen::Vector3d b = start.Pose("cube_b").translation();
  s.Place("cube_a", b + Eigen::Vector3d(0.0, 0.0, 0.0525));
  EXPECT_TRUE(HoldsFor(start, s, 0.6));
  s.view.touched_by_robot[static_cast<size_t>(s.Index("cube_a"))] = true;
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "still in the fingers";
  s.view.touched_by_robot.clear();
  EXPECT_THROW(HoldsFor(start, s, 0.6), Error) << "a view without contacts";
  EXPECT_TRUE(MakeSuccessPredicate(start.spec)->needs_contacts());
  EXPECT_FALSE(MakeSuccessPredicate(Scene("lift").spec)->needs_contacts());
}

// Mug Cleanup reads the drawer's frame and its slide: the view carries the
// drawer's pose for an opening q (its joint frame moved by q along -x).
struct MugCleanup : Scene {
  MugCleanup() : Scene("mug_cleanup") { SetDrawer(0.0); }
  void SetDrawer(double q) {
    const worlds::ArticulationSpec& cabinet = spec.articulations.at(0);
    view.joint_positions = {q};
    view.frame_poses = {cabinet.base_pose * Eigen::Translation3d(-q, 0.0, 0.0225)};
  }
  // A point given in the drawer's frame, in the world.
  Eigen::Vector3d InDrawer(const Eigen::Vector3d& p) const { return view.frame_poses[0] * p; }
};

TEST(Task, MugCleanupNeedsTheMugInsideTheClosedDrawer) {
  MugCleanup start;
  const auto reads = MakeSuccessPredicate(start.spec)->reads();
  EXPECT_EQ(reads.frames, std::vector<std::string>{"cabinet/drawer"});
  EXPECT_EQ(reads.joints, std::vector<std::string>{"cabinet/drawer_slide"});
  MugCleanup s;
  s.Place("mug", s.InDrawer(Eigen::Vector3d(-0.06, 0.02, 0.01)));  // on the drawer's floor
  EXPECT_TRUE(HoldsFor(start, s, 0.6));
  s.SetDrawer(-2e-8);  // pressed against its stop, the slide reads a hair below 0
  s.Place("mug", s.InDrawer(Eigen::Vector3d(-0.06, 0.02, 0.01)));
  EXPECT_TRUE(HoldsFor(start, s, 0.6)) << "a drawer pressed shut is closed";
  s.SetDrawer(0.012);
  s.Place("mug", s.InDrawer(Eigen::Vector3d(-0.06, 0.02, 0.01)));
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "the drawer 1.2 cm open is not closed";
  s.SetDrawer(0.15);
  s.Place("mug", s.InDrawer(Eigen::Vector3d(-0.06, 0.02, 0.01)));
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "the mug in the open drawer";
  s.SetDrawer(0.0);
  s.Place("mug", start.Pose("mug").translation());
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "the drawer closed, the mug still on the table";
  s.Place("mug", s.InDrawer(Eigen::Vector3d(-0.06, 0.02, 0.06)));
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "the mug above the drawer's floor (held or on top)";
  s.Place("mug", s.InDrawer(Eigen::Vector3d(-0.06, 0.02, 0.01)));
  s.Move("mug", Eigen::Vector3d(0.0, 0.1, 0.0));
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "the mug still sliding";
}

// Baking reads the oven's frame (its fixed base, where the rack is) and
// its door's hinge.
struct Baking : Scene {
  Baking() : Scene("baking") { SetDoor(1.5); }
  void SetDoor(double q) {
    view.joint_positions = {q};
    view.frame_poses = {spec.articulations.at(0).base_pose};
  }
  // A point given in the oven's frame, in the world.
  Eigen::Vector3d InOven(const Eigen::Vector3d& p) const { return view.frame_poses[0] * p; }
};

TEST(Task, BakingNeedsTheBowlOnTheRackAndTheDoorShut) {
  Baking start;
  const auto reads = MakeSuccessPredicate(start.spec)->reads();
  EXPECT_EQ(reads.frames, std::vector<std::string>{"oven/oven"});
  EXPECT_EQ(reads.joints, std::vector<std::string>{"oven/door_hinge"});
  const Eigen::Vector3d on_rack(-0.075, 0.01, 0.1001);  // 9.5 cm inside the opening
  Baking s;
  s.SetDoor(0.0);
  s.Place("bowl", s.InOven(on_rack));
  EXPECT_TRUE(HoldsFor(start, s, 0.6));
  s.SetDoor(0.03);
  EXPECT_TRUE(HoldsFor(start, s, 0.6)) << "1.7 degrees ajar seals";
  s.SetDoor(0.08);
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "4.6 degrees ajar is open";
  s.SetDoor(1.5);
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "the bowl on the rack, the door open";
  s.SetDoor(0.0);
  s.Place("bowl", start.Pose("bowl").translation());
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "the door shut on an empty oven";
  s.Place("bowl", s.InOven(Eigen::Vector3d(-0.075, 0.01, 0.03)));
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "the bowl on the chamber's floor, under the rack";
  s.Place("bowl", s.InOven(Eigen::Vector3d(-0.075, 0.01, 0.135)));
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "the bowl on its side, or held above the rack";
  s.Place("bowl", s.InOven(Eigen::Vector3d(-0.145, 0.01, 0.1001)));
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "the bowl hanging over the rack's front edge";
  s.Place("bowl", s.InOven(on_rack));
  s.Move("bowl", Eigen::Vector3d(0.1, 0.0, 0.0));
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "the bowl still sliding";
}

// Pack Chicken: both breasts lying flat in the container (their fitted
// centres), breast_b let go.
TEST(Task, PackChickenNeedsBothBreastsFlatInTheContainerAndLetGo) {
  Scene start("pack_chicken"), s("pack_chicken");
  const Eigen::Vector3d box = s.spec.scenery.at(1).pose.translation();
  ASSERT_EQ(s.spec.scenery.at(1).name, "container");
  const double flat_z = 0.006 + 0.0125;  // on the floor, half a breast's thickness up
  s.Place("breast_a", box + Eigen::Vector3d(0.0, 0.036, flat_z));
  s.Place("breast_b", box + Eigen::Vector3d(0.005, -0.036, flat_z));
  EXPECT_TRUE(HoldsFor(start, s, 0.6));
  s.view.touched_by_robot[static_cast<size_t>(s.Index("breast_b"))] = true;
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "breast_b still in the fingers";
  s.view.touched_by_robot.assign(2, false);
  s.Place("breast_b", box + Eigen::Vector3d(0.0, 0.036, flat_z + 0.022));
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "breast_b lying on breast_a";
  s.Place("breast_b", box + Eigen::Vector3d(0.0, -0.085, flat_z + 0.02));
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "breast_b draped over the wall";
  s.Place("breast_b", start.Pose("breast_b").translation());
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "breast_b still on the table";
  s.Place("breast_b", box + Eigen::Vector3d(0.005, -0.036, flat_z));
  s.Move("breast_a", Eigen::Vector3d(0.0, 0.1, 0.0));
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "breast_a still sliding";
}

// Folding Cloth reads four corners; folded when both pairs are within 4 cm,
// the corners still and the cloth let go.
TEST(Task, FoldingClothNeedsBothPairsOfCornersTogether) {
  Scene start("folding_cloth");
  const auto reads = MakeSuccessPredicate(start.spec)->reads();
  ASSERT_EQ(reads.corners,
            (std::vector<std::string>{"cloth/c00", "cloth/c01", "cloth/c10", "cloth/c11"}));
  auto view = [&](const Eigen::Vector3d& c00, const Eigen::Vector3d& c01,
                  const Eigen::Vector3d& c10, const Eigen::Vector3d& c11) {
    Scene s("folding_cloth");
    s.view.corner_positions = {c00, c01, c10, c11};
    s.view.corner_velocities_m_s.assign(4, Eigen::Vector3d::Zero());
    s.view.corner_cloth_held.assign(4, false);
    return s;
  };
  start.view = view({0.35, -0.15, 0}, {0.35, 0.15, 0}, {0.65, -0.15, 0}, {0.65, 0.15, 0}).view;
  EXPECT_FALSE(HoldsFor(start, start, 0.6)) << "flat";
  const Scene folded =
      view({0.35, 0.14, 0.006}, {0.35, 0.15, 0}, {0.65, 0.13, 0.006}, {0.65, 0.15, 0});
  EXPECT_TRUE(HoldsFor(start, folded, 0.6));
  EXPECT_FALSE(HoldsFor(start, folded, 0.3)) << "not held long enough";
  const Scene half = view({0.35, 0.14, 0.006}, {0.35, 0.15, 0}, {0.65, -0.15, 0}, {0.65, 0.15, 0});
  EXPECT_FALSE(HoldsFor(start, half, 0.6)) << "one corner folded, the other not";
  const Scene lifted =
      view({0.35, 0.15, 0.05}, {0.35, 0.15, 0}, {0.65, 0.15, 0.05}, {0.65, 0.15, 0});
  EXPECT_FALSE(HoldsFor(start, lifted, 0.6)) << "the edge held 5 cm above the other";
  Scene held = folded;
  held.view.corner_cloth_held.assign(4, true);
  EXPECT_FALSE(HoldsFor(start, held, 0.6)) << "folded but still in the fingers";
  Scene moving = folded;
  moving.view.corner_velocities_m_s[0] = Eigen::Vector3d(0, 0.1, 0);
  EXPECT_FALSE(HoldsFor(start, moving, 0.6)) << "a corner still sliding";
}

TEST(Task, Can) {
  Scene start("can"), s("can");
  s.Place("can", Eigen::Vector3d(0.52, 0.22, 0.07));
  EXPECT_TRUE(HoldsFor(start, s, 0.6));
  s.Place("can", Eigen::Vector3d(0.52, 0.33, 0.07));
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "beside the bin";
  s.Place("can", Eigen::Vector3d(0.52, 0.22, 0.2));
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "above the bin";
}

TEST(Task, Square) {
  Scene start("square"), s("square");
  s.Place("nut", Eigen::Vector3d(0.553, 0.148, 0.0));
  EXPECT_TRUE(HoldsFor(start, s, 0.6));
  s.Place("nut", Eigen::Vector3d(0.55, 0.15, 0.1));
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "resting on top of the peg";
  s.Place("nut", Eigen::Vector3d(0.575, 0.15, 0.0));
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "beside the peg";
}

TEST(Task, StackingCupsPyramid) {
  Scene start("stacking_cups"), s("stacking_cups");
  const Eigen::Vector3d a = start.Pose("cup_a").translation();
  s.Place("cup_b", a + Eigen::Vector3d(0, 0.068, 0));
  s.Place("cup_c", a + Eigen::Vector3d(0.003, 0.034, 0.072));
  EXPECT_TRUE(HoldsFor(start, s, 0.6));
  s.Place("cup_c", a + Eigen::Vector3d(0, 0.034, 0.03));
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "top cup too low";
  s.Place("cup_c", a + Eigen::Vector3d(0, 0.034, 0.124));
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "top cup still held 5 cm above its place";
  s.Place("cup_c", a + Eigen::Vector3d(0, 0.07, 0.072));
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "top cup on one base only";
  s.Place("cup_b", a + Eigen::Vector3d(0, 0.12, 0));
  s.Place("cup_c", a + Eigen::Vector3d(0, 0.06, 0.072));
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "bases too far apart";
  s.Place("cup_b", a + Eigen::Vector3d(0, 0.068, 0.07));
  s.Place("cup_c", a + Eigen::Vector3d(0, 0.0, 0.07));
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "a tower is not a pyramid";
}

TEST(Task, PlateFruitsInOrder) {
  const Eigen::Vector3d on_plate_1(0.5, 0.16, 0.04), on_plate_2(0.5, 0.24, 0.04);
  // Apple first, then orange: success.
  {
    Scene start("plate_fruits"), s("plate_fruits");
    auto p = MakeSuccessPredicate(start.spec);
    p->Reset(start.view);
    s.Place("apple", on_plate_1);
    for (int k = 0; k < 200; ++k) EXPECT_FALSE(p->Update(s.view, 0.001));
    s.Place("orange", on_plate_2);
    bool success = false;
    for (int k = 0; k < 600; ++k) success = p->Update(s.view, 0.001);
    EXPECT_TRUE(success);
  }
  // Orange first: never, however long both stay on the plate.
  {
    Scene start("plate_fruits"), s("plate_fruits");
    auto p = MakeSuccessPredicate(start.spec);
    p->Reset(start.view);
    s.Place("orange", on_plate_2);
    for (int k = 0; k < 200; ++k) p->Update(s.view, 0.001);
    s.Place("apple", on_plate_1);
    bool success = false;
    for (int k = 0; k < 2000; ++k) success = success || p->Update(s.view, 0.001);
    EXPECT_FALSE(success) << "wrong order";
  }
}

TEST(Task, BimanualServe) {
  Scene start("bimanual_serve"), s("bimanual_serve");
  const Eigen::Vector3d mat(0.1, 0.3, 0.0);
  s.Place("bowl", mat);
  s.Place("peach", mat + Eigen::Vector3d(0.01, 0, 0.035));
  EXPECT_TRUE(HoldsFor(start, s, 0.6));
  s.Place("bowl", mat + Eigen::Vector3d(0, -0.2, 0));
  s.Place("peach", mat + Eigen::Vector3d(0.01, -0.2, 0.035));
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "bowl not on the serving mat";
  s.Place("bowl", mat);
  s.Place("peach", mat + Eigen::Vector3d(0.12, 0, 0.03));
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "peach beside the bowl";
  s.Place("peach", mat + Eigen::Vector3d(0.0, 0, 0.2));
  EXPECT_FALSE(HoldsFor(start, s, 0.6)) << "peach held above the bowl";
}

TEST(Task, NoConditionsNeverSucceeds) {
  Scene s("franka_table");
  s.spec.success = worlds::SuccessSpec{};
  EXPECT_FALSE(HoldsFor(s, s, 1.0));
}

}  // namespace
}  // namespace sail::server

namespace sail::server {
namespace {

// Wiping Board reads its line's remaining fraction: wiped at 5 % or less.
TEST(Task, WipingBoardNeedsTheLineWipedDownToFivePercent) {
  Scene start("wiping_board");
  EXPECT_EQ(MakeSuccessPredicate(start.spec)->reads().marks, std::vector<std::string>{"line"});
  start.view.mark_remaining = {1.0};
  EXPECT_FALSE(HoldsFor(start, start, 0.01)) << "the line as drawn";
  Scene s("wiping_board");
  s.view.mark_remaining = {0.06};
  EXPECT_FALSE(HoldsFor(start, s, 0.01)) << "6 % left";
  s.view.mark_remaining = {0.05};
  EXPECT_TRUE(HoldsFor(start, s, 0.01));
  s.view.mark_remaining.clear();
  EXPECT_THROW(HoldsFor(start, s, 0.01), Error) << "a view without marks";
}

}  // namespace
}  // namespace sail::server
