#include "sail/worlds/world_spec.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "sail/common/check.h"

namespace sail::worlds {
namespace {

namespace fs = std::filesystem;
const std::string kData = SAIL_TEST_DATA_DIR;

TEST(WorldSpec, ShippedWorldsLoad) {
  const WorldSpec f = LoadWorldSpec(kData + "/worlds/franka_table.yaml");
  EXPECT_EQ(f.name, "franka_table");
  ASSERT_EQ(f.robots.size(), 1u);
  EXPECT_EQ(f.robots[0].robot, "franka_panda");
  EXPECT_EQ(f.objects.size(), 6u);
  EXPECT_EQ(f.objects[3].shape.kind, ShapeSpec::Kind::kCup);
  ASSERT_EQ(f.success.all.size(), 1u);
  EXPECT_EQ(f.success.all[0].kind, ConditionKind::kLifted);
  EXPECT_DOUBLE_EQ(f.success.hold_s, 0.5);
  EXPECT_EQ(f.cameras.size(), 2u);
  EXPECT_EQ(f.cameras[1].attach_link, "panda_hand");
  // look_at: the front camera looks from +x back at the table.
  EXPECT_LT(f.cameras[0].pose.linear().col(2).x(), -0.8);
  const WorldSpec d = LoadWorldSpec(kData + "/worlds/dual_ur5_table.yaml");
  EXPECT_EQ(d.robots.size(), 2u);
  EXPECT_EQ(d.robots[1].name, "arm_b");
}

class BadWorld : public ::testing::Test {
 protected:
  std::string ErrorOf(const std::string& yaml) {
    const fs::path p =
        fs::temp_directory_path() / ("sail_world_" + std::to_string(::getpid()) + ".yaml");
    std::ofstream(p) << yaml;
    try {
      LoadWorldSpec(p.string());
    } catch (const Error& e) {
      fs::remove(p);
      const std::string what = e.what();
      EXPECT_NE(what.find(p.string()), std::string::npos) << "no file in: " << what;
      return what;
    }
    fs::remove(p);
    ADD_FAILURE() << "no error for:\n" << yaml;
    return "";
  }
  const std::string robot_ = "robots: [{name: r, robot: franka_panda}]\n";
};

TEST_F(BadWorld, MalformedYaml) {
  EXPECT_NE(ErrorOf("name: [unclosed\n").find("is not valid YAML: line"), std::string::npos);
}
TEST_F(BadWorld, MissingName) {
  EXPECT_NE(ErrorOf(robot_).find("missing field 'name'"), std::string::npos);
}
TEST_F(BadWorld, UnknownField) {
  EXPECT_NE(ErrorOf("name: w\nt_maxx_s: 3\n" + robot_).find("line 2: unknown field 't_maxx_s'"),
            std::string::npos);
}
TEST_F(BadWorld, NonPositiveMass) {
  const std::string e = ErrorOf(
      "name: w\n" + robot_ + "objects: [{name: c, shape: {box: [0.1, 0.1, 0.1]}, mass_kg: 0}]\n");
  EXPECT_NE(e.find("object 'c' mass_kg must be positive"), std::string::npos) << e;
}
TEST_F(BadWorld, NegativeBoxSize) {
  const std::string e = ErrorOf("name: w\n" + robot_ +
                                "objects: [{name: c, shape: {box: [0.1, -1, 0.1]}, mass_kg: 1}]\n");
  EXPECT_NE(e.find("box sizes must be positive"), std::string::npos) << e;
}
TEST_F(BadWorld, TwoShapes) {
  const std::string e =
      ErrorOf("name: w\n" + robot_ +
              "objects: [{name: c, shape: {box: [1, 1, 1], sphere: {radius_m: 1}}, mass_kg: 1}]\n");
  EXPECT_NE(e.find("exactly one of"), std::string::npos) << e;
}
TEST_F(BadWorld, MissingMesh) {
  const std::string e = ErrorOf(
      "name: w\n" + robot_ + "objects: [{name: c, shape: {mesh: {file: nope.obj}}, mass_kg: 1}]\n");
  EXPECT_NE(e.find("nope.obj' does not exist"), std::string::npos) << e;
}
TEST_F(BadWorld, DuplicateNames) {
  const std::string e =
      ErrorOf("name: w\n" + robot_ +
              "objects: [{name: r, shape: {sphere: {radius_m: 0.1}}, mass_kg: 1}]\n");
  EXPECT_NE(e.find("name 'r' is used twice"), std::string::npos) << e;
}
TEST_F(BadWorld, BadNamesForTopics) {
  const std::string e = ErrorOf("name: w\nrobots: [{name: Arm-1, robot: ur5e}]\n");
  EXPECT_NE(e.find("robot name 'Arm-1' (5 characters) must be 1 to 63 lower-case letters"),
            std::string::npos)
      << e;
}
TEST_F(BadWorld, WorldNamesThatCannotNameATopicAreRefused) {
  for (const std::string& name :
       {std::string("''"), std::string("a/b"), std::string("Lift"), std::string("9lives"),
        std::string("a__b"), std::string(65500, 'a')}) {
    const std::string e = ErrorOf("name: " + name + "\n" + robot_);
    EXPECT_NE(e.find("world name"), std::string::npos) << name.substr(0, 20) << ": " << e;
    EXPECT_NE(e.find("DDS topics and ROS 2 names"), std::string::npos) << e;
    EXPECT_LT(e.size(), 1000u) << "the message repeats a 65 500-character name";
  }
}
TEST_F(BadWorld, PhysicsSettingsOutOfRangeAreRefused) {
  for (const char* v : {"0", "-3", "1000000000"})
    EXPECT_NE(ErrorOf("name: w\n" + robot_ + "physics: {solver_iterations: " + v + "}\n")
                  .find("solver_iterations must be in 1..10000"),
              std::string::npos)
        << v;
  EXPECT_NE(ErrorOf("name: w\n" + robot_ + "physics: {control_period_ticks: 1000000000}\n")
                .find("control_period_ticks must be in 1..1000"),
            std::string::npos);
}
TEST_F(BadWorld, GravityThatIsNoPlanetsIsRefused) {
  for (const char* v : {"[0, 0, -981]", "[0, 0, .nan]", "[0, -9.81]"}) {
    const std::string e = ErrorOf("name: w\n" + robot_ + "physics: {gravity_m_s2: " + v + "}\n");
    EXPECT_NE(e.find("gravity_m_s2"), std::string::npos) << v << ": " << e;
  }
}
TEST_F(BadWorld, ListsWrittenAsMapsAreRefusedNotIterated) {
  for (const char* key : {"objects", "scenery", "cameras"}) {
    const std::string e =
        ErrorOf("name: w\n" + robot_ + key + ": {name: c, shape: {sphere: {radius_m: 1}}}\n");
    EXPECT_NE(e.find(std::string("'") + key + "' must be a list"), std::string::npos) << e;
  }
  EXPECT_NE(ErrorOf("name: w\nrobots: {name: r, robot: franka_panda}\n")
                .find("'robots' must be a list ('- name: ...' per entry), got a map"),
            std::string::npos);
  EXPECT_NE(ErrorOf("name: w\n" + robot_ + "scenery: 5\n").find("got a single value"),
            std::string::npos);
}
TEST_F(BadWorld, ARepeatedKeyIsRefusedInsteadOfTheFirstWinning) {
  EXPECT_NE(ErrorOf("name: w\nt_max_s: 5\nt_max_s: 9\n" + robot_)
                .find("line 3: field 't_max_s' appears twice in 'world'"),
            std::string::npos);
  EXPECT_NE(ErrorOf("name: w\n" + robot_ +
                    "objects: [{name: c, shape: {sphere: {radius_m: 0.1}}, mass_kg: 1, "
                    "mass_kg: 2}]\n")
                .find("field 'mass_kg' appears twice in 'object'"),
            std::string::npos);
}
// Found by fuzz/latency_config_fuzzer: a complex key (`? key: value`) made
// the key check throw yaml-cpp's own exception, which ended the process.
TEST_F(BadWorld, AMapOrListAsAFieldNameIsRefused) {
  EXPECT_NE(ErrorOf("name: w\n" + robot_ + "? {t_max_s: 5}\n: 9\n")
                .find("a name in 'world' must be a plain word, not a map or list"),
            std::string::npos);
  EXPECT_NE(ErrorOf("name: w\n" + robot_ + "? [a, b]\n: 9\n").find("must be a plain word"),
            std::string::npos);
}
TEST_F(BadWorld, ValuesNoWorldCanHoldAreRefused) {
  const std::string object = "name: w\n" + robot_ + "objects: [{name: c, shape: ";
  const auto sphere = [&](const std::string& extra, const std::string& radius = "0.1") {
    return ErrorOf(object + "{sphere: {radius_m: " + radius + "}}, mass_kg: 1" + extra + "}]\n");
  };
  EXPECT_NE(sphere(", color: [1.5, 0, 0, 1]").find("'c' color components must be in [0, 1]"),
            std::string::npos);
  EXPECT_NE(sphere(", pose: {xyz: [1e12, 0, 0]}").find("'c' pose is 1e+12 m from the world"),
            std::string::npos);
  EXPECT_NE(sphere("", ".inf").find("radius_m must be in"), std::string::npos);
  EXPECT_NE(sphere("", ".nan").find("radius_m must be in"), std::string::npos);
  EXPECT_NE(sphere(", friction: .inf").find("friction must be in [0, 100]"), std::string::npos);
  EXPECT_NE(sphere(", texture: marble").find("unknown texture 'marble' (known: wood, checker)"),
            std::string::npos);
  EXPECT_NE(ErrorOf(object + "{box: [0.1, 0.1, 0.1]}, mass_kg: .inf}]\n")
                .find("mass_kg must be positive"),
            std::string::npos);
  EXPECT_NE(ErrorOf("name: w\nfloor_z_m: .nan\n" + robot_).find("floor_z_m must be in"),
            std::string::npos);
  EXPECT_NE(ErrorOf("name: w\n" + robot_ +
                    "cameras: [{name: cam, look_at: {eye: [1, 0, 1], target: [1, 0, 1]}}]\n")
                .find("camera 'cam' looks at its own eye"),
            std::string::npos);
}
TEST(WorldSpec, ADirectoryGivenAsTheWorldFileIsRefused) {
  const fs::path dir = fs::temp_directory_path() / ("sail_world_dir_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  try {
    LoadWorldSpec(dir.string());
    ADD_FAILURE() << "a directory loaded as a world";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("is not a file"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}
TEST_F(BadWorld, UnknownSuccessKindAndObject) {
  EXPECT_NE(
      ErrorOf("name: w\n" + robot_ + "success: {kind: juggling}\n")
          .find("success kind must be 'lifted', 'stacked', 'in_region', 'pyramid', "
                "'entered_in_order', 'released', 'joint', 'folded' or 'wiped', got 'juggling'"),
      std::string::npos);
  EXPECT_NE(
      ErrorOf("name: w\n" + robot_ + "success: {kind: lifted, objects: [ghost]}\n").find("'ghost'"),
      std::string::npos);
}
TEST_F(BadWorld, NoRobots) {
  EXPECT_NE(ErrorOf("name: w\nrobots: []\n").find("needs at least one robot"), std::string::npos);
}
TEST_F(BadWorld, InvertedRange) {
  const std::string e =
      ErrorOf("name: w\n" + robot_ +
              "objects: [{name: c, shape: {sphere: {radius_m: 0.1}}, mass_kg: 1, randomize: "
              "{x_m: [0.1, -0.1]}}]\n");
  EXPECT_NE(e.find("range 'x_m' has min > max"), std::string::npos) << e;
}
TEST_F(BadWorld, SuccessConditionsAreChecked) {
  // (success block for a world with one sphere 'c', what the error must say)
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"{kind: in_region, objects: [c]}", "missing field 'region'"},
      {"{kind: in_region, objects: [c], region: {min: [0, 0, 0], max: [1, -1, 1]}}",
       "region needs min < max"},
      {"{kind: pyramid, objects: [c, c], spacing_m: 1, height_m: 1, tolerance_m: 1}",
       "needs 3 object(s), got 2"},
      {"{kind: pyramid, objects: [c, c, c], spacing_m: 1, height_m: 1, max_height_m: 0.5, "
       "tolerance_m: 1}",
       "max_height_m 0 (any) or > height_m"},
      {"{kind: lifted, objects: [c], height_m: 0.1, max_height_m: 0.5}",
       "max_height_m is for pyramid only"},
  };
  for (const auto& [success, message] : cases) {
    const std::string e = ErrorOf("name: w\n" + robot_ +
                                  "objects: [{name: c, shape: {sphere: {radius_m: 0.1}}, "
                                  "mass_kg: 1}]\nsuccess: " +
                                  success + "\n");
    EXPECT_NE(e.find(message), std::string::npos) << success << " -> " << e;
  }
  EXPECT_NE(ErrorOf("name: w\n" + robot_ + "success: {all: []}\n").find("non-empty list"),
            std::string::npos);
}
TEST_F(BadWorld, EmptyBoxesShape) {
  const std::string e =
      ErrorOf("name: w\n" + robot_ + "objects: [{name: c, shape: {boxes: []}, mass_kg: 1}]\n");
  EXPECT_NE(e.find("non-empty list"), std::string::npos) << e;
}
TEST(WorldSpec, TaskWorldsLoad) {
  for (const std::string task :
       {"lift", "stack", "can", "square", "stacking_cups", "plate_fruits", "bimanual_serve"}) {
    const WorldSpec w = LoadWorldSpec(kData + "/worlds/" + task + ".yaml");
    EXPECT_EQ(w.name, task);
    EXPECT_FALSE(w.success.none()) << task;
    EXPECT_GT(w.success.hold_s, 0.0) << task;
  }
  const WorldSpec square = LoadWorldSpec(kData + "/worlds/square.yaml");
  ASSERT_EQ(square.objects[0].shape.kind, ShapeSpec::Kind::kBoxes);
  EXPECT_EQ(square.objects[0].shape.parts.size(), 5u);
  EXPECT_NEAR(square.objects[0].shape.parts[4].pose.translation().x(), 0.07, 1e-12);
  const WorldSpec serve = LoadWorldSpec(kData + "/worlds/bimanual_serve.yaml");
  ASSERT_EQ(serve.success.all.size(), 3u);
  EXPECT_EQ(serve.success.all[1].kind, ConditionKind::kInRegion);
  EXPECT_DOUBLE_EQ(serve.success.all[1].region_max_m.y(), 0.41);
  EXPECT_EQ(serve.success.all[2].kind, ConditionKind::kReleased);
  // The worlds whose last object is carried need it let go.
  const WorldSpec cups = LoadWorldSpec(kData + "/worlds/stacking_cups.yaml");
  ASSERT_EQ(cups.success.all.size(), 2u);
  EXPECT_EQ(cups.success.all[1].kind, ConditionKind::kReleased);
}
TEST(WorldSpec, MugCleanupHasACabinetWhoseDrawerItsSuccessReads) {
  const WorldSpec w = LoadWorldSpec(kData + "/worlds/mug_cleanup.yaml");
  ASSERT_EQ(w.articulations.size(), 1u);
  const ArticulationSpec& a = w.articulations[0];
  EXPECT_EQ(a.name, "cabinet");
  EXPECT_EQ(a.urdf_path, fs::path(kData + "/worlds/assets/cabinet_drawer.urdf").lexically_normal());
  ASSERT_EQ(a.joints.size(), 1u);
  EXPECT_EQ(a.joints[0].joint, "drawer_slide");
  EXPECT_DOUBLE_EQ(a.joints[0].randomize.max, 0.02);
  ASSERT_EQ(w.success.all.size(), 2u);
  EXPECT_EQ(w.success.all[0].frame, "cabinet/drawer");
  EXPECT_EQ(w.success.all[1].kind, ConditionKind::kJoint);
  EXPECT_EQ(w.success.all[1].joint, "cabinet/drawer_slide");
  EXPECT_DOUBLE_EQ(w.success.all[1].joint_max, 0.01);
  EXPECT_EQ(FindArticulation(w, "cabinet"), &w.articulations[0]);
  EXPECT_EQ(FindArticulation(w, "oven"), nullptr);
  EXPECT_EQ(SplitArticulated("cabinet/drawer"),
            (std::pair<std::string, std::string>{"cabinet", "drawer"}));
}

TEST(WorldSpec, BakingHasAnOvenWhoseRackAndDoorItsSuccessReads) {
  const WorldSpec w = LoadWorldSpec(kData + "/worlds/baking.yaml");
  ASSERT_EQ(w.articulations.size(), 1u);
  const ArticulationSpec& a = w.articulations[0];
  EXPECT_EQ(a.name, "oven");
  EXPECT_EQ(a.urdf_path, fs::path(kData + "/worlds/assets/combi_oven.urdf").lexically_normal());
  ASSERT_EQ(a.joints.size(), 1u);
  EXPECT_EQ(a.joints[0].joint, "door_hinge");
  EXPECT_DOUBLE_EQ(a.joints[0].initial, 1.45);
  EXPECT_DOUBLE_EQ(a.joints[0].randomize.max, 0.25);
  ASSERT_EQ(w.success.all.size(), 2u);
  EXPECT_EQ(w.success.all[0].frame, "oven/oven") << "the rack is part of the oven's fixed base";
  EXPECT_EQ(w.success.all[1].joint, "oven/door_hinge");
  EXPECT_DOUBLE_EQ(w.success.all[1].joint_max, 0.05);
}

TEST_F(BadWorld, ArticulationsAreChecked) {
  const std::string urdf = kData + "/worlds/assets/cabinet_drawer.urdf";
  auto world = [&](const std::string& articulation, const std::string& success = "") {
    return "name: w\n" + robot_ + "articulations:\n  - " + articulation + "\n" + success;
  };
  EXPECT_NE(ErrorOf(world("{name: c, urdf: /nonexistent/cabinet.urdf}")).find("does not exist"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{name: c, urdf: " + urdf + ", joints: {hinge: {initial: 0}}}"))
                .find("lists joint 'hinge', which is not a movable joint"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{name: c, urdf: " + urdf + ", joints: {drawer_slide: {initial: 0.3}}}"))
                .find("outside its limits [0, 0.22]"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{name: c, urdf: " + urdf +
                          ", joints: {drawer_slide: {initial: 0.1, randomize: [0, 0.2]}}}"))
                .find("starts in [0.1, 0.3]"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{name: c, urdf: " + urdf + ", joints: [drawer_slide]}"))
                .find("joints must map joint names"),
            std::string::npos);
  EXPECT_NE(
      ErrorOf(world("{name: c, urdf: " + urdf + ", frction: 1}")).find("unknown field 'frction'"),
      std::string::npos);
  EXPECT_NE(ErrorOf(world("{name: r, urdf: " + urdf + "}")).find("name 'r' is used twice"),
            std::string::npos);
  // A URDF that does not parse is named with the articulation.
  const fs::path bad =
      fs::temp_directory_path() / ("sail_bad_" + std::to_string(::getpid()) + ".urdf");
  std::ofstream(bad) << "<robot name=\"x\"><link name=\"a\">\n";
  const std::string e = ErrorOf(world("{name: c, urdf: " + bad.string() + "}"));
  EXPECT_NE(e.find("articulation 'c': "), std::string::npos) << e;
  EXPECT_NE(e.find(bad.string()), std::string::npos) << e;
  fs::remove(bad);
  // Success conditions naming what the articulations lack.
  const std::string cabinet = "{name: c, urdf: " + urdf + "}";
  EXPECT_NE(ErrorOf(world(cabinet, "success: {kind: joint, joint: c/hinge, min: 0, max: 1}"))
                .find("has no joint 'hinge'"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world(cabinet, "success: {kind: joint, joint: oven/door, min: 0, max: 1}"))
                .find("articulations: c"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world(cabinet, "success: {kind: joint, joint: c/drawer_slide, min: 1, max: 0}"))
                .find("min <= max"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world(cabinet, "success: {kind: joint, joint: c/drawer_slide, max: 0.1}"))
                .find("missing field 'min'"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world(cabinet,
                          "objects: [{name: m, shape: {box: [0.05, 0.05, 0.05]}, mass_kg: 0.1}]\n"
                          "success: {kind: in_region, objects: [m], frame: c/shelf, "
                          "region: {min: [0, 0, 0], max: [1, 1, 1]}}"))
                .find("has no link 'shelf'"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world(cabinet,
                          "objects: [{name: m, shape: {box: [0.05, 0.05, 0.05]}, mass_kg: 0.1}]\n"
                          "success: {kind: lifted, objects: [m], height_m: 0.1, frame: c/drawer}"))
                .find("frame is for in_region only"),
            std::string::npos);
}

TEST(WorldSpec, FoldingClothHasAClothWhoseCornersItsSuccessReads) {
  const WorldSpec w = LoadWorldSpec(kData + "/worlds/folding_cloth.yaml");
  ASSERT_EQ(w.cloths.size(), 1u);
  const ClothSpec& c = w.cloths[0];
  EXPECT_EQ(c.name, "cloth");
  EXPECT_EQ(c.nodes, (std::array<int, 2>{12, 12}));
  EXPECT_DOUBLE_EQ(c.size_m.x(), 0.3);
  EXPECT_DOUBLE_EQ(c.yaw_rad.max, 0.2);
  EXPECT_EQ(ClothCornerNode(c, "c00"), 0);
  EXPECT_EQ(ClothCornerNode(c, "c10"), 11);
  EXPECT_EQ(ClothCornerNode(c, "c01"), 132);
  EXPECT_EQ(ClothCornerNode(c, "c11"), 143);
  EXPECT_EQ(ClothCornerNode(c, "middle"), -1);
  ASSERT_EQ(w.success.all.size(), 1u);
  EXPECT_EQ(w.success.all[0].kind, ConditionKind::kFolded);
  ASSERT_EQ(w.success.all[0].corner_pairs.size(), 2u);
  EXPECT_EQ(w.success.all[0].corner_pairs[1].second, "cloth/c11");
  EXPECT_DOUBLE_EQ(w.success.all[0].max_distance_m, 0.04);
}

TEST(WorldSpec, PackChickenHasTwoSoftBreastsAndAContainer) {
  const WorldSpec w = LoadWorldSpec(kData + "/worlds/pack_chicken.yaml");
  ASSERT_EQ(w.objects.size(), 2u);
  for (const ObjectSpec& o : w.objects) {
    ASSERT_TRUE(o.soft) << o.name;
    EXPECT_EQ(o.soft->nodes, (std::array<int, 3>{8, 4, 2}));
    EXPECT_DOUBLE_EQ(o.soft->length_scale.min, 0.9);
    EXPECT_DOUBLE_EQ(o.soft->width_scale.max, 1.05);
  }
  EXPECT_EQ(w.robots.at(0).robot, "ur5e");
  EXPECT_GE(IndexOfName(w.scenery, "container"), 0);
  ASSERT_EQ(w.success.all.size(), 2u);
  EXPECT_EQ(w.success.all[0].objects, (std::vector<std::string>{"breast_a", "breast_b"}));
  EXPECT_EQ(w.success.all[1].kind, ConditionKind::kReleased);
}

TEST_F(BadWorld, SoftObjectsAreChecked) {
  auto world = [&](const std::string& soft, const std::string& shape = "{box: [0.1, 0.05, 0.02]}",
                   const std::string& more = "") {
    return "name: w\n" + robot_ + "objects:\n  - {name: s, shape: " + shape +
           ", mass_kg: 0.1, soft: " + soft + "}\n" + more;
  };
  EXPECT_NE(ErrorOf(world("{}", "{sphere: {radius_m: 0.03}}")).find("soft object 's' needs a box"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{nodes: [1, 4, 2]}")).find("nodes must be three whole numbers"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{nodes: [8, 4]}")).find("nodes"), std::string::npos);
  EXPECT_NE(ErrorOf(world("{taper: 0.9}")).find("taper must be in"), std::string::npos);
  EXPECT_NE(ErrorOf(world("{rounding: -0.1}")).find("rounding must be in"), std::string::npos);
  EXPECT_NE(ErrorOf(world("{rounding: 0.6}")).find("rounding must be in [0, 0.5]"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{elastic_stiffness: .nan}")).find("elastic_stiffness"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{length_scale: [0.2, 1.0]}")).find("within [0.5, 1.5]"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{stiffness: 3}")).find("unknown field 'stiffness'"), std::string::npos);
  // A world's soft bodies share one mass-spring force.
  EXPECT_NE(ErrorOf(world("{elastic_stiffness: 500}", "{box: [0.1, 0.05, 0.02]}",
                          "  - {name: t, shape: {box: [0.1, 0.05, 0.02]}, mass_kg: 0.1, soft: "
                          "{elastic_stiffness: 400}}\n"))
                .find("soft object 't' has elastic_stiffness 400 and damping_stiffness 0.05, "
                      "soft object 's' 500"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{}", "{box: [0.1, 0.05, 0.02]}",
                          "cloths:\n  - {name: c, elastic_stiffness: 200}\n"))
                .find("share one mass-spring force"),
            std::string::npos);
}

TEST_F(BadWorld, ClothsAreChecked) {
  auto world = [&](const std::string& cloth, const std::string& success = "") {
    return "name: w\n" + robot_ + "cloths:\n  - " + cloth + "\n" + success;
  };
  EXPECT_NE(ErrorOf(world("{name: c, nodes: [1, 12]}")).find("nodes must be two whole numbers"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{name: c, nodes: [8.5, 12]}")).find("nodes must be two whole numbers"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{name: c, size_m: [0.3, 0]}")).find("size_m must be in [0.01, 5] m"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{name: c, mass_kg: -1}")).find("mass_kg must be in"), std::string::npos);
  EXPECT_NE(ErrorOf(world("{name: c, elastic_stiffness: .nan}")).find("elastic_stiffness"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{name: c, stiffness: 3}")).find("unknown field 'stiffness'"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{name: c, randomize: {z_m: [0, 1]}}")).find("unknown field 'z_m'"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{name: c}",
                          "success: {kind: folded, pairs: [[c/c00, c/c99]], "
                          "max_distance_m: 0.04}"))
                .find("folded names 'c/c99'"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{name: c}",
                          "success: {kind: folded, pairs: [[c/c00]], "
                          "max_distance_m: 0.04}"))
                .find("got 1 names"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{name: c}",
                          "success: {kind: folded, pairs: [[c/c00, c/c01]], "
                          "max_distance_m: 0}"))
                .find("max_distance_m > 0"),
            std::string::npos);
  // Another kind's fields are refused, not ignored.
  EXPECT_NE(ErrorOf(world("{name: c}",
                          "objects: [{name: m, shape: {box: [0.05, 0.05, 0.05]}, mass_kg: 0.1}]\n"
                          "success: {kind: lifted, objects: [m], height_m: 0.1, "
                          "pairs: [[c/c00, c/c01]]}"))
                .find("pairs and max_distance_m are for success kind 'folded'"),
            std::string::npos);
  std::string many = "name: w\n" + robot_ + "cloths:\n";
  for (int k = 0; k < 10; ++k) many += "  - {name: c" + std::to_string(k) + "}\n";
  EXPECT_NE(ErrorOf(many).find("10 cloths, more than the 9"), std::string::npos);
}

TEST(WorldSpec, WipingBoardHasALineOnItsBoardThatItsSuccessReads) {
  const WorldSpec w = LoadWorldSpec(kData + "/worlds/wiping_board.yaml");
  ASSERT_EQ(w.marks.size(), 1u);
  const MarkSpec& m = w.marks[0];
  EXPECT_EQ(m.name, "line");
  EXPECT_EQ(m.board, "board");
  EXPECT_EQ(m.eraser, "eraser");
  EXPECT_DOUBLE_EQ((m.end_m - m.start_m).norm(), 0.18);
  EXPECT_DOUBLE_EQ(m.min_force_n, 2.0);
  EXPECT_DOUBLE_EQ(m.felt_m, 0.002);
  EXPECT_DOUBLE_EQ(m.yaw_rad.max, 0.6);
  ASSERT_EQ(w.success.all.size(), 1u);
  EXPECT_EQ(w.success.all[0].kind, ConditionKind::kWiped);
  EXPECT_EQ(w.success.all[0].mark, "line");
  EXPECT_DOUBLE_EQ(w.success.all[0].max_remaining, 0.05);
  EXPECT_EQ(FindMark(w, "line"), &w.marks[0]);
  EXPECT_EQ(FindMark(w, "dot"), nullptr);
}

TEST_F(BadWorld, MarksAreChecked) {
  const std::string board =
      "scenery:\n  - {name: board, shape: {box: [0.3, 0.2, 0.01]}, pose: {xyz: [0.5, 0, 0]}}\n"
      "  - {name: ball, shape: {sphere: {radius_m: 0.1}}, pose: {xyz: [0, 1, 0]}}\n"
      "objects:\n  - {name: eraser, shape: {box: [0.07, 0.03, 0.03]}, mass_kg: 0.06}\n"
      "  - {name: puck, shape: {cylinder: {radius_m: 0.03, length_m: 0.02}}, mass_kg: 0.1}\n";
  auto world = [&](const std::string& mark, const std::string& success = "") {
    return "name: w\n" + robot_ + board + "marks:\n  - " + mark + "\n" + success;
  };
  const std::string line =
      "name: l, board: board, eraser: eraser, start_m: [0.4, 0], end_m: "
      "[0.6, 0]";
  EXPECT_NE(ErrorOf(world("{" + line + ", randomize: {y_m: [-0.1, 0.1]}}")).find("leave board"),
            std::string::npos);
  // A line that fits the 30 cm side turned by +-0.55 rad, the ends of its
  // range, but not in between: 33 cm long, unturned it sticks out.
  EXPECT_NE(ErrorOf(world("{name: l, board: board, eraser: eraser, start_m: [0.335, 0], end_m: "
                          "[0.665, 0], randomize: {yaw_rad: [-0.55, 0.55]}}"))
                .find("leave board"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{name: l, board: table, eraser: eraser, start_m: [0.4, 0], end_m: "
                          "[0.6, 0]}"))
                .find("lie on board 'table', which is not a scenery body"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{name: l, board: ball, eraser: eraser, start_m: [0, 1], end_m: "
                          "[0.01, 1]}"))
                .find("must be a box with its top face horizontal"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{name: l, board: board, eraser: puck, start_m: [0.4, 0], end_m: "
                          "[0.6, 0]}"))
                .find("eraser 'puck' must be a rigid box object"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{" + line + ", cell_m: 0.0001}")).find("cell_m must be in"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{name: l, board: board, eraser: eraser, start_m: [0.4, 0], end_m: "
                          "[0.4, 0]}"))
                .find("less than one"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{" + line + ", min_force_n: .nan}")).find("min_force_n must be in"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{" + line + ", force: 3}")).find("unknown field 'force'"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{" + line + "}",
                          "success: {kind: wiped, mark: dot, max_remaining: "
                          "0.05}"))
                .find("wiped names marks 'dot'"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{" + line + "}", "success: {kind: wiped, mark: l, max_remaining: 1}"))
                .find("max_remaining in [0, 1)"),
            std::string::npos);
  EXPECT_NE(ErrorOf(world("{" + line + "}",
                          "success: {kind: lifted, objects: [eraser], height_m: 0.1, mark: l}"))
                .find("mark and max_remaining are for success kind 'wiped'"),
            std::string::npos);
}

TEST(WorldSpec, UnknownWorldName) {
  try {
    LoadWorldSpec("moon_base");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown world 'moon_base'"), std::string::npos);
  }
}

}  // namespace
}  // namespace sail::worlds

namespace sail::worlds {
namespace {

TEST(WorldSpec, FindCameraByNameAndListTheNames) {
  const WorldSpec spec = LoadWorldSpec("lift");
  const CameraSpec* wrist = FindCamera(spec, "wrist");
  ASSERT_NE(wrist, nullptr);
  EXPECT_EQ(wrist->name, "wrist");
  EXPECT_EQ(FindCamera(spec, "side"), nullptr);
  EXPECT_EQ(CameraNames(spec), "front, wrist");
  WorldSpec none = spec;
  none.cameras.clear();
  EXPECT_EQ(CameraNames(none), "none");
}

}  // namespace
}  // namespace sail::worlds
