// `sail render`: a snapshot of a world's camera for a person to look at.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "cli/commands.h"
#include "sail/common/check.h"
#include "sail/server/image_io.h"
#include "sail/server/renderer.h"

namespace sail::cli {
namespace {

struct RenderOptions {
  std::string world = "franka_table";
  std::string camera;
  std::string out = "frame.png";
  std::string depth_out;
  uint64_t seed = 0;
  int settle_ticks = 0;
  std::string video;
  double duration_s = 3.0;
  double lod_px = server::RendererOptions{}.lod_max_error_px;
};

void Run(const RenderOptions& o) {
  server::SimWorld world(worlds::LoadWorldSpec(o.world));
  world.Reset(o.seed);
  for (int i = 0; i < o.settle_ticks; ++i) world.Step();
  SAIL_THROW_UNLESS(std::isfinite(o.lod_px) && o.lod_px >= 0.0,
                    "--lod-px must be a number >= 0, got " << o.lod_px);
  server::RendererOptions options;
  options.lod_max_error_px = o.lod_px;
  server::Renderer renderer(world, options);
  SAIL_THROW_UNLESS(renderer.num_cameras() > 0, "world '" << world.name() << "' has no cameras");
  const int camera = o.camera.empty() ? 0 : renderer.CameraIndex(o.camera);
  server::CameraImage image;
  if (!o.video.empty()) {
    // A video of the camera at its rate while the world runs (robots hold
    // themselves: no client commands them).
    const server::CameraModel cam = renderer.Camera(world, camera);
    const double rate = world.spec().cameras[static_cast<size_t>(camera)].rate_hz;
    server::VideoRecorder video(o.video, cam.width_px, cam.height_px, rate);
    double next = world.time_s();
    while (world.time_s() < o.duration_s) {
      if (world.time_s() + 1e-9 >= next) {
        renderer.Render(world, camera, &image);
        video.Add(image);
        next += 1.0 / rate;
      }
      world.Step();
    }
    std::printf("%s: %d frames of camera '%s' at %.0f Hz -> %s\n", world.name().c_str(),
                video.frames(), cam.name.c_str(), rate, o.video.c_str());
    return;
  }
  const auto start = std::chrono::steady_clock::now();
  renderer.Render(world, camera, &image);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  server::WriteImage(image, o.out);
  if (!o.depth_out.empty()) server::WriteDepthImage(image, o.depth_out);
  const server::CameraModel cam = renderer.Camera(world, camera);
  std::printf(
      "%s: camera '%s' %dx%d, %zu of %zu triangles drawn (level of detail %g px), %.1f ms "
      "(first frame) on %s -> %s\n",
      world.name().c_str(), cam.name.c_str(), cam.width_px, cam.height_px,
      renderer.last_stats().camera_triangles, renderer.triangles_per_frame(), o.lod_px, ms,
      renderer.gl_description().c_str(), o.out.c_str());
}

}  // namespace

void RegisterRenderCommand(CLI::App& app) {
  auto o = std::make_shared<RenderOptions>();
  CLI::App* cmd =
      app.add_subcommand("render", "Render one camera of a world to an image file (headless EGL)");
  cmd->add_option("--world", o->world, "World name or file")->capture_default_str();
  cmd->add_option("--camera", o->camera, "Camera name (default: the world's first)");
  cmd->add_option("--out", o->out, "Output image (PNG, JPEG, ... by extension)")
      ->capture_default_str();
  cmd->add_option("--depth-out", o->depth_out, "Also write depth as a 16-bit PNG in millimetres");
  cmd->add_option("--seed", o->seed, "Episode seed (object placement and colours)")
      ->capture_default_str();
  cmd->add_option("--settle-ticks", o->settle_ticks, "Physics ticks to run before rendering")
      ->capture_default_str();
  cmd->add_option("--video", o->video, "Record a video (.avi MJPG or .mp4) instead of one frame");
  cmd->add_option("--duration-s", o->duration_s, "Sim time the video covers")
      ->capture_default_str();
  cmd->add_option("--lod-px", o->lod_px,
                  "Level-of-detail bound in pixels (0: full detail; as sail server "
                  "--render-lod-px)")
      ->capture_default_str();
  cmd->callback([o] { Run(*o); });
}

}  // namespace sail::cli
