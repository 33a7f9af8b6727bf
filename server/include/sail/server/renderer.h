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

// Segmentation ids: 0 background/floor, 1..S scenery, 100 + object index,
// 1000 * (robot index + 1) + link index.
struct CameraImage {
  int width_px = 0, height_px = 0;
  double stamp_s = 0.0;
  std::vector<uint8_t> rgb;            // row-major, top row first, 3 bytes per pixel
  std::vector<float> depth_m;          // metres along the optical axis; far_m where nothing was hit
  std::vector<uint16_t> segmentation;  // empty when not requested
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

// Appends frames to a video file (OpenCV; MJPG in .avi, mp4v in .mp4).
class VideoRecorder {
 public:
  // Throws sail::Error when the file cannot be opened for writing.
  VideoRecorder(const std::string& path, int width_px, int height_px, double fps);
  ~VideoRecorder();
  void Add(const CameraImage& frame);  // frame must have the recorder's size
  int frames() const { return frames_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int frames_ = 0;
};

// A still of an episode for a person to glance at: `tiles` frames at
// evenly spaced sim times from the first frame added to the last, side by
// side, each labelled with its time. Keeps at most 4 * tiles + 1 frames and
// the newest however long the episode (every other kept frame is dropped
// when full), so filming a 40 s episode at 320x240 costs about 6 MB.
class FilmStrip {
 public:
  // Precondition: tiles >= 2. Throws sail::Error otherwise.
  explicit FilmStrip(int tiles = 6);
  // Frames must all have the first one's size and come in time order.
  void Add(const CameraImage& frame, double time_s);
  int tiles() const { return tiles_; }
  // The sim times of the frames Write would tile (fewer than tiles() when
  // fewer frames were added).
  std::vector<double> TileTimes() const;
  // Writes the strip (JPEG at quality 85, PNG, or what OpenCV infers from
  // the name): tiles separated by 4 px, a time label in each. Throws
  // sail::Error when no frame was added or the file cannot be written.
  void Write(const std::string& path) const;

 private:
  struct Kept {
    double time_s;
    std::vector<uint8_t> rgb;
  };
  std::vector<const Kept*> Picks() const;
  int tiles_;
  int width_px_ = 0, height_px_ = 0;
  std::vector<Kept> kept_;  // every stride_-th frame added, oldest first
  Kept newest_{0.0, {}};
  long added_ = 0, stride_ = 1;
};

// Encodes an RGB image as "jpeg" or "png" bytes into `out` (OpenCV). Throws
// sail::Error for other encodings.
void EncodeImage(const CameraImage& image, const std::string& encoding, std::vector<uint8_t>* out);

// Writes an RGB image as PNG (or any format OpenCV infers from the name).
void WriteImage(const CameraImage& image, const std::string& path);
// Depth as a 16-bit PNG in millimetres.
void WriteDepthImage(const CameraImage& image, const std::string& path);

}  // namespace sail::server
