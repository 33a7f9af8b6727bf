// The operator-script machinery, without a simulator: minimum-jerk profile,
// top-down tool poses, determinism per seed, variability across seeds, and
// the errors for unknown tasks and unsuitable worlds.
#include "sail/worlds/demonstrator.h"

#include <gtest/gtest.h>

#include "sail/common/check.h"

namespace sail::worlds {
namespace {

const std::string kData = SAIL_TEST_DATA_DIR;

TEST(Demonstrator, MinimumJerkProfile) {
  EXPECT_DOUBLE_EQ(MinimumJerk(0.0), 0.0);
  EXPECT_DOUBLE_EQ(MinimumJerk(1.0), 1.0);
  EXPECT_DOUBLE_EQ(MinimumJerk(0.5), 0.5);
  EXPECT_DOUBLE_EQ(MinimumJerk(-1.0), 0.0);
  EXPECT_DOUBLE_EQ(MinimumJerk(2.0), 1.0);
  // Zero velocity at both ends, peak 1.875 in the middle (finite differences).
  const double h = 1e-6;
  EXPECT_NEAR((MinimumJerk(h) - MinimumJerk(0)) / h, 0.0, 1e-6);
  EXPECT_NEAR((MinimumJerk(1) - MinimumJerk(1 - h)) / h, 0.0, 1e-6);
  EXPECT_NEAR((MinimumJerk(0.5 + h) - MinimumJerk(0.5 - h)) / (2 * h), 1.875, 1e-6);
}

TEST(Demonstrator, TopDownPoseAxes) {
  const Eigen::Isometry3d p = TopDownPose(Eigen::Vector3d(0.1, 0.2, 0.3), 0.4);
  EXPECT_TRUE(p.linear().col(2).isApprox(-Eigen::Vector3d::UnitZ(), 1e-12));
  EXPECT_TRUE(p.linear().col(0).isApprox(Eigen::Vector3d(std::cos(0.4), std::sin(0.4), 0), 1e-12));
  EXPECT_TRUE(p.linear().col(1).isApprox(Eigen::Vector3d(std::sin(0.4), -std::cos(0.4), 0), 1e-12));
  EXPECT_TRUE(p.translation().isApprox(Eigen::Vector3d(0.1, 0.2, 0.3)));
}

// The lift world's first observation, objects at their nominal poses.
DemoObservation FirstObservation(const WorldSpec& w) {
  DemoObservation o;
  ArmObservation arm;
  arm.tcp_pose = TopDownPose(Eigen::Vector3d(0.3, 0.0, 0.48), 0.0);
  arm.gripper_width_m = 0.08;
  o.arms.push_back(arm);
  for (const auto& obj : w.objects) {
    o.object_names.push_back(obj.name);
    o.object_poses.push_back(obj.pose);
  }
  return o;
}

// Commands over `duration_s` at 20 Hz, the arm following exactly.
std::vector<ArmCommand> RunOperator(Demonstrator* d, const WorldSpec& w, uint64_t seed,
                                    double duration_s) {
  DemoObservation o = FirstObservation(w);
  d->Reset(seed, o);
  std::vector<ArmCommand> out;
  for (int k = 0; k * 0.05 < duration_s; ++k) {
    o.t_s = k * 0.05;
    const ArmCommand c = d->Act(o).at(0);
    o.arms[0].tcp_pose = c.pose;
    o.arms[0].gripper_width_m = c.gripper_width_m;
    out.push_back(c);
  }
  return out;
}

TEST(Demonstrator, SameSeedSameOperatorOtherSeedOtherOperator) {
  const WorldSpec w = LoadWorldSpec(kData + "/worlds/lift.yaml");
  auto a = MakeDemonstrator("lift", w), b = MakeDemonstrator("lift", w);
  const auto ca = RunOperator(a.get(), w, 7, 6.0), cb = RunOperator(b.get(), w, 7, 6.0);
  ASSERT_EQ(ca.size(), cb.size());
  for (size_t k = 0; k < ca.size(); ++k) {
    EXPECT_TRUE(ca[k].pose.isApprox(cb[k].pose, 0.0)) << k;
    EXPECT_EQ(ca[k].gripper_width_m, cb[k].gripper_width_m) << k;
  }
  const auto cc = RunOperator(b.get(), w, 8, 6.0);
  double differ = 0;
  for (size_t k = 0; k < ca.size(); ++k)
    differ = std::max(differ, (ca[k].pose.translation() - cc[k].pose.translation()).norm());
  EXPECT_GT(differ, 0.01) << "two seeds should give two differently paced operators";
}

TEST(Demonstrator, CommandsMoveSmoothlyAndTheGripperCloses) {
  const WorldSpec w = LoadWorldSpec(kData + "/worlds/lift.yaml");
  auto d = MakeDemonstrator("lift", w);
  const auto c = RunOperator(d.get(), w, 3, 15.0);
  double max_step = 0;
  bool closed = false;
  for (size_t k = 1; k < c.size(); ++k) {
    max_step = std::max(max_step, (c[k].pose.translation() - c[k - 1].pose.translation()).norm());
    closed = closed || c[k].gripper_width_m < 0.01;
  }
  // At most ~0.5 m/s at the peak of a transport segment: 2.5 cm per 50 ms.
  EXPECT_LT(max_step, 0.03);
  EXPECT_TRUE(closed);
  EXPECT_TRUE(d->finished());
}

TEST(Demonstrator, UnknownTaskAndWrongWorldAreNamed) {
  const WorldSpec lift = LoadWorldSpec(kData + "/worlds/lift.yaml");
  try {
    MakeDemonstrator("juggle", lift);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown task 'juggle' (tasks: lift, stack"),
              std::string::npos);
  }
  try {
    MakeDemonstrator("can", lift);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("needs object 'can'"), std::string::npos) << e.what();
  }
  try {
    MakeDemonstrator("bimanual_serve", lift);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("drives 2 arm(s)"), std::string::npos) << e.what();
  }
  try {
    MakeDemonstrator("mug_cleanup", LoadWorldSpec(kData + "/worlds/can.yaml"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("needs object 'mug'"), std::string::npos) << e.what();
  }
  WorldSpec no_cabinet = LoadWorldSpec(kData + "/worlds/mug_cleanup.yaml");
  no_cabinet.articulations.clear();
  try {
    MakeDemonstrator("mug_cleanup", no_cabinet);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("needs articulation 'cabinet'"), std::string::npos)
        << e.what();
  }
  WorldSpec no_cloth = LoadWorldSpec(kData + "/worlds/folding_cloth.yaml");
  no_cloth.cloths.clear();
  no_cloth.success = {};
  try {
    MakeDemonstrator("folding_cloth", no_cloth);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("needs cloth 'cloth'"), std::string::npos) << e.what();
  }
  WorldSpec no_container = LoadWorldSpec(kData + "/worlds/pack_chicken.yaml");
  no_container.scenery.resize(1);  // the table alone
  no_container.success = {};
  try {
    MakeDemonstrator("pack_chicken", no_container);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("needs scenery 'container'"), std::string::npos)
        << e.what();
  }
  WorldSpec no_marks = LoadWorldSpec(kData + "/worlds/wiping_board.yaml");
  no_marks.marks.clear();
  no_marks.success = {};
  try {
    MakeDemonstrator("wiping_board", no_marks);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("needs marks 'line'"), std::string::npos) << e.what();
  }
  EXPECT_EQ(DemonstratorTasks().size(), 12u);
}

}  // namespace
}  // namespace sail::worlds
