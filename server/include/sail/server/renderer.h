// Renders a SimWorld's cameras headlessly with OpenGL 3.3 core through EGL:
// robot links (their URDF meshes) and objects with their colours, a textured
// table, one directional light with a shadow map. Gives RGB8, depth in
// metres along the optical axis, and per-pixel segmentation ids.
//
// Meshes are uploaded once per renderer, with levels of detail; each frame
// only reads poses from the world and draws the whole scene in one call per
// pass (per-drawable poses, colours and ids come from a uniform buffer), with
// each mesh at the coarsest level whose error projects to under
// `lod_max_error_px`, and drawables outside the camera's frustum skipped.
// Not thread-safe: use a renderer from one thread (its GL context is made
// current on that thread).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "sail/server/camera_image.h"
#include "sail/server/sim_world.h"

namespace sail::server {

// Pinhole intrinsics and the optical frame (z forward, x right, y down) in
// the world, for one camera at one instant.
struct CameraModel {
  std::string name;
  int width_px = 0, height_px = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;  // pixels; pixel (u, v) covers [u, u+1) x [v, v+1)
  double near_m = 0.02, far_m = 5.0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // optical frame in the world
  // Continuous pixel coordinates of a world point (behind the camera: z < 0).
  Eigen::Vector3d Project(const Eigen::Vector3d& world_point) const;  // (u, v, depth along z)
};

// Which images a render reads back besides RGB (each costs a read-back and a
// pass over the pixels). Unrequested ones are left empty.
struct RenderOutputs {
  bool depth = true;
  bool segmentation = true;
};

struct RendererOptions {
  // A mesh is drawn at the coarsest level of detail whose geometric error,
  // projected at the mesh's nearest depth in the camera, is at most this
  // many pixels (shadow-map texels in the shadow pass). 0: full detail.
  double lod_max_error_px = 1.0;
  // Skip drawables whose bounding sphere lies outside the camera's frustum.
  bool frustum_culling = true;
  // Drawables per draw call: 0 as many as the driver's largest uniform
  // block holds (at most 256); a scene with more is drawn in several calls.
  int max_drawables_per_call = 0;
};

// What the last Render call drew.
struct RenderStats {
  size_t camera_triangles = 0;  // submitted in the camera pass (before back-face culling)
  size_t shadow_triangles = 0;  // submitted in the shadow pass; 0 when the shadow map was reused
  size_t drawables_culled = 0;  // outside the camera's frustum
  bool shadow_reused = false;   // the scene had not moved since the last shadow pass
};
class Renderer {
 public:
  // Builds the GL context and uploads every mesh of `world`. Throws
  // sail::Error when EGL/GL cannot be initialised or a mesh cannot be read.
  explicit Renderer(const SimWorld& world, RendererOptions options = {});
  // Destroy it on the thread that last rendered with it: its GL context is
  // current there, and a context left current on a thread that has ended
  // keeps the EGL display, and the driver's threads, alive.
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  int num_cameras() const;
  int CameraIndex(const std::string& name) const;  // throws for unknown names
  // The camera's model at the world's current state (attached cameras move
  // with their link).
  CameraModel Camera(const SimWorld& world, int camera) const;
  // Renders camera `camera` of the world's current state into `out`
  // (buffers are reused across calls).
  void Render(const SimWorld& world, int camera, CameraImage* out, RenderOutputs outputs = {});

  const RenderStats& last_stats() const;
  size_t triangles_per_frame() const;  // the scene's triangles at full detail
  const std::string& gl_description() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// How many threads Mesa's software rasteriser (llvmpipe) uses besides the
// thread that renders; 0 rasterises on that thread. Process-wide: call it
// before the first Renderer is built (throws sail::Error afterwards). No
// effect on a GPU driver. Small frames (128x128) in lockstep cost less at 0
// (no hand-offs to rasteriser threads), large ones less with threads.
void SetSoftwareRenderThreads(int threads);

// The rasteriser threads that cost least for a process rendering `cameras`
// (measured, docs/performance.md): 0 when every camera has at most
// kSmallFramePixels pixels, else -1 (leave Mesa's default); -1 as well when
// LP_NUM_THREADS is set already (the user's choice stands).
constexpr int kSmallFramePixels = 128 * 128;
int SuggestedSoftwareRenderThreads(const std::vector<worlds::CameraSpec>& cameras);

// "auto" (SuggestedSoftwareRenderThreads), "mesa" (-1) or a count >= 0;
// throws sail::Error naming `what` otherwise.
int ParseSoftwareRenderThreads(const std::string& text,
                               const std::vector<worlds::CameraSpec>& cameras,
                               const std::string& what);

}  // namespace sail::server
