// The renderer against geometry: a cube lands on the pixel the intrinsics and
// extrinsics predict, depth equals the ray's distance to the table, the wrist
// camera moves with its link, and a golden image matches within a tolerance
// that allows for rasteriser differences.
#include "sail/server/renderer.h"
#include "sail/server/image_io.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <set>
#include <thread>

#include "../../server/src/render_mesh.h"
#include "robot_meshes.h"
#include "sail/common/check.h"
#include "thread_count.h"

namespace sail::server {
namespace {

const std::string kData = SAIL_TEST_DATA_DIR;

worlds::WorldSpec OneCubeWorld() {
  worlds::WorldSpec spec = worlds::LoadWorldSpec(kData + "/worlds/franka_table.yaml");
  worlds::ObjectSpec cube = spec.objects[0];
  cube.name = "probe";
  cube.shape.box_size_m = Eigen::Vector3d::Constant(0.02);
  cube.pose = Eigen::Isometry3d(
      Eigen::Translation3d(0.55, 0.12, 0.30));  // floating: rendered before any step
  cube.randomize = worlds::RandomizationSpec{};
  spec.objects = {cube};
  worlds::CameraSpec cam;
  cam.name = "probe_cam";
  cam.width_px = 640;
  cam.height_px = 480;
  cam.vertical_fov_rad = 0.7;
  const Eigen::Vector3d eye(1.3, 0.35, 0.7), target(0.45, 0.0, 0.15);
  const Eigen::Vector3d f = (target - eye).normalized(),
                        r = f.cross(Eigen::Vector3d::UnitZ()).normalized();
  cam.pose.linear() << r, f.cross(r), f;
  cam.pose.translation() = eye;
  spec.cameras = {cam};
  spec.success = worlds::SuccessSpec{};
  return spec;
}

TEST(Renderer, ACubeAppearsWhereTheCameraModelProjectsIt) {
  SimWorld world(OneCubeWorld());
  Renderer renderer(world);
  CameraImage image;
  renderer.Render(world, 0, &image);
  ASSERT_EQ(image.width_px, 640);
  ASSERT_EQ(image.rgb.size(), 640u * 480u * 3u);
  // Centroid of the cube's pixels (segmentation 100 + object index 0).
  double su = 0, sv = 0, n = 0;
  for (int v = 0; v < image.height_px; ++v)
    for (int u = 0; u < image.width_px; ++u)
      if (image.segmentation[static_cast<size_t>(v * image.width_px + u)] == 100) {
        su += u + 0.5;
        sv += v + 0.5;
        ++n;
      }
  ASSERT_GT(n, 20) << "the cube is not in the image";
  const CameraModel cam = renderer.Camera(world, 0);
  const Eigen::Vector3d predicted = cam.Project(world.object_state(0).pose.translation());
  EXPECT_NEAR(su / n, predicted.x(), 1.5);
  EXPECT_NEAR(sv / n, predicted.y(), 1.5);
  // The cube is red: its pixels are.
  const size_t centre =
      static_cast<size_t>(static_cast<int>(predicted.y()) * 640 + static_cast<int>(predicted.x()));
  EXPECT_GT(image.rgb[3 * centre], 2 * image.rgb[3 * centre + 1]);
}

TEST(Renderer, DepthIsTheDistanceAlongTheOpticalAxis) {
  SimWorld world(OneCubeWorld());
  Renderer renderer(world);
  CameraImage image;
  renderer.Render(world, 0, &image);
  const CameraModel cam = renderer.Camera(world, 0);
  int checked = 0;
  for (int v = 300; v < 480; v += 37) {
    for (int u = 20; u < 640; u += 53) {
      // The pixel's ray (through its centre) against the table top, z = 0.
      const Eigen::Vector3d ray_cam((u + 0.5 - cam.cx) / cam.fx, (v + 0.5 - cam.cy) / cam.fy, 1.0);
      const Eigen::Vector3d ray = cam.pose.linear() * ray_cam;
      const double t = -cam.pose.translation().z() / ray.z();
      const Eigen::Vector3d hit = cam.pose.translation() + t * ray;
      const size_t i = static_cast<size_t>(v * 640 + u);
      if (image.segmentation[i] != 1) continue;  // not the table (scenery 0 -> id 1)
      EXPECT_NEAR(image.depth_m[i], t, 0.004)
          << "pixel " << u << "," << v << " hit " << hit.transpose();
      ++checked;
    }
  }
  EXPECT_GT(checked, 20);
}

TEST(Renderer, TheWristCameraMovesWithItsLink) {
  SimWorld world(worlds::LoadWorldSpec(kData + "/worlds/franka_table.yaml"));
  Renderer renderer(world);
  const int wrist = renderer.CameraIndex("wrist");
  SimRobot& robot = world.robot(0);
  const Eigen::Isometry3d cam0 = renderer.Camera(world, wrist).pose,
                          hand0 = robot.LinkPose("panda_hand");
  CameraImage before, after;
  renderer.Render(world, wrist, &before);
  Eigen::VectorXd q = robot.description().home_q_rad;
  q[0] += 0.4;
  q[5] -= 0.3;
  robot.Reset(q, 0.04);
  const Eigen::Isometry3d cam1 = renderer.Camera(world, wrist).pose,
                          hand1 = robot.LinkPose("panda_hand");
  // The camera's motion is the hand's motion.
  EXPECT_TRUE((cam1 * cam0.inverse()).isApprox(hand1 * hand0.inverse(), 1e-9));
  EXPECT_GT((cam1.translation() - cam0.translation()).norm(), 0.05);
  renderer.Render(world, wrist, &after);
  size_t changed = 0;
  for (size_t i = 0; i < before.segmentation.size(); ++i)
    changed += before.segmentation[i] != after.segmentation[i];
  EXPECT_GT(changed, before.segmentation.size() / 20);
  EXPECT_THROW(renderer.CameraIndex("no_such_camera"), Error);
}

// Mean absolute RGB difference (of 255) and the share of pixels whose
// segmentation ids differ.
std::pair<double, double> Difference(const CameraImage& a, const CameraImage& b) {
  double abs_sum = 0.0;
  for (size_t i = 0; i < a.rgb.size(); ++i) abs_sum += std::abs(int(a.rgb[i]) - int(b.rgb[i]));
  size_t ids = 0;
  for (size_t i = 0; i < a.segmentation.size(); ++i) ids += a.segmentation[i] != b.segmentation[i];
  return {abs_sum / static_cast<double>(a.rgb.size()),
          static_cast<double>(ids) / static_cast<double>(a.segmentation.size())};
}

worlds::WorldSpec FrontCameraAt(int width_px, int height_px) {
  worlds::WorldSpec spec = worlds::LoadWorldSpec(kData + "/worlds/franka_table.yaml");
  for (auto& c : spec.cameras)
    if (c.name == "front") {
      c.width_px = width_px;
      c.height_px = height_px;
    }
  return spec;
}

// Coarser meshes where their error stays under the bound: far fewer
// triangles at 128x128, and an image a person could not tell apart from the
// full-detail one. At the default bound (1 px) the 128x128 image differs by
// 0.99 of 255 on average and 0.9 % of its ids (silhouettes); at 0.5 px by
// about half that.
TEST(Renderer, LevelsOfDetailDrawFewerTrianglesAndLookTheSame) {
  struct Case {
    double bound_px, max_mae, max_ids;
  };
  EXPECT_EQ(RendererOptions{}.lod_max_error_px, 1.0);
  for (const Case& k : {Case{0.5, 1.0, 0.01}, Case{1.0, 1.5, 0.015}}) {
    for (const auto& [w, h] : {std::pair{128, 128}, std::pair{640, 480}}) {
      SimWorld world(FrontCameraAt(w, h));
      world.Reset(3);
      for (int i = 0; i < 200; ++i) world.Step();
      RendererOptions full, bound;
      full.lod_max_error_px = 0.0;
      bound.lod_max_error_px = k.bound_px;
      Renderer detailed(world, full), lod(world, bound);
      const int front = lod.CameraIndex("front");
      CameraImage a, b;
      detailed.Render(world, front, &a);
      lod.Render(world, front, &b);
      EXPECT_EQ(detailed.last_stats().camera_triangles, detailed.triangles_per_frame());
      const auto [mae, ids] = Difference(a, b);
      std::printf("%.1f px, %dx%d: %zu of %zu triangles, shadow %zu; mean |rgb| %.3f, ids %.4f\n",
                  k.bound_px, w, h, lod.last_stats().camera_triangles,
                  detailed.last_stats().camera_triangles, lod.last_stats().shadow_triangles, mae,
                  ids);
      EXPECT_LT(mae, k.max_mae) << k.bound_px << " px, " << w << "x" << h;
      EXPECT_LT(ids, k.max_ids) << k.bound_px << " px, " << w << "x" << h;
      if (w == 128) {
        EXPECT_LT(lod.last_stats().camera_triangles, detailed.triangles_per_frame() / 2);
      }
      EXPECT_LT(lod.last_stats().shadow_triangles, detailed.last_stats().shadow_triangles);
    }
  }
}

// A robot link's visuals become one drawable, and each keeps its material:
// the UR5e's links with a body (light grey) and an accent (blue) show both
// colours under one segment id.
TEST(Renderer, ALinkWithTwoMaterialsShowsBothUnderOneId) {
  SimWorld world(worlds::LoadWorldSpec(kData + "/worlds/dual_ur5_table.yaml"));
  world.Reset(0);
  Renderer renderer(world);
  CameraImage image;
  RenderOutputs all;
  all.segmentation = true;
  renderer.Render(world, renderer.CameraIndex("scene"), &image, all);
  // Pixels of each link id: bluish (the accent) and greyish (the body).
  std::map<uint16_t, std::pair<int, int>> tones;
  for (size_t i = 0; i < image.segmentation.size(); ++i) {
    const uint16_t id = image.segmentation[i];
    if (id < 1000) continue;
    const int r = image.rgb[3 * i], g = image.rgb[3 * i + 1], b = image.rgb[3 * i + 2];
    if (b > r + 30 && b > g) ++tones[id].first;
    if (std::abs(b - r) < 15 && std::abs(g - r) < 15) ++tones[id].second;
  }
  // Links of robot 0 (ids 1001...) in the URDF's order, and which have both
  // materials there.
  const robots::Urdf& urdf = world.robot(0).urdf();
  int index = 0, two_tone_links_seen = 0;
  for (const auto& [name, link] : urdf.model->links_) {
    ++index;
    std::set<std::string> materials;
    for (const auto& v : link->visual_array)
      if (v && v->material) materials.insert(v->material->name);
    const auto it = tones.find(static_cast<uint16_t>(1000 + index));
    if (materials.size() < 2 || it == tones.end()) continue;
    const auto [blue, grey] = it->second;
    if (blue + grey < 40) continue;  // too small in the image to judge
    ++two_tone_links_seen;
    EXPECT_GE(blue, 5) << name << ": no accent pixels (" << grey << " body pixels)";
    EXPECT_GE(grey, 5) << name << ": no body pixels (" << blue << " accent pixels)";
  }
  EXPECT_GE(two_tone_links_seen, 3);
}

// Mug Cleanup's cabinet and drawer are drawn from their URDF's box visuals,
// in their materials, under ids 500 + 24 a + link (links in name order:
// cabinet 501, drawer 502), and the drawer's pixels follow its slide.
TEST(Renderer, AnArticulationIsDrawnFromItsUrdfAndItsLinksMoveWithTheirJoints) {
  worlds::WorldSpec spec = worlds::LoadWorldSpec(kData + "/worlds/mug_cleanup.yaml");
  auto drawer_pixels = [](const CameraImage& image, double* mean_u) {
    double n = 0, su = 0;
    for (size_t i = 0; i < image.segmentation.size(); ++i)
      if (image.segmentation[i] == 502) {
        ++n;
        su += static_cast<double>(i % static_cast<size_t>(image.width_px));
      }
    *mean_u = n > 0 ? su / n : 0.0;
    return n;
  };
  SimWorld closed(spec);
  closed.Reset(0);
  Renderer renderer(closed);
  CameraImage a;
  renderer.Render(closed, renderer.CameraIndex("front"), &a);
  int cabinet = 0, white = 0;
  for (size_t i = 0; i < a.segmentation.size(); ++i) {
    if (a.segmentation[i] != 501) continue;
    ++cabinet;
    white += a.rgb[3 * i] > 120 && std::abs(a.rgb[3 * i] - a.rgb[3 * i + 2]) < 40;
  }
  EXPECT_GT(cabinet, 400) << "the cabinet is not in the front camera's image";
  EXPECT_GT(white, cabinet / 2) << "the cabinet is not drawn in its off-white material";
  double u_closed = 0, u_open = 0;
  const double n_closed = drawer_pixels(a, &u_closed);
  EXPECT_GT(n_closed, 100) << "the drawer's front is not in the image";
  // The drawer pulled fully open (gravity tilted along its slide) shows more
  // of itself to the camera in front of the cabinet.
  spec.physics.gravity_m_s2.x() = -10.0;
  SimWorld open(spec);
  open.Reset(0);
  for (int k = 0; k < 2000; ++k) open.Step();
  ASSERT_GT(open.articulation_state(0).q[0], 0.2);
  CameraImage b;
  Renderer(open).Render(open, 0, &b);
  const double n_open = drawer_pixels(b, &u_open);
  EXPECT_GT(n_open, 1.3 * n_closed) << "the open drawer's sides and floor show";
}

// Folding Cloth's cloth is drawn from its nodes (id kFirstClothSegment):
// flat, its pixels centre where the camera projects its nodes' centre;
// dropped over a block, its image follows the deformed mesh (it covers
// less of the view, its centre higher).
TEST(Renderer, AClothIsDrawnWhereItsNodesAre) {
  worlds::WorldSpec spec = worlds::LoadWorldSpec(kData + "/worlds/folding_cloth.yaml");
  auto cloth_pixels = [](const CameraImage& image, Eigen::Vector2d* centre) {
    double n = 0;
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    for (size_t i = 0; i < image.segmentation.size(); ++i)
      if (image.segmentation[i] == kFirstClothSegment) {
        ++n;
        sum += Eigen::Vector2d(static_cast<double>(i % static_cast<size_t>(image.width_px)) + 0.5,
                               static_cast<double>(i / static_cast<size_t>(image.width_px)) + 0.5);
      }
    *centre = n > 0 ? Eigen::Vector2d(sum / n) : Eigen::Vector2d::Zero();
    return n;
  };
  SimWorld flat(spec);
  for (int k = 0; k < 300; ++k) flat.Step();
  Renderer renderer(flat);
  CameraImage a;
  renderer.Render(flat, 0, &a);
  Eigen::Vector2d centre_flat;
  const double n_flat = cloth_pixels(a, &centre_flat);
  ASSERT_GT(n_flat, 2000) << "the cloth is not in the front camera's image";
  // Its pixels span what its nodes project to.
  const ClothState nodes = flat.cloth_state(0);
  const CameraModel cam = renderer.Camera(flat, 0);
  Eigen::Vector2d lo(1e9, 1e9), hi(-1e9, -1e9), seen_lo = lo, seen_hi = hi;
  for (int k = 0; k < nodes.positions_m.rows(); ++k) {
    const Eigen::Vector2d uv = cam.Project(nodes.positions_m.row(k).transpose()).head<2>();
    lo = lo.cwiseMin(uv);
    hi = hi.cwiseMax(uv);
  }
  for (size_t i = 0; i < a.segmentation.size(); ++i)
    if (a.segmentation[i] == kFirstClothSegment) {
      const Eigen::Vector2d uv(static_cast<double>(i % static_cast<size_t>(a.width_px)) + 0.5,
                               static_cast<double>(i / static_cast<size_t>(a.width_px)) + 0.5);
      seen_lo = seen_lo.cwiseMin(uv);
      seen_hi = seen_hi.cwiseMax(uv);
    }
  EXPECT_LT((seen_lo - lo).cwiseAbs().maxCoeff(), 1.5)
      << seen_lo.transpose() << " vs " << lo.transpose();
  EXPECT_LT((seen_hi - hi).cwiseAbs().maxCoeff(), 1.5)
      << seen_hi.transpose() << " vs " << hi.transpose();
  const Eigen::Vector3d projected = cam.Project(nodes.positions_m.colwise().mean().transpose());
  // Blue, in its colour.
  const size_t centre_pixel = static_cast<size_t>(static_cast<int>(projected.y()) * a.width_px +
                                                  static_cast<int>(projected.x()));
  EXPECT_GT(a.rgb[3 * centre_pixel + 2], a.rgb[3 * centre_pixel] + 40);

  worlds::BodySpec block;
  block.name = "block";
  block.shape.kind = worlds::ShapeSpec::Kind::kBox;
  block.shape.box_size_m = Eigen::Vector3d(0.12, 0.12, 0.12);
  block.pose.translation() = Eigen::Vector3d(0.5, 0.0, 0.06);
  spec.scenery.push_back(block);
  spec.cloths[0].pose.translation().z() = 0.2;
  SimWorld draped(spec);
  for (int k = 0; k < 1500; ++k) draped.Step();
  CameraImage b;
  Renderer(draped).Render(draped, 0, &b);
  Eigen::Vector2d centre_draped;
  const double n_draped = cloth_pixels(b, &centre_draped);
  EXPECT_LT(n_draped, 0.9 * n_flat) << "a deformed cloth covers less of the view";
  EXPECT_GT(n_draped, 300);
}

// What lies outside the frustum is not drawn, and the image is the same.
TEST(Renderer, FrustumCullingSkipsWhatTheCameraCannotSee) {
  SimWorld world(worlds::LoadWorldSpec(kData + "/worlds/franka_table.yaml"));
  world.Reset(1);
  RendererOptions no_cull;
  no_cull.frustum_culling = false;
  Renderer all(world, no_cull), culled(world);
  const int wrist = culled.CameraIndex("wrist");
  CameraImage a, b;
  all.Render(world, wrist, &a);
  culled.Render(world, wrist, &b);
  EXPECT_EQ(all.last_stats().drawables_culled, 0u);
  EXPECT_GT(culled.last_stats().drawables_culled, 3u);
  EXPECT_LT(culled.last_stats().camera_triangles, all.last_stats().camera_triangles);
  EXPECT_EQ(a.rgb, b.rgb);
  EXPECT_EQ(a.segmentation, b.segmentation);
}

// Unrequested images stay empty and change nothing else; cameras of one
// world state share a shadow map, a moved scene gets a new one.
TEST(Renderer, OutputsAsRequestedAndTheShadowMapIsSharedWithinATick) {
  SimWorld world(worlds::LoadWorldSpec(kData + "/worlds/franka_table.yaml"));
  world.Reset(2);
  Renderer renderer(world), fresh(world);
  const int front = renderer.CameraIndex("front"), wrist = renderer.CameraIndex("wrist");
  CameraImage rgb_only, all, w;
  RenderOutputs none;
  none.depth = false;
  none.segmentation = false;
  renderer.Render(world, front, &rgb_only, none);
  EXPECT_FALSE(renderer.last_stats().shadow_reused);
  EXPECT_TRUE(rgb_only.depth_m.empty());
  EXPECT_TRUE(rgb_only.segmentation.empty());
  renderer.Render(world, wrist, &w);
  EXPECT_TRUE(renderer.last_stats().shadow_reused);
  EXPECT_EQ(renderer.last_stats().shadow_triangles, 0u);
  renderer.Render(world, front, &all);
  EXPECT_EQ(all.rgb, rgb_only.rgb);
  // Segment ids written again after a frame that skipped them.
  CameraImage first;
  fresh.Render(world, front, &first);
  EXPECT_EQ(all.segmentation, first.segmentation);
  EXPECT_GT(std::count_if(all.segmentation.begin(), all.segmentation.end(),
                          [](uint16_t id) { return id >= 1000; }),
            100);  // the robot is in view
  EXPECT_EQ(all.depth_m, first.depth_m);
  EXPECT_EQ(all.depth_m.size(), all.rgb.size() / 3);
  // The robot moves (within the same tick): the next frame draws its shadow
  // anew, and matches a renderer that never saw the earlier state.
  Eigen::VectorXd q = world.robot(0).description().home_q_rad;
  q[0] += 0.6;
  world.robot(0).Reset(q, 0.04);
  renderer.Render(world, front, &all);
  EXPECT_FALSE(renderer.last_stats().shadow_reused);
  CameraImage again;
  fresh.Render(world, front, &again);
  EXPECT_EQ(all.rgb, again.rgb);
}

// A scene with more drawables than one call takes is drawn in several, to
// the same image.
TEST(Renderer, ManyDrawCallsGiveTheSameImageAsOne) {
  SimWorld world(worlds::LoadWorldSpec(kData + "/worlds/dual_ur5_table.yaml"));
  world.Reset(4);
  RendererOptions small;
  small.max_drawables_per_call = 3;
  Renderer one(world), many(world, small);
  CameraImage a, b;
  for (int camera = 0; camera < one.num_cameras(); ++camera) {
    one.Render(world, camera, &a);
    many.Render(world, camera, &b);
    EXPECT_EQ(a.rgb, b.rgb) << camera;
    EXPECT_EQ(a.segmentation, b.segmentation) << camera;
    EXPECT_EQ(a.depth_m, b.depth_m) << camera;
  }
  small.max_drawables_per_call = -1;
  EXPECT_THROW(Renderer(world, small), Error);
}

TEST(Renderer, RasteriserThreadsFollowTheLargestCamera) {
  ::unsetenv("LP_NUM_THREADS");
  worlds::CameraSpec small, large;
  small.width_px = small.height_px = 128;
  large.width_px = 640;
  large.height_px = 480;
  EXPECT_EQ(SuggestedSoftwareRenderThreads({small, small}), 0);
  EXPECT_EQ(SuggestedSoftwareRenderThreads({small, large}), -1);
  EXPECT_EQ(ParseSoftwareRenderThreads("auto", {small}, "x"), 0);
  EXPECT_EQ(ParseSoftwareRenderThreads("mesa", {small}, "x"), -1);
  EXPECT_EQ(ParseSoftwareRenderThreads("3", {large}, "x"), 3);
  for (const char* bad : {"", "-1", "two", "3x", "65"})
    EXPECT_THROW(ParseSoftwareRenderThreads(bad, {small}, "x"), Error) << bad;
  ::setenv("LP_NUM_THREADS", "1", 1);
  EXPECT_EQ(SuggestedSoftwareRenderThreads({small}), -1);
  ::unsetenv("LP_NUM_THREADS");
}

TEST(Renderer, RasteriserThreadsAreSetBeforeTheFirstRenderer) {
  EXPECT_THROW(SetSoftwareRenderThreads(-1), Error);
  SimWorld world(worlds::LoadWorldSpec(kData + "/worlds/franka_table.yaml"));
  Renderer renderer(world);
  EXPECT_THROW(SetSoftwareRenderThreads(0), Error);  // too late: Mesa has read it
}

// Wiping Board's line is drawn where the seed lays it on the board, under
// id 981, and is drawn anew where the next episode's seed lays it.
// A soft object is drawn from its nodes: its pixels (segment 100 + object)
// span what its nodes project to, in its colour, and follow the nodes when
// they move.
TEST(Renderer, ASoftObjectIsDrawnWhereItsNodesAre) {
  worlds::WorldSpec spec = worlds::LoadWorldSpec(kData + "/worlds/pack_chicken.yaml");
  SimWorld w(spec);
  for (int k = 0; k < 300; ++k) w.Step();
  const int a = w.ObjectIndex("breast_a");
  const auto segment = static_cast<uint16_t>(100 + a);
  Renderer renderer(w);
  const CameraModel cam = renderer.Camera(w, 0);
  auto span = [&](const CameraImage& image, Eigen::Vector2d* lo, Eigen::Vector2d* hi) {
    int n = 0;
    *lo = Eigen::Vector2d(1e9, 1e9);
    *hi = -*lo;
    for (size_t i = 0; i < image.segmentation.size(); ++i)
      if (image.segmentation[i] == segment) {
        ++n;
        const Eigen::Vector2d uv(
            static_cast<double>(i % static_cast<size_t>(image.width_px)) + 0.5,
            static_cast<double>(i / static_cast<size_t>(image.width_px)) + 0.5);
        *lo = lo->cwiseMin(uv);
        *hi = hi->cwiseMax(uv);
      }
    return n;
  };
  auto projected = [&](Eigen::Vector2d* lo, Eigen::Vector2d* hi) {
    const auto nodes = w.soft_node_positions(a);
    *lo = Eigen::Vector2d(1e9, 1e9);
    *hi = -*lo;
    for (int k = 0; k < nodes.rows(); ++k) {
      const Eigen::Vector2d uv = cam.Project(nodes.row(k).transpose()).head<2>();
      *lo = lo->cwiseMin(uv);
      *hi = hi->cwiseMax(uv);
    }
  };
  CameraImage image;
  renderer.Render(w, 0, &image);
  Eigen::Vector2d seen_lo, seen_hi, lo, hi;
  ASSERT_GT(span(image, &seen_lo, &seen_hi), 100) << "breast_a is not in the front camera's image";
  projected(&lo, &hi);
  EXPECT_LT((seen_lo - lo).cwiseAbs().maxCoeff(), 1.5)
      << seen_lo.transpose() << " vs " << lo.transpose();
  EXPECT_LT((seen_hi - hi).cwiseAbs().maxCoeff(), 1.5)
      << seen_hi.transpose() << " vs " << hi.transpose();
  // In its colour (a pink: more red than blue) at its fitted centre.
  const Eigen::Vector3d c = cam.Project(w.object_state(a).pose.translation());
  const size_t pixel =
      static_cast<size_t>(static_cast<int>(c.y()) * image.width_px + static_cast<int>(c.x()));
  EXPECT_GT(image.rgb[3 * pixel], image.rgb[3 * pixel + 2] + 20);
  // Pushed across the table, the nodes move and the drawing follows them.
  worlds::WorldSpec moved = spec;
  moved.objects[static_cast<size_t>(a)].pose.translation().x() += 0.06;
  SimWorld m(moved);
  for (int k = 0; k < 300; ++k) m.Step();
  CameraImage b;
  Renderer(m).Render(m, 0, &b);
  Eigen::Vector2d moved_lo, moved_hi;
  ASSERT_GT(span(b, &moved_lo, &moved_hi), 100);
  EXPECT_GT((moved_lo - seen_lo).norm(), 5.0) << "the drawing did not follow the nodes";
}

TEST(Renderer, AStripOfMarksIsDrawnWhereTheSeedLaysIt) {
  SimWorld world(worlds::LoadWorldSpec(kData + "/worlds/wiping_board.yaml"));
  Renderer renderer(world);
  for (const uint64_t seed : {1u, 2u}) {
    world.Reset(seed);
    CameraImage image;
    renderer.Render(world, 0, &image);
    double n = 0;
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    for (size_t i = 0; i < image.segmentation.size(); ++i)
      if (image.segmentation[i] == kFirstMarkSegment) {
        ++n;
        sum += Eigen::Vector2d(static_cast<double>(i % static_cast<size_t>(image.width_px)) + 0.5,
                               static_cast<double>(i / static_cast<size_t>(image.width_px)) + 0.5);
      }
    ASSERT_GT(n, 40) << "the line is not in the front camera's image, seed " << seed;
    const MarkState& m = world.mark_state(0);
    const Eigen::Vector2d middle =
        renderer.Camera(world, 0).Project((m.start_m + m.end_m) / 2).head<2>();
    EXPECT_LT((sum / n - middle).norm(), 2.0) << "seed " << seed;
  }
}

// The driver's threads (llvmpipe's rasterisers and shader-cache writer) end
// with the last renderer, not in the process's exit handlers, and a renderer
// made after that works.
TEST(Renderer, NoDriverThreadOutlivesTheLastRenderer) {
  SimWorld world(worlds::LoadWorldSpec(kData + "/worlds/franka_table.yaml"));
  world.Reset(0);
  const int before = ThreadCount();
  CameraImage image;
  for (int round = 0; round < 2; ++round) {
    {
      Renderer first(world), second(world);
      first.Render(world, 0, &image);
      second.Render(world, 0, &image);
      if (first.gl_description().find("llvmpipe") != std::string::npos &&
          std::getenv("LP_NUM_THREADS") == nullptr) {
        EXPECT_GT(ThreadCount(), before) << "llvmpipe rasterises on threads of its own";
      }
    }
    EXPECT_EQ(ThreadCount(), before) << "round " << round;
  }
  ASSERT_FALSE(image.rgb.empty());
}

// The front camera of franka_table at seed 0, downsampled to 160x120, within
// a mean absolute error of the stored image. SAIL_UPDATE_GOLDEN=1 rewrites it
// (after a deliberate change to the renderer or the world; look at it first).
TEST(Renderer, FrontCameraMatchesTheGoldenImage) {
  SimWorld world(worlds::LoadWorldSpec(kData + "/worlds/franka_table.yaml"));
  world.Reset(0);
  Renderer renderer(world);
  CameraImage image;
  renderer.Render(world, renderer.CameraIndex("front"), &image);
  cv::Mat rgb(image.height_px, image.width_px, CV_8UC3, image.rgb.data()), small, bgr;
  cv::resize(rgb, small, cv::Size(160, 120), 0, 0, cv::INTER_AREA);
  cv::cvtColor(small, bgr, cv::COLOR_RGB2BGR);
  const std::string golden = kData + "/tests/data/golden/franka_table_front_160x120.png";
  const char* update = std::getenv("SAIL_UPDATE_GOLDEN");
  if (update && std::string(update) == "1") cv::imwrite(golden, bgr);
  const cv::Mat expected = cv::imread(golden, cv::IMREAD_COLOR);
  ASSERT_FALSE(expected.empty()) << "missing " << golden;
  cv::Mat diff;
  cv::absdiff(bgr, expected, diff);
  const cv::Scalar mean = cv::mean(diff);
  const double mae = (mean[0] + mean[1] + mean[2]) / 3.0;
  // Identical software rasterisers give 0; another episode seed (cubes moved
  // a few cm) gives ~0.76; allow rasteriser noise well below that.
  EXPECT_LT(mae, 0.4) << "mean absolute error " << mae << " (of 255)";
  // And the image is not blank: it has the table's and the cubes' colours.
  cv::Scalar m, sd;
  cv::meanStdDev(bgr, m, sd);
  EXPECT_GT(sd[0] + sd[1] + sd[2], 60.0);
}

}  // namespace
}  // namespace sail::server

namespace sail::server {
namespace {

TEST(EncodeImage, JpegAndPngDecodeBackToTheFrame) {
  SimWorld world(worlds::LoadWorldSpec(kData + "/worlds/franka_table.yaml"));
  Renderer renderer(world);
  CameraImage frame;
  renderer.Render(world, renderer.CameraIndex("wrist"), &frame);
  for (const std::string encoding : {"png", "jpeg"}) {
    std::vector<uint8_t> bytes;
    EncodeImage(frame, ParseEnum<ImageEncoding>(encoding), &bytes);
    EXPECT_LT(bytes.size(), frame.rgb.size()) << encoding;
    const cv::Mat decoded = cv::imdecode(bytes, cv::IMREAD_COLOR);
    ASSERT_EQ(decoded.cols, frame.width_px);
    cv::Mat rgb;
    cv::cvtColor(decoded, rgb, cv::COLOR_BGR2RGB);
    const cv::Mat original(frame.height_px, frame.width_px, CV_8UC3, frame.rgb.data());
    cv::Mat diff;
    cv::absdiff(rgb, original, diff);
    const cv::Scalar m = cv::mean(diff);
    EXPECT_LT((m[0] + m[1] + m[2]) / 3, encoding == "png" ? 1e-9 : 3.0) << encoding;
  }
  std::vector<uint8_t> raw;
  EncodeImage(frame, ImageEncoding::kRgb8, &raw);
  EXPECT_EQ(raw, frame.rgb) << "rgb8 is the frame's bytes as they are";
  try {
    ParseEnum<ImageEncoding>("bmp");
    ADD_FAILURE() << "parsed bmp";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "image encoding must be 'rgb8', 'jpeg' or 'png', got 'bmp'");
  }
}

TEST(VideoRecorder, WritesAVideoThatReadsBack) {
  SimWorld world(worlds::LoadWorldSpec(kData + "/worlds/franka_table.yaml"));
  Renderer renderer(world);
  const int wrist = renderer.CameraIndex("wrist");
  const std::string path = "/tmp/sail_video_test_" + std::to_string(::getpid()) + ".avi";
  CameraImage frame;
  {
    renderer.Render(world, wrist, &frame);
    VideoRecorder video(path, frame.width_px, frame.height_px, 30.0);
    for (int i = 0; i < 10; ++i) {
      for (int k = 0; k < 33; ++k) world.Step();
      renderer.Render(world, wrist, &frame);
      video.Add(frame);
    }
    EXPECT_EQ(video.frames(), 10);
    CameraImage wrong;
    wrong.width_px = 7;
    wrong.height_px = 7;
    EXPECT_THROW(video.Add(wrong), Error);
  }
  cv::VideoCapture read(path);
  ASSERT_TRUE(read.isOpened());
  int n = 0;
  cv::Mat m;
  while (read.read(m)) {
    EXPECT_EQ(m.cols, frame.width_px);
    ++n;
  }
  EXPECT_EQ(n, 10);
  std::remove(path.c_str());
  EXPECT_THROW(VideoRecorder("/nonexistent/dir/v.avi", 64, 64, 30.0), Error);
}

// Frame i is filled with grey level i, so a tile's level says which frame it is.
CameraImage GreyFrame(int level, int width_px = 40, int height_px = 30) {
  CameraImage f;
  f.width_px = width_px;
  f.height_px = height_px;
  f.rgb.assign(static_cast<size_t>(width_px) * height_px * 3, static_cast<uint8_t>(level));
  return f;
}

TEST(FilmStrip, TilesEvenlySpacedInstantsFromFirstToLast) {
  // 201 frames at 20 fps: far more than the 24 the strip may keep.
  FilmStrip strip(5);
  for (int i = 0; i <= 200; ++i) strip.Add(GreyFrame(i), 0.05 * i);
  const std::vector<double> times = strip.TileTimes();
  ASSERT_EQ(times.size(), 5u);
  EXPECT_DOUBLE_EQ(times.front(), 0.0);
  EXPECT_DOUBLE_EQ(times.back(), 10.0);  // the newest frame is always kept
  for (int i = 1; i < 4; ++i) EXPECT_NEAR(times[i], 2.5 * i, 0.5) << i;

  // The image: 5 tiles of 40 px with 4 px gaps, each the frame of its time
  // (read away from the label in the top-left corner).
  const std::string path = "/tmp/sail_strip_test_" + std::to_string(::getpid()) + ".png";
  strip.Write(path);
  const cv::Mat m = cv::imread(path);
  std::remove(path.c_str());
  ASSERT_FALSE(m.empty());
  EXPECT_EQ(m.cols, 5 * 40 + 4 * 4);
  EXPECT_EQ(m.rows, 30);
  for (int i = 0; i < 5; ++i) {
    const int level = m.at<cv::Vec3b>(28, i * 44 + 35)[0];
    EXPECT_NEAR(level, times[i] / 0.05, 1e-6) << "tile " << i;
  }
  EXPECT_EQ(m.at<cv::Vec3b>(28, 42)[0], 255);  // the gap
}

TEST(FilmStrip, AShortEpisodeGivesOneTilePerFrame) {
  FilmStrip strip(6);
  for (int i = 0; i < 3; ++i) strip.Add(GreyFrame(10 * i), 0.1 * i);
  EXPECT_EQ(strip.TileTimes().size(), 3u);
}

TEST(FilmStrip, RefusesBadInput) {
  EXPECT_THROW(FilmStrip(1), Error);
  FilmStrip strip(4);
  EXPECT_THROW(strip.Write("/tmp/never_written.png"), Error);  // no frames
  strip.Add(GreyFrame(1), 1.0);
  EXPECT_THROW(strip.Add(GreyFrame(2, 41, 30), 2.0), Error);  // another size
  EXPECT_THROW(strip.Add(GreyFrame(2), 0.5), Error);          // back in time
  EXPECT_THROW(strip.Add(GreyFrame(2), std::nan("")), Error);
  CameraImage short_rgb = GreyFrame(2);
  short_rgb.rgb.resize(10);
  EXPECT_THROW(strip.Add(short_rgb, 2.0), Error);
  EXPECT_THROW(strip.Write("/nonexistent/dir/strip.png"), Error);
}

}  // namespace
}  // namespace sail::server

namespace sail::server {
namespace {

// Counts the triangles whose winding (counter-clockwise seen from outside)
// disagrees with their vertex normals: back-face culling would drop them.
int InwardTriangles(const RenderMesh& m) {
  int inward = 0;
  for (size_t i = 0; i + 2 < m.vertices.size(); i += 3) {
    const auto p = [&](size_t k) { return Eigen::Vector3f(m.vertices[i + k].position); };
    const auto n = [&](size_t k) { return Eigen::Vector3f(m.vertices[i + k].normal); };
    const Eigen::Vector3f face = (p(1) - p(0)).cross(p(2) - p(0));
    if (face.norm() < 1e-12f) continue;  // degenerate: never rasterised
    if (face.dot(n(0) + n(1) + n(2)) <= 0.0f) ++inward;
  }
  return inward;
}

TEST(RenderMesh, EveryRobotMeshIsWoundOutwardSoBackFacesCanBeCulled) {
  int meshes = 0;
  for (const std::string& path : testing::RobotMeshFiles(kData)) {
    const RenderMesh m = LoadRenderMesh(path);
    ASSERT_GT(m.triangles(), 0u) << path;
    EXPECT_EQ(InwardTriangles(m), 0) << path << " of " << m.triangles() << " triangles";
    ++meshes;
  }
  EXPECT_GT(meshes, 20);
}

TEST(RenderMesh, EveryWorldShapeIsWoundOutwardSoBackFacesCanBeCulled) {
  int shapes = 0;
  for (const auto& f : std::filesystem::directory_iterator(kData + "/worlds")) {
    if (f.path().extension() != ".yaml") continue;
    const worlds::WorldSpec spec = worlds::LoadWorldSpec(f.path().string());
    std::vector<const worlds::BodySpec*> bodies;
    for (const auto& s : spec.scenery) bodies.push_back(&s);
    for (const auto& o : spec.objects) bodies.push_back(&o);
    for (const worlds::BodySpec* b : bodies) {
      const RenderMesh m = ShapeRenderMesh(b->shape);
      EXPECT_EQ(InwardTriangles(m), 0)
          << f.path().filename() << " " << b->name << " of " << m.triangles() << " triangles";
      ++shapes;
    }
  }
  EXPECT_GT(shapes, 30);
}

}  // namespace
}  // namespace sail::server
