// Cloth (worlds::ClothSpec) in a SimWorld: Folding Cloth's cloth falls onto
// the table and comes to rest flat on it, no node passing through; its seed
// places it; a rollout with it is a pure function of the seed; and the
// folded predicate reads its corners.
#include <gtest/gtest.h>

#include <cstdio>

#include "idle_hashes.h"
#include "sail/common/check.h"
#include "sail/server/sim_world.h"

namespace sail::server {
namespace {

const std::string kData = SAIL_TEST_DATA_DIR;

worlds::WorldSpec FoldingCloth() {
  return worlds::LoadWorldSpec(kData + "/worlds/folding_cloth.yaml");
}

TEST(Cloth, TheClothSettlesFlatOnTheTableWithoutPassingThrough) {
  SimWorld w(FoldingCloth());
  ASSERT_EQ(w.num_cloths(), 1);
  ClothState s = w.cloth_state(0);
  EXPECT_EQ(s.name, "cloth");
  ASSERT_EQ(s.positions_m.rows(), 12 * 12);
  const Eigen::Vector3d centre0 = s.positions_m.colwise().mean();
  for (int k = 0; k < 1500; ++k) w.Step();
  s = w.cloth_state(0);
  std::printf("after 1.5 s: z in [%.4f, %.4f] m, fastest node %.4f m/s\n",
              s.positions_m.col(2).minCoeff(), s.positions_m.col(2).maxCoeff(),
              s.velocities_m_s.rowwise().norm().maxCoeff());
  EXPECT_GT(s.positions_m.col(2).minCoeff(), -0.002) << "a node sank into the table";
  EXPECT_LT(s.positions_m.col(2).maxCoeff(), 0.01) << "the cloth is not lying flat";
  EXPECT_LT(s.velocities_m_s.rowwise().norm().maxCoeff(), 0.01) << "the cloth is not at rest";
  const Eigen::Vector3d centre = s.positions_m.colwise().mean();
  EXPECT_LT((centre - centre0).head<2>().norm(), 0.005) << "the cloth slid on the table";
  // It keeps its size: springs hold the edge lengths.
  const double edge = (s.positions_m.row(11) - s.positions_m.row(0)).norm();
  EXPECT_NEAR(edge, 0.3, 0.01);
}

TEST(Cloth, ItsSeedPlacesItAndARolloutIsAPureFunctionOfTheSeed) {
  SimWorld a(FoldingCloth()), b(FoldingCloth());
  const auto first = IdleHashes(&a, 3, 300);
  EXPECT_EQ(first, IdleHashes(&b, 3, 300));
  EXPECT_EQ(first, IdleHashes(&a, 3, 300));
  EXPECT_NE(first, IdleHashes(&a, 4, 300));
  a.Reset(3);
  b.Reset(4);
  const Eigen::Vector3d ca = a.cloth_state(0).positions_m.colwise().mean();
  const Eigen::Vector3d cb = b.cloth_state(0).positions_m.colwise().mean();
  EXPECT_GT((ca - cb).norm(), 1e-3);
  for (const Eigen::Vector3d& c : {ca, cb}) {
    EXPECT_LE(std::abs(c.x() - 0.5), 0.03 + 1e-9);
    EXPECT_LE(std::abs(c.y()), 0.03 + 1e-9);
  }
}

// Flat on the table it is not folded; the predicate reads its corners
// (c00 and c01 are 30 cm apart).
TEST(Cloth, AFlatClothIsNotFolded) {
  SimWorld w(FoldingCloth());
  for (int k = 0; k < 1500; ++k) w.Step();
  EXPECT_FALSE(w.status().success);
  const ClothState s = w.cloth_state(0);
  const auto& spec = w.spec().cloths[0];
  const int c00 = worlds::ClothCornerNode(spec, "c00"), c01 = worlds::ClothCornerNode(spec, "c01");
  EXPECT_NEAR((s.positions_m.row(c00) - s.positions_m.row(c01)).norm(), 0.3, 0.01);
}

// The Franka's fingers nearly shut around a corner of a cloth held in the
// air pin it: the corner stays in the fingers while the rest hangs; opened,
// they let it fall.
TEST(Cloth, PinchingFingersHoldACornerAndOpeningLetsItGo) {
  worlds::WorldSpec spec = FoldingCloth();
  spec.cloths[0].x_m = spec.cloths[0].y_m = spec.cloths[0].yaw_rad = {};
  spec.robots[0].initial_gripper_width_m = 0.012;
  // The arm's tool point at home, and the cloth's c00 corner 2 cm above it
  // (between the pads), the cloth flat along +x +y from there.
  const Eigen::Vector3d tcp = [&] {
    SimWorld probe(spec);
    return Eigen::Vector3d(probe.robot(0).State().ee_pose.translation());
  }();
  spec.cloths[0].pose =
      Eigen::Isometry3d(Eigen::Translation3d(tcp + Eigen::Vector3d(0.15, 0.15, 0.02)));
  SimWorld w(spec);
  const int c00 = worlds::ClothCornerNode(spec.cloths[0], "c00");
  const int c11 = worlds::ClothCornerNode(spec.cloths[0], "c11");
  GripperCommand close;
  close.width_m = 0.0;
  w.robot(0).SetGripperCommand(close);
  for (int k = 0; k < 1000; ++k) w.Step();
  ClothState s = w.cloth_state(0);
  const Eigen::Vector3d held = s.positions_m.row(c00).transpose();
  EXPECT_LT((held - (tcp + Eigen::Vector3d(0, 0, 0.02))).norm(), 0.02)
      << "the pinched corner left the fingers: " << held.transpose();
  EXPECT_LT(s.positions_m(c11, 2), held.z() - 0.1) << "the free corner does not hang";
  // A world reset (or destroyed) while the fingers pin the cloth tears the
  // cloth down before the fingers its anchors point at (ASan checks it).
  {
    SimWorld holding(spec);
    holding.robot(0).SetGripperCommand(close);
    for (int k = 0; k < 50; ++k) holding.Step();
    holding.Reset(1);
  }
  GripperCommand open;
  open.width_m = 0.08;
  w.robot(0).SetGripperCommand(open);
  for (int k = 0; k < 1000; ++k) w.Step();
  s = w.cloth_state(0);
  EXPECT_LT(s.positions_m(c00, 2), held.z() - 0.1) << "opened, the fingers still hold the corner";
}

}  // namespace
}  // namespace sail::server
