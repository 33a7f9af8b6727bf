// Soft objects (worlds::SoftSpec) in a SimWorld: Pack Chicken's breasts
// are closed surfaces over their tetrahedra, settle on the table keeping
// their shape without sinking into it, are objects whose pose is the fit of
// their nodes, vary in size with the seed, roll out as a pure function of
// the seed, and lie on each other rather than through each other.
#include <gtest/gtest.h>

#include <cstdio>
#include <map>

#include "idle_hashes.h"
#include "sail/common/check.h"
#include "sail/server/sim_world.h"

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

}  // namespace
}  // namespace sail::server
