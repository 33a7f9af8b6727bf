// URDF loading: the shipped descriptions load, and every kind of bad input
// gives an error naming the file and the element.
#include "sail/robots/urdf.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <gtest/gtest.h>

#include <assimp/Importer.hpp>
#include <filesystem>
#include <fstream>

#include "sail/common/check.h"

namespace sail::robots {
namespace {

namespace fs = std::filesystem;
const std::string kData = SAIL_TEST_DATA_DIR;

class BadUrdfTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("sail_urdf_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_ / "meshes");
    std::ofstream(dir_ / "meshes" / "ok.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Write(const std::string& body) {
    const fs::path p = dir_ / "robot.urdf";
    std::ofstream(p) << "<?xml version=\"1.0\"?>\n<robot name=\"r\">\n" << body << "\n</robot>\n";
    return p.string();
  }

  // Loads `body` and returns the error message (fails when none is thrown).
  std::string ErrorOf(const std::string& body) {
    const std::string path = Write(body);
    try {
      LoadUrdf(path);
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(path), std::string::npos) << "error does not name the file: " << what;
      return what;
    }
    ADD_FAILURE() << "no error for:\n" << body;
    return "";
  }

  static std::string Link(const std::string& name, const std::string& inner = "") {
    return "<link name=\"" + name + "\">" + inner + "</link>";
  }
  static std::string Joint(const std::string& name, const std::string& parent,
                           const std::string& child,
                           const std::string& limit =
                               "<limit lower=\"-1\" upper=\"1\" effort=\"10\" "
                               "velocity=\"1\"/>") {
    return "<joint name=\"" + name + "\" type=\"revolute\"><parent link=\"" + parent +
           "\"/><child link=\"" + child + "\"/><axis xyz=\"0 0 1\"/>" + limit + "</joint>";
  }

  fs::path dir_;
};

TEST_F(BadUrdfTest, AValidFileLoads) {
  const Urdf u = LoadUrdf(Write(Link("a") + Link("b") + Joint("j", "a", "b")));
  EXPECT_EQ(u.model->getRoot()->name, "a");
}

TEST_F(BadUrdfTest, MissingFile) {
  try {
    LoadUrdf((dir_ / "absent.urdf").string());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("absent.urdf' does not exist"), std::string::npos)
        << e.what();
  }
}

TEST_F(BadUrdfTest, MalformedXml) {
  const std::string e = ErrorOf("<link name=\"a\"><visual></link>");
  EXPECT_NE(e.find("is not valid XML: line 3"), std::string::npos) << e;
}

TEST_F(BadUrdfTest, MissingMesh) {
  const std::string e = ErrorOf(
      Link("a", "<visual><geometry><mesh filename=\"meshes/gone.obj\"/></geometry></visual>"));
  EXPECT_NE(e.find("link 'a' visual mesh 'meshes/gone.obj' not found"), std::string::npos) << e;
}

TEST_F(BadUrdfTest, PresentMeshIsFine) {
  EXPECT_NO_THROW(LoadUrdf(Write(
      Link("a", "<visual><geometry><mesh filename=\"meshes/ok.obj\"/></geometry></visual>"))));
}

TEST_F(BadUrdfTest, RevoluteJointWithoutLimits) {
  const std::string e = ErrorOf(Link("a") + Link("b") + Joint("j", "a", "b", ""));
  EXPECT_NE(e.find("not a valid URDF"), std::string::npos) << e;  // urdfdom's own check
  EXPECT_NE(e.find("j"), std::string::npos) << e;
}

TEST_F(BadUrdfTest, ContinuousJointWithoutLimits) {
  const std::string e =
      ErrorOf(Link("a") + Link("b") +
              "<joint name=\"spin\" type=\"continuous\"><parent link=\"a\"/><child "
              "link=\"b\"/><axis xyz=\"0 0 1\"/></joint>");
  EXPECT_NE(e.find("joint 'spin': movable joint has no <limit>"), std::string::npos) << e;
}

TEST_F(BadUrdfTest, NonPositiveEffortLimit) {
  const std::string e = ErrorOf(
      Link("a") + Link("b") +
      Joint("j", "a", "b", "<limit lower=\"-1\" upper=\"1\" effort=\"0\" velocity=\"1\"/>"));
  EXPECT_NE(e.find("joint 'j': <limit effort> must be positive"), std::string::npos) << e;
}

TEST_F(BadUrdfTest, InvertedPositionLimits) {
  const std::string e = ErrorOf(
      Link("a") + Link("b") +
      Joint("j", "a", "b", "<limit lower=\"1\" upper=\"-1\" effort=\"5\" velocity=\"1\"/>"));
  EXPECT_NE(e.find("joint 'j': <limit lower> (1) must be below upper (-1)"), std::string::npos)
      << e;
}

std::string Inertial(const std::string& mass, const std::string& inertia,
                     const std::string& origin = "0 0 0") {
  return "<inertial><origin xyz=\"" + origin + "\"/><mass value=\"" + mass + "\"/><inertia " +
         inertia + "/></inertial>";
}
const char* kUnitInertia = "ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"";

TEST_F(BadUrdfTest, APhysicalInertialLoads) {
  EXPECT_NO_THROW(LoadUrdf(Write(Link("a", Inertial("2", kUnitInertia)))));
}

TEST_F(BadUrdfTest, MassesThatAreNotPositiveAndFiniteAreRefusedAtLoad) {
  for (const char* mass : {"-1e308", "0", "-1", "1e9"}) {
    const std::string e = ErrorOf(Link("a", Inertial(mass, kUnitInertia)));
    EXPECT_NE(e.find("link 'a': <mass value> must be in (0, 10000] kg"), std::string::npos)
        << mass << ": " << e;
  }
  // Not a finite number as written: refused quoting it (urdfdom itself reads
  // these as 0, which made the message say "got 0").
  for (const std::string mass : {"nan", "inf", "1e999", "2kg"}) {
    const std::string e = ErrorOf(Link("a", Inertial(mass, kUnitInertia)));
    EXPECT_NE(e.find("<mass value=\"" + mass + "\">: '" + mass + "' is not a finite number"),
              std::string::npos)
        << mass << ": " << e;
  }
}

TEST_F(BadUrdfTest, InertiasThatNoBodyCanHaveAreRefused) {
  // Not positive definite, non-finite, and a triangle-inequality violation
  // (izz 3 > ixx 1 + iyy 1).
  EXPECT_NE(ErrorOf(Link("a", Inertial("1",
                                       "ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" "
                                       "izz=\"1\"")))
                .find("is not positive definite"),
            std::string::npos);
  EXPECT_NE(ErrorOf(Link("a", Inertial("1",
                                       "ixx=\"inf\" ixy=\"0\" ixz=\"0\" iyy=\"1\" "
                                       "iyz=\"0\" izz=\"1\"")))
                .find("<inertia ixx=\"inf\">: 'inf' is not a finite number"),
            std::string::npos);
  EXPECT_NE(ErrorOf(Link("a", Inertial("1",
                                       "ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" "
                                       "iyz=\"0\" izz=\"3\"")))
                .find("triangle inequality"),
            std::string::npos);
}

TEST_F(BadUrdfTest, FarAwayOrNonFiniteOriginsAreRefusedAtLoad) {
  // A joint origin at -1e308 made the gravity torques NaN on the server's
  // tick thread; it must fail here, naming the joint.
  std::string body = Link("a") + Link("b") + Joint("j", "a", "b");
  body.replace(body.find("<axis"), 0, "<origin xyz=\"0 0 -1e308\"/>");
  EXPECT_NE(ErrorOf(body).find("joint 'j': <origin> is"), std::string::npos);
  EXPECT_NE(ErrorOf(Link("a", Inertial("1", kUnitInertia, "0 1e5 0")))
                .find("link 'a': <inertial><origin> is 100000 m away"),
            std::string::npos);
}

TEST_F(BadUrdfTest, ShapesOfZeroOrNonFiniteSizeAreRefused) {
  for (const char* geometry :
       {"<box size=\"0 0.1 0.1\"/>", "<cylinder radius=\"0.1\" length=\"0\"/>",
        "<sphere radius=\"-1\"/>"}) {
    const std::string e = ErrorOf(
        Link("a", std::string("<collision><geometry>") + geometry + "</geometry></collision>"));
    EXPECT_NE(e.find("link 'a': <collision> geometry sizes"), std::string::npos)
        << geometry << ": " << e;
  }
}

TEST_F(BadUrdfTest, MeshesOutsideTheRobotsFolderOrUnnamedAreRefused) {
  EXPECT_NE(ErrorOf(Link("a",
                         "<visual><geometry><mesh filename=\"file:///etc/passwd\"/></geometry>"
                         "</visual>"))
                .find("mesh 'file:///etc/passwd' is outside the robot's folder"),
            std::string::npos);
  EXPECT_NE(ErrorOf(Link("a",
                         "<visual><geometry><mesh filename=\"../meshes/ok.obj\"/>"
                         "</geometry></visual>"))
                .find("is outside the robot's folder"),
            std::string::npos);
}

TEST_F(BadUrdfTest, KinematicLoop) {
  const std::string e = ErrorOf(Link("a") + Link("b") + Link("c") + Joint("j1", "a", "b") +
                                Joint("j2", "b", "c") + Joint("j3", "a", "c"));
  EXPECT_NE(e.find("joint 'j3': link 'c' is already the child of joint 'j2' (kinematic loop"),
            std::string::npos)
      << e;
}

// Found by fuzz/urdf_fuzzer: a chain of thousands of links overflowed the
// stack in the model's recursive tree walk.
TEST_F(BadUrdfTest, AChainOfThousandsOfLinksIsRefusedBeforeAnyTreeWalk) {
  std::string chain = Link("l0");
  for (int i = 1; i <= 5000; ++i)
    chain += Link("l" + std::to_string(i)) +
             Joint("j" + std::to_string(i), "l" + std::to_string(i - 1), "l" + std::to_string(i));
  const std::string e = ErrorOf(chain);
  EXPECT_NE(e.find("has more than 512 links"), std::string::npos) << e;
}

TEST_F(BadUrdfTest, CycleWithoutRoot) {
  const std::string e =
      ErrorOf(Link("a") + Link("b") + Joint("j1", "a", "b") + Joint("j2", "b", "a"));
  EXPECT_NE(e.find("every link has a parent"), std::string::npos) << e;
}

// Found by fuzz/urdf_fuzzer: one root and one parent per link, but b and c
// hold each other beside the tree; a model based at b recursed for ever.
TEST_F(BadUrdfTest, ALoopBesideTheTreeIsRefused) {
  const std::string e =
      ErrorOf(Link("a") + Link("b") + Link("c") + Joint("j1", "b", "c") + Joint("j2", "c", "b"));
  EXPECT_NE(e.find("links 'b', 'c' form a kinematic loop beside the tree, not below the root "
                   "link 'a'"),
            std::string::npos)
      << e;
}

// A link hanging off such a loop is not on it; the message names the loop.
TEST_F(BadUrdfTest, ALoopBesideTheTreeIsNamedByItsOwnLinks) {
  const std::string e =
      ErrorOf(Link("a") + Link("b") + Link("x") + Link("y") + Joint("j1", "x", "y") +
              Joint("j2", "y", "x") + Joint("j3", "x", "b"));
  EXPECT_NE(e.find("links 'x', 'y' form a kinematic loop"), std::string::npos) << e;
}

TEST_F(BadUrdfTest, TwoLinksWithOneNameAreRefused) {
  const std::string e = ErrorOf(Link("a") + Link("b") + Link("b") + Joint("j1", "a", "b"));
  EXPECT_NE(e.find("link 'b' is not unique"), std::string::npos) << e;
}

TEST_F(BadUrdfTest, TwoRoots) {
  const std::string e = ErrorOf(Link("a") + Link("b"));
  EXPECT_NE(e.find("2 root links"), std::string::npos) << e;
}

TEST_F(BadUrdfTest, JointToAMissingLink) {
  const std::string e = ErrorOf(Link("a") + Joint("j", "a", "ghost"));
  EXPECT_NE(e.find("joint 'j': child link 'ghost' does not exist"), std::string::npos) << e;
}

TEST_F(BadUrdfTest, UnsupportedJointType) {
  const std::string e = ErrorOf(Link("a") + Link("b") +
                                "<joint name=\"free\" type=\"floating\"><parent link=\"a\"/><child "
                                "link=\"b\"/></joint>");
  EXPECT_NE(e.find("joint 'free': unsupported joint type"), std::string::npos) << e;
}

TEST_F(BadUrdfTest, PackageUrisAreRejectedWithAReason) {
  const std::string e = ErrorOf(
      Link("a", "<visual><geometry><mesh filename=\"package://x/m.obj\"/></geometry></visual>"));
  EXPECT_NE(e.find("package://"), std::string::npos) << e;
}

// Every mesh of the shipped robots loads with assimp and has triangles.
TEST(ShippedUrdf, EveryMeshLoadsWithAssimp) {
  for (const std::string robot : {"franka_panda", "ur5e"}) {
    const Urdf u = LoadUrdf(kData + "/robots/" + robot + "/" + robot + ".urdf");
    const auto meshes = MeshPaths(u);
    EXPECT_GE(meshes.size(), 6u) << robot;
    for (const auto& path : meshes) {
      Assimp::Importer importer;
      const aiScene* scene = importer.ReadFile(path, aiProcess_Triangulate);
      ASSERT_NE(scene, nullptr) << path << ": " << importer.GetErrorString();
      ASSERT_GE(scene->mNumMeshes, 1u) << path;
      EXPECT_GE(scene->mMeshes[0]->mNumFaces, 12u) << path;  // a box at least
      EXPECT_TRUE(scene->mMeshes[0]->HasNormals()) << path;
    }
  }
}

// Every link of an arm has a visual and a collision shape (no stick figures,
// nothing the simulator could pass through).
TEST(ShippedUrdf, EveryArmLinkHasVisualAndCollision) {
  for (const std::string robot : {"franka_panda", "ur5e"}) {
    const Urdf u = LoadUrdf(kData + "/robots/" + robot + "/" + robot + ".urdf");
    for (const auto& [name, link] : u.model->links_) {
      if (!link->inertial) continue;  // frames such as the TCP
      EXPECT_FALSE(link->visual_array.empty()) << robot << " " << name;
      EXPECT_FALSE(link->collision_array.empty()) << robot << " " << name;
      EXPECT_GT(link->inertial->mass, 0.0) << robot << " " << name;
    }
  }
}

}  // namespace
}  // namespace sail::robots
