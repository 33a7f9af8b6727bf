// Soft objects (worlds::SoftSpec) in a SimWorld: Pack Chicken's breasts
// are closed surfaces over their tetrahedra, settle on the table keeping
// their shape without sinking into it, are objects whose pose is the fit of
// their nodes, vary in size with the seed, roll out as a pure function of
// the seed, lie on each other rather than through each other, rest on a
// small box's top rather than in it, and count as touched while they lie on
// the arm.
#include <BulletCollision/CollisionShapes/btCollisionShape.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>

#include "idle_hashes.h"
#include "sail/common/check.h"
#include "sail/server/sim_world.h"
#include "sail/server/urdf_multibody.h"

namespace sail::server {
namespace {

const std::string kData = SAIL_TEST_DATA_DIR;

worlds::WorldSpec PackChicken() {
  return worlds::LoadWorldSpec(kData + "/worlds/pack_chicken.yaml");
}

using Nodes = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

// The volume enclosed by `faces` (divergence theorem), m^3.
double EnclosedVolume(const Nodes& p, const std::vector<std::array<int, 3>>& faces) {
  double v = 0;
  for (const auto& f : faces)
    v += Eigen::Vector3d(p.row(f[0]))
             .dot(Eigen::Vector3d(p.row(f[1])).cross(Eigen::Vector3d(p.row(f[2])))) /
         6;
  return v;
}

TEST(SoftObject, ABreastIsAClosedSurfaceWoundOutwardsAroundItsVolume) {
  SimWorld w(PackChicken());
  const int a = w.ObjectIndex("breast_a");
  ASSERT_TRUE(w.object_is_soft(a));
  const Nodes p = w.soft_node_positions(a);
  ASSERT_EQ(p.rows(), 8 * 4 * 2);
  const auto& faces = w.soft_faces(a);
  // Every edge of a closed surface borders two triangles, once each way.
  std::map<std::pair<int, int>, int> edges;
  for (const auto& f : faces)
    for (int k = 0; k < 3; ++k)
      ++edges[{f[static_cast<size_t>(k)], f[static_cast<size_t>((k + 1) % 3)]}];
  for (const auto& [e, n] : edges) {
    EXPECT_EQ(n, 1) << "edge " << e.first << "-" << e.second;
    EXPECT_EQ(edges.count({e.second, e.first}), 1u) << "edge " << e.first << "-" << e.second;
  }
  // Wound outwards: the enclosed volume is positive, less than its box's
  // (rounded and tapered) and more than half of it.
  const double volume = EnclosedVolume(p, faces);
  const double box = 0.12 * 0.065 * 0.025 * 1.08 * 1.05;
  EXPECT_GT(volume, 0.3 * box);
  EXPECT_LT(volume, box);
}

TEST(SoftObject, ARigidObjectHasNoNodes) {
  SimWorld w(worlds::LoadWorldSpec(kData + "/worlds/lift.yaml"));
  EXPECT_FALSE(w.object_is_soft(0));
  try {
    w.soft_node_positions(0);
    ADD_FAILURE() << "a rigid cube gave nodes";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("object 'cube' of world 'lift' is rigid"),
              std::string::npos)
        << e.what();
  }
}

TEST(SoftObject, ABreastSettlesOnTheTableKeepingItsShapeAndItsPoseIsItsNodesFit) {
  SimWorld w(PackChicken());
  const int a = w.ObjectIndex("breast_a");
  const Nodes rest = w.soft_node_positions(a);
  const Eigen::Isometry3d start = w.object_state(a).pose;
  const double length0 = rest.col(0).maxCoeff() - rest.col(0).minCoeff();
  for (int k = 0; k < 1500; ++k) w.Step();
  const Nodes p = w.soft_node_positions(a);
  std::printf("after 1.5 s: z in [%.4f, %.4f] m; extent %.4f x %.4f m (rest %.4f x %.4f)\n",
              p.col(2).minCoeff(), p.col(2).maxCoeff(), p.col(0).maxCoeff() - p.col(0).minCoeff(),
              p.col(1).maxCoeff() - p.col(1).minCoeff(), length0,
              rest.col(1).maxCoeff() - rest.col(1).minCoeff());
  EXPECT_GT(p.col(2).minCoeff(), -0.002) << "a node sank into the table";
  EXPECT_GT(p.col(2).maxCoeff(), 0.015) << "it flattened";
  const ObjectState s = w.object_state(a);
  EXPECT_LT(s.twist.head<3>().norm(), 0.01) << "not at rest";
  EXPECT_LT((s.pose.translation() - start.translation()).head<2>().norm(), 0.005) << "it slid";
  EXPECT_NEAR(s.pose.translation().z(), start.translation().z(), 0.004) << "it sagged";
  EXPECT_LT(Eigen::AngleAxisd(start.linear().transpose() * s.pose.linear()).angle(), 0.05);
  // Its volume held (springs on every tetrahedron's edges).
  EXPECT_NEAR(EnclosedVolume(p, w.soft_faces(a)) / EnclosedVolume(rest, w.soft_faces(a)), 1.0, 0.1);
}

TEST(SoftObject, TheSeedVariesEachBreastsSizeAndARolloutIsAPureFunctionOfTheSeed) {
  SimWorld a(PackChicken()), b(PackChicken());
  const auto first = IdleHashes(&a, 3, 300);
  EXPECT_EQ(first, IdleHashes(&b, 3, 300));
  EXPECT_EQ(first, IdleHashes(&a, 3, 300));
  EXPECT_NE(first, IdleHashes(&a, 4, 300));
  // Without its yaw (which alone changes its extent along world y), breast_b
  // lies along world y.
  worlds::WorldSpec unturned = PackChicken();
  unturned.objects[1].randomize.yaw_rad = worlds::Range{};
  SimWorld c(unturned);
  std::vector<double> lengths;
  for (uint64_t seed = 0; seed < 6; ++seed) {
    c.Reset(seed);
    const Nodes p = c.soft_node_positions(c.ObjectIndex("breast_b"));
    lengths.push_back(p.col(1).maxCoeff() - p.col(1).minCoeff());
  }
  const auto [lo, hi] = std::minmax_element(lengths.begin(), lengths.end());
  EXPECT_GT(*hi - *lo, 0.004) << "every seed's breast the same size";
  EXPECT_GE(*lo, 0.12 * 0.9 * 0.98);
  EXPECT_LE(*hi, 0.12 * 1.08 * 1.02);
}

// A rest shape that folds (rounding too strong for the nodes across it:
// the top edges' tetrahedra turn inside out) is refused, not simulated.
TEST(SoftObject, ARestShapeThatFoldsIsRefused) {
  worlds::WorldSpec spec = PackChicken();
  spec.objects[0].soft->rounding = 0.9;  // past the loader's 0.5, as code can build it
  spec.objects[0].soft->nodes = {8, 12, 2};
  try {
    SimWorld w(spec);
    ADD_FAILURE() << "a folded breast was built";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("the rest shape folds"), std::string::npos) << e.what();
  }
  // At the loader's largest rounding and taper, with few or many nodes,
  // nothing folds.
  for (const std::array<int, 3> nodes : {std::array<int, 3>{2, 2, 2}, {8, 4, 2}, {12, 12, 12}}) {
    spec.objects[0].soft->rounding = 0.5;
    spec.objects[0].soft->taper = 0.6;
    spec.objects[0].soft->nodes = nodes;
    EXPECT_NO_THROW(SimWorld{spec}) << nodes[0] << " x " << nodes[1] << " x " << nodes[2];
  }
}

// One breast dropped onto the other comes to rest on top of it.
TEST(SoftObject, OneBreastDroppedOnTheOtherLiesOnItNotThroughIt) {
  worlds::WorldSpec spec = PackChicken();
  spec.objects[1].pose = spec.objects[0].pose;
  spec.objects[1].pose.translation().z() += 0.04;
  spec.objects[1].randomize = spec.objects[0].randomize = worlds::RandomizationSpec{};
  SimWorld w(spec);
  for (int k = 0; k < 1500; ++k) w.Step();
  const double top = w.object_state(1).pose.translation().z();
  const double bottom = w.object_state(0).pose.translation().z();
  std::printf("resting: bottom breast at z %.4f, top one at z %.4f m\n", bottom, top);
  EXPECT_GT(top - bottom, 0.015) << "the top breast sank into the bottom one";
}

// breast_b laid at `centre`, its length along `length_axis` (horizontal)
// and unrandomised, on a pedestal if `pedestal`, and success when it rests
// within 8 cm of there (6 cm below or above), let go of, for 0.3 s.
worlds::WorldSpec BreastAt(const Eigen::Vector3d& centre, const Eigen::Vector3d& length_axis,
                           bool pedestal) {
  worlds::WorldSpec spec = PackChicken();
  worlds::ObjectSpec& b = spec.objects[1];
  b.randomize = worlds::RandomizationSpec{};
  b.pose =
      Eigen::Translation3d(centre) *
      Eigen::AngleAxisd(std::atan2(length_axis.y(), length_axis.x()), Eigen::Vector3d::UnitZ());
  if (pedestal) {
    const double bottom_m = centre.z() - 0.0125;
    worlds::BodySpec p;
    p.name = "pedestal";
    p.shape.box_size_m = Eigen::Vector3d(0.14, 0.14, bottom_m);
    p.pose.translation() = Eigen::Vector3d(centre.x(), centre.y(), bottom_m / 2);
    spec.scenery.push_back(p);
  }
  worlds::ConditionSpec rests;
  rests.kind = worlds::ConditionKind::kInRegion;
  rests.objects = {"breast_b"};
  rests.region_min_m = centre - Eigen::Vector3d(0.08, 0.08, 0.06);
  rests.region_max_m = centre + Eigen::Vector3d(0.08, 0.08, 0.06);
  worlds::ConditionSpec released;
  released.kind = worlds::ConditionKind::kReleased;
  released.objects = {"breast_b"};
  spec.success.all = {rests, released};
  spec.success.hold_s = 0.3;
  return spec;
}

// "Released" means that no robot link touches a soft object, not only that
// no gripper pins its nodes. A breast laid across the UR5e's first wrist
// link (level at home; it rests there, ungrasped) is not released; the same
// breast on a pedestal of that height beside the arm is.
TEST(SoftObject, ABreastLyingOnTheWristIsNotReleased) {
  SimWorld probe(PackChicken());
  const btMultiBodyLinkCollider* wrist = probe.robot(0).multibody().LinkCollider("wrist_1_link");
  ASSERT_NE(wrist, nullptr);
  btVector3 lo, hi;
  wrist->getCollisionShape()->getAabb(wrist->getWorldTransform(), lo, hi);
  const Eigen::Vector3d on_arm((lo.x() + hi.x()) / 2, (lo.y() + hi.y()) / 2, hi.z() + 0.016);
  for (const bool beside : {false, true}) {
    const Eigen::Vector3d centre =
        on_arm + (beside ? Eigen::Vector3d(0, 0.35, 0) : Eigen::Vector3d::Zero());
    worlds::WorldSpec spec = BreastAt(centre, Eigen::Vector3d::UnitX(), /*pedestal=*/beside);
    // Judged by the released condition alone, held 0.3 s.
    ASSERT_EQ(spec.success.all.back().kind, worlds::ConditionKind::kReleased);
    spec.success.all.erase(spec.success.all.begin(), spec.success.all.end() - 1);
    SimWorld w(spec);
    bool ever_released = false;
    for (int k = 0; k < 1500; ++k) {
      w.Step();
      ever_released = ever_released || w.status().success;
    }
    const Eigen::Vector3d at = w.object_state(1).pose.translation();
    std::printf("%s: laid at z %.3f, rests at (%.3f %.3f %.3f), %s\n",
                beside ? "beside the arm" : "on the wrist", centre.z(), at.x(), at.y(), at.z(),
                ever_released ? "released" : "never released");
    EXPECT_LT((at - centre).norm(), 0.05) << "it fell off";
    EXPECT_EQ(ever_released, beside) << (beside ? "a breast alone on a pedestal is not released"
                                                : "a breast lying on the wrist counts as released");
  }
}

// A soft body meets rigid shapes through Bullet's sparse signed-distance
// field, interpolated within voxels; at 25 cm voxels (Bullet's usual) a
// breast on a 14 cm pedestal sank 3 cm into it at 9 cm and 9 cm at 29 cm,
// the field being wrong near the pedestal's edges. It must rest on top.
TEST(SoftObject, ABreastRestsOnASmallPedestalsTopNotInIt) {
  for (double z : {0.1, 0.3}) {
    const Eigen::Vector3d centre(0.52, 0.24, z);
    SimWorld w(BreastAt(centre, Eigen::Vector3d::UnitY(), /*pedestal=*/true));
    for (int k = 0; k < 1500; ++k) w.Step();
    const Nodes p = w.soft_node_positions(1);
    const double pedestal_top = z - 0.0125;
    std::printf("on a pedestal %.3f m high: lowest node %.4f m\n", pedestal_top,
                p.col(2).minCoeff());
    EXPECT_NEAR(p.col(2).minCoeff(), pedestal_top, 0.003) << "it sank into the pedestal or floats";
    EXPECT_TRUE(w.status().success) << "it did not come to rest there";
  }
}

// The UR5e's fingertips, its smallest boxes, are felt by a soft object as
// any other link: a breast laid on a pedestal with its top 1 cm up into the
// open left finger is touched at once (not released), and the contact pushes
// the finger up out of it against the arm's hold while the nodes it held
// stay under its footprint, pressed down, not squeezed out sideways. (With
// Bullet's usual 25 cm voxels the breast falls off the pedestal and the
// finger is not pushed.)
TEST(SoftObject, AFingertipPressingABreastTouchesItAndIsPushedOut) {
  SimWorld probe(PackChicken());
  const std::string finger = probe.robot(0).FingerLinks().front();
  auto box = [&](SimWorld& w) {
    const btMultiBodyLinkCollider* c = w.robot(0).multibody().LinkCollider(finger);
    SAIL_THROW_UNLESS(c != nullptr, "no collider for " << finger);
    btVector3 lo, hi;
    c->getCollisionShape()->getAabb(c->getWorldTransform(), lo, hi);
    return std::pair<Eigen::Vector3d, Eigen::Vector3d>{{lo.x(), lo.y(), lo.z()},
                                                       {hi.x(), hi.y(), hi.z()}};
  };
  const auto [lo, hi] = box(probe);
  const Eigen::Vector3d under((lo.x() + hi.x()) / 2, (lo.y() + hi.y()) / 2, lo.z());
  // BreastAt's centre is 1.25 cm below the breast's top.
  worlds::WorldSpec spec = BreastAt(under + Eigen::Vector3d(0, 0, 0.01 - 0.0125),
                                    Eigen::Vector3d::UnitY(), /*pedestal=*/true);
  // Judged by the released condition alone, at once.
  spec.success.all.erase(spec.success.all.begin(), spec.success.all.end() - 1);
  spec.success.hold_s = 0;
  SimWorld w(spec);
  const Nodes start = w.soft_node_positions(1);
  std::vector<int> laid_inside;
  for (int i = 0; i < start.rows(); ++i)
    if ((start.row(i).transpose().array() > lo.array()).all() &&
        (start.row(i).transpose().array() < hi.array()).all())
      laid_inside.push_back(i);
  ASSERT_FALSE(laid_inside.empty()) << "the probe laid no node inside the fingertip";
  int touched_steps = 0;
  for (int k = 0; k < 1500; ++k) {
    w.Step();
    if (k < 50) touched_steps += !w.status().success;
  }
  const auto [lo_end, hi_end] = box(w);
  const Nodes end = w.soft_node_positions(1);
  const double rise_m = lo_end.z() - lo.z();
  std::printf(
      "%zu nodes laid inside %s; touched in %d of the first 50 steps; the finger rose "
      "%.1f mm\n",
      laid_inside.size(), finger.c_str(), touched_steps, 1e3 * rise_m);
  EXPECT_EQ(touched_steps, 50) << "the breast did not feel the fingertip";
  EXPECT_GT(rise_m, 0.005) << "the contact did not push the finger";
  const double slack_m = 0.005;
  for (int i : laid_inside) {
    const Eigen::Vector3d p = end.row(i).transpose();
    std::printf("  node %d: %.4f %.4f %.4f (finger bottom %.4f)\n", i, p.x(), p.y(), p.z(),
                lo_end.z());
    EXPECT_LT(p.z(), lo_end.z() + 0.002) << "node " << i << " is still inside the finger";
    EXPECT_TRUE(p.x() > lo_end.x() - slack_m && p.x() < hi_end.x() + slack_m &&
                p.y() > lo_end.y() - slack_m && p.y() < hi_end.y() + slack_m)
        << "node " << i << " was squeezed out from under the finger";
  }
}

}  // namespace
}  // namespace sail::server
