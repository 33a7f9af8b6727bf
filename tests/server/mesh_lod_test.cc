// Levels of detail: every robot mesh gets coarser levels whose triangle
// counts fall and whose errors rise, the coarsest level of a closed mesh
// still encloses most of its volume with outward faces, and ChooseLevel picks
// the coarsest level within an error budget.
#include "../../server/src/mesh_lod.h"

#include <cmath>

#include <gtest/gtest.h>

#include "../../server/src/render_mesh.h"
#include "robot_meshes.h"
#include "sail/common/check.h"

namespace sail::server {
namespace {

const std::string kData = SAIL_TEST_DATA_DIR;

Eigen::Vector3f Position(const IndexedMesh& m, uint32_t index) {
  return Eigen::Vector3f(m.vertices[index].position);
}

// Signed volume of a level's triangles (divergence theorem): positive when
// the faces wind outward, about the solid's volume when the mesh is closed.
double SignedVolume(const IndexedMesh& m, size_t level) {
  const MeshLevel& l = m.levels[level];
  double v = 0.0;
  for (uint32_t i = l.first_index; i < l.first_index + l.index_count; i += 3) {
    const Eigen::Vector3d a = Position(m, m.indices[i]).cast<double>(),
                          b = Position(m, m.indices[i + 1]).cast<double>(),
                          c = Position(m, m.indices[i + 2]).cast<double>();
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}

TEST(MeshLod, RobotMeshesGetCoarserLevelsWithGrowingErrors) {
  int simplified = 0;
  for (const std::string& path : testing::RobotMeshFiles(kData)) {
    const RenderMesh raw = LoadRenderMesh(path);
    const IndexedMesh m = BuildIndexedMesh(raw);
    ASSERT_FALSE(m.levels.empty());
    EXPECT_EQ(m.triangles(0), raw.triangles()) << path;
    EXPECT_EQ(m.levels[0].error_m, 0.0);
    for (size_t k = 1; k < m.levels.size(); ++k) {
      EXPECT_LT(m.triangles(k), m.triangles(k - 1)) << path << " level " << k;
      EXPECT_GE(m.levels[k].error_m, m.levels[k - 1].error_m) << path << " level " << k;
      EXPECT_GE(m.triangles(k), 12u);
      // Within the cap: a twentieth of the mesh's extent.
      EXPECT_LE(m.levels[k].error_m, 0.05 * 2.0 * m.radius_m + 1e-9) << path;
    }
    for (uint32_t i : m.indices) ASSERT_LT(i, m.vertices.size());
    // Every vertex lies in the bounding sphere.
    for (const RenderVertex& v : m.vertices)
      EXPECT_LE((Eigen::Vector3f(v.position) - m.centre).norm(), m.radius_m + 1e-6f);
    if (m.levels.size() > 1) {
      ++simplified;
      // Closed and outward-wound: the coarsest level neither turns inside
      // out nor collapses flat (rounded parts lose some volume: a
      // cylinder's 18 sides become a few).
      const double v0 = SignedVolume(m, 0), vn = SignedVolume(m, m.levels.size() - 1);
      EXPECT_GT(v0, 0.0) << path;
      EXPECT_GT(vn / v0, 0.5) << path << " coarsest of " << m.levels.size();
      EXPECT_LT(vn / v0, 1.05) << path << " coarsest of " << m.levels.size();
    }
  }
  EXPECT_GT(simplified, 10) << "the robot meshes should have levels of detail";
}

TEST(MeshLod, ABoxHasNothingToSimplify) {
  worlds::ShapeSpec box;
  box.box_size_m = Eigen::Vector3d(0.1, 0.2, 0.3);
  const IndexedMesh m = BuildIndexedMesh(ShapeRenderMesh(box));
  EXPECT_EQ(m.levels.size(), 1u);
  EXPECT_EQ(m.triangles(), 12u);
  EXPECT_NEAR(m.radius_m, 0.5 * Eigen::Vector3f(0.1f, 0.2f, 0.3f).norm(), 1e-6);
}

TEST(MeshLod, ChooseLevelTakesTheCoarsestWithinTheBudget) {
  IndexedMesh m;
  m.levels = {{0, 300, 0.0}, {300, 150, 0.001}, {450, 60, 0.004}};
  EXPECT_EQ(ChooseLevel(m, 0.0), 0u);
  EXPECT_EQ(ChooseLevel(m, 0.0009), 0u);
  EXPECT_EQ(ChooseLevel(m, 0.001), 1u);
  EXPECT_EQ(ChooseLevel(m, 0.0039), 1u);
  EXPECT_EQ(ChooseLevel(m, 1.0), 2u);
}

// A link's visuals merged into one mesh: each part moved by its origin,
// normals rotated with it, and coloured by its material.
TEST(RenderMesh, AppendPartPlacesAndColoursEachPart) {
  worlds::ShapeSpec box;
  box.box_size_m = Eigen::Vector3d(0.2, 0.2, 0.2);
  const RenderMesh part = ShapeRenderMesh(box);
  RenderMesh merged;
  const Eigen::Isometry3d at =
      Eigen::Translation3d(1.0, 0.0, 0.0) * Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ());
  AppendPart(&merged, part, Eigen::Isometry3d::Identity(), Eigen::Vector4f(1, 0, 0, 1));
  AppendPart(&merged, part, at, Eigen::Vector4f(0, 0, 1, 1));
  ASSERT_EQ(merged.vertices.size(), 2 * part.vertices.size());
  for (size_t i = 0; i < part.vertices.size(); ++i) {
    const RenderVertex &a = merged.vertices[i], &b = merged.vertices[part.vertices.size() + i];
    const Eigen::Vector3d p(part.vertices[i].position[0], part.vertices[i].position[1],
                            part.vertices[i].position[2]);
    const Eigen::Vector3d n(part.vertices[i].normal[0], part.vertices[i].normal[1],
                            part.vertices[i].normal[2]);
    EXPECT_TRUE(Eigen::Vector3f(a.position).isApprox(p.cast<float>()));
    EXPECT_TRUE(Eigen::Vector3f(b.position).isApprox((at * p).cast<float>(), 1e-5f));
    EXPECT_TRUE(Eigen::Vector3f(b.normal).isApprox((at.linear() * n).cast<float>(), 1e-5f));
    EXPECT_EQ(Eigen::Vector4f(a.color), Eigen::Vector4f(1, 0, 0, 1));
    EXPECT_EQ(Eigen::Vector4f(b.color), Eigen::Vector4f(0, 0, 1, 1));
  }
  // The two parts stay apart when welded: their colours differ.
  const IndexedMesh m = BuildIndexedMesh(merged);
  EXPECT_EQ(m.vertices.size(), 2 * BuildIndexedMesh(part).vertices.size());
  EXPECT_THROW(AppendPart(&merged, part, at, Eigen::Vector4f(0, 0, 2, 1)), Error);
  EXPECT_THROW(AppendPart(&merged, part, at, Eigen::Vector4f(0, NAN, 0, 1)), Error);
}

TEST(MeshLod, PartialTrianglesAreRejected) {
  RenderMesh m;
  m.vertices.resize(4);
  EXPECT_THROW(BuildIndexedMesh(m), Error);
}

}  // namespace
}  // namespace sail::server
